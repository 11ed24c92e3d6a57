# Table II's `no entropy` for the shipped config: deploy/train_mix_plans.yaml with alpha fixed at 0.
# This one with seed 1: does its level held-out floor plans (Table II) hold for another run?
# `l2e launch deploy/experiments/train_mix_plans_no_entropy_seed1.yaml --run-id train_mix_plans_no_entropy_seed1`
base: train_mix_plans_no_entropy.yaml
run_name: train_mix_plans_no_entropy_seed1
seed: 1
