# As deploy/experiments/train_mix_plans_lookahead.yaml (all 22 viewpoint features), and each viewpoint's score
# also reads the encoder's first three feature maps sampled where the viewpoint is in the image
# (model.local_features): the map around a goal, which the global pooling of the image loses.
# This one with seed 3: the fourth run of the config, trained with both framework fixes. Not kept
# (docs/results_log.md): 24.0 min; Table I -0.8 % at T 0.5 (2 wins), held-out plans over three
# seeds -0.0 % per plan. The config's four runs average +1.8 % on the homes.
# `l2e launch deploy/experiments/train_mix_plans_local_seed3.yaml --run-id train_mix_plans_local_seed3`
base: train_mix_plans_local.yaml
run_name: train_mix_plans_local_seed3
seed: 3
