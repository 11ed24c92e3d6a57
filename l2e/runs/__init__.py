"""Processes and runs: launch, the actor and learner process loops, serial training, inspect."""
