# As deploy/experiments/train_mix_plans_lookahead.yaml (all 22 viewpoint features), and each viewpoint's score
# also reads the encoder's first three feature maps sampled where the viewpoint is in the image
# (model.local_features): the map around a goal, which the global pooling of the image loses.
# This one with seed 2: the third run of the config, trained with both framework fixes. Not kept
# (docs/results_log.md): 23.0 min; Table I +1.7 % at T 1 (4 wins, empty_home_1 +0.9 %), held-out
# plans over three seeds -0.0 % per plan: level with the shipped policy.
# `l2e launch deploy/experiments/train_mix_plans_local_seed2.yaml --run-id train_mix_plans_local_seed2`
base: train_mix_plans_local.yaml
run_name: train_mix_plans_local_seed2
seed: 2
