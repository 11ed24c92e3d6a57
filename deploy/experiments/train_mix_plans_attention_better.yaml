# As deploy/experiments/train_mix_plans_attention.yaml (the attention scoring heads), but the actors
# keep their goal as `--planner l2e-better` does (#26): each second the policy draws, and the robot
# leaves its goal only for a viewpoint the policy gives a higher probability than the goal. Played
# so without retraining, the attention head's three seeds switched goals 2-10x less in large homes
# and its thrashing seed's AUC there went from 0.43 to 0.64 (docs/results.md, "Keeping the goal");
# trained so, the replay holds the episodes the policy is played in. The checkpoint records the
# rule, and `--planner l2e` plays it. One change; three seeds planned.
# Measured (2026-12-23, docs/results.md "Trained with the goal kept"): seeds 0 and 1 on the large
# suite at 6x, AUC -18.2 / -8.4 % against the tour (the attention head played with the rule:
# -9.5 +- 22.9 %), seed 0 still thrashing (263 goal switches per episode). Not kept; seed 2 untrained.
# `make train-many RUNS="train_mix_plans_attention_better train_mix_plans_attention_better_seed1 train_mix_plans_attention_better_seed2"`
base: train_mix_plans_attention.yaml
run_name: train_mix_plans_attention_better
actors:
  keep_goal: preferred
