"""Evaluation: episodes, the benchmark tables, planners by name (rules and learned), renders."""
