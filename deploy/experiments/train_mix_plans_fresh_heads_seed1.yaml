# Table II, one start change alone: deploy/train_mix_plans.yaml with fresh heads after BC (only the
# encoder is kept, Sec. II-E) and so no critic warm-up, but NF+IG still demonstrates. Against the
# full run it measures keeping the cloned head; against the paper's start, the expert. Seed 1.
# `l2e launch deploy/experiments/train_mix_plans_fresh_heads_seed1.yaml --run-id train_mix_plans_fresh_heads_seed1`
base: train_mix_plans_fresh_heads.yaml
run_name: train_mix_plans_fresh_heads_seed1
seed: 1
