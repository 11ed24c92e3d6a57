"""l2e: Learning to Explore."""
