# Table II, one start change alone: deploy/train_mix_plans.yaml without the critic warm-up. NF+IG
# demonstrates and the cloned policy head is kept, but the policy steps from the first SAC update,
# on critics that start from scratch. Against the full run it measures the warm-up alone. Seed 1.
# Table II (docs/results.md), at T 1: homes -0.5 % (2 wins), held-out plans -4.1 % per plan.
# `l2e launch deploy/experiments/train_mix_plans_no_warmup_seed1.yaml --run-id train_mix_plans_no_warmup_seed1`
base: train_mix_plans_no_warmup.yaml
run_name: train_mix_plans_no_warmup_seed1
seed: 1
