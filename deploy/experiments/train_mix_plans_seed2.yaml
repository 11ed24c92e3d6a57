# As deploy/experiments/train_mix_from_nfig.yaml (the shipped config), but half the episodes are in real
# apartment plans instead of generated homes: a policy trained on generated layouts only stayed ~1 %
# below the best rule per plan on HouseExpo (docs/results.md). Judged on the held-out half only.
# This one with seed 2: how much does one training run vary?
# `l2e launch deploy/experiments/train_mix_plans_seed2.yaml --run-id train_mix_plans_seed2`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_seed2
seed: 2
