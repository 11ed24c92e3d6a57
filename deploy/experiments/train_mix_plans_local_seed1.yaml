# As deploy/experiments/train_mix_plans_lookahead.yaml (all 22 viewpoint features), and each viewpoint's score
# also reads the encoder's first three feature maps sampled where the viewpoint is in the image
# (model.local_features): the map around a goal, which the global pooling of the image loses.
# This one with seed 1 (one run of a config varies by about 3 points on the homes).
# Not kept (docs/results.md): 28.1 min; Table I +4.2 % at T 0.5, all five homes won (+0.8 to +9.9 %),
# but held-out plans -2.6 % per plan, below the shipped policy.
# `l2e launch deploy/experiments/train_mix_plans_local_seed1.yaml --run-id train_mix_plans_local_seed1`
base: train_mix_plans_local.yaml
run_name: train_mix_plans_local_seed1
seed: 1
