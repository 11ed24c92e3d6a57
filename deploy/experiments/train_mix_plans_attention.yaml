# As deploy/train_mix_plans.yaml (the shipped config: NF+IG demonstrates, no tour columns), but the
# scoring heads see every viewpoint at once (#26): `model.scoring: attention`, a small transformer
# encoder over the viewpoint tokens (l2e/common/model.py, AttentionScoringHead), so a viewpoint's
# score can depend on where the others are. One change against the shipped config; three seeds.
# `make train-many RUNS="train_mix_plans_attention train_mix_plans_attention_seed1 train_mix_plans_attention_seed2"`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_attention
learner:
  model: {scoring: attention}
  compile: true   # the image encoder compiled: 1.5x the SAC updates/s on 2 cores (docs/learning.md)
