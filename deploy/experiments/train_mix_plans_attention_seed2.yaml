# As deploy/experiments/train_mix_plans_attention.yaml (the shipped config with the attention
# scoring heads), with seed 2: #26 judges a config on three training seeds, not one run.
# `make train-many RUNS="train_mix_plans_attention train_mix_plans_attention_seed1 train_mix_plans_attention_seed2"`
base: train_mix_plans_attention.yaml
run_name: train_mix_plans_attention_seed2
seed: 2
