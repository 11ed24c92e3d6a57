# Table II's `no entropy` for the shipped config: deploy/train_mix_plans.yaml with alpha fixed at 0.
# `l2e launch deploy/experiments/train_mix_plans_no_entropy.yaml --run-id train_mix_plans_no_entropy`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_no_entropy
learner:
  sac: {entropy: false}
