# As deploy/experiments/train_mix_plans_attention.yaml (the shipped config with the attention scoring
# heads), but each head's attention is also biased by the viewpoint pairs' offsets and distances
# (`model.attention_relative`, ARiADNE-style): a token no longer has to work out from its own
# features where the others lie. Its three seeds are trained: level with the attention head, no gain
# (docs/results.md).
# `make train-many RUNS="train_mix_plans_attention_relative train_mix_plans_attention_relative_seed1 train_mix_plans_attention_relative_seed2"`
base: train_mix_plans_attention.yaml
run_name: train_mix_plans_attention_relative
learner:
  model: {attention_relative: true}
