# As deploy/experiments/train_mix_plans_defaults.yaml, with seed 1: #26 judges a config on three
# training seeds, not one run.
base: train_mix_plans_defaults.yaml
run_name: train_mix_plans_defaults_seed1
seed: 1
