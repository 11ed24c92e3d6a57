# Table II, one start change alone: deploy/train_mix_plans.yaml without the critic warm-up. NF+IG
# demonstrates and the cloned policy head is kept, but the policy steps from the first SAC update,
# on critics that start from scratch. Against the full run it measures the warm-up alone.
# Table II (docs/results.md), at T 1: homes -1.4 % (1 win), held-out plans -1.0 % per plan.
# `l2e launch deploy/experiments/train_mix_plans_no_warmup.yaml --run-id train_mix_plans_no_warmup`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_no_warmup
learner:
  sac: {critic_warmup_updates: 0}
