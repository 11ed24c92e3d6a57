# As deploy/experiments/train_mix_plans_attention_hold_recheck.yaml, with seed 1: #26 judges a
# config on three training seeds, not one run.
base: train_mix_plans_attention_hold_recheck.yaml
run_name: train_mix_plans_attention_hold_recheck_seed1
seed: 1
