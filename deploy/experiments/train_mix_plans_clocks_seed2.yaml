# As deploy/experiments/train_mix_plans_clocks.yaml, with seed 2: #26 judges a config on three
# training seeds, not one run.
base: train_mix_plans_clocks.yaml
run_name: train_mix_plans_clocks_seed2
seed: 2
