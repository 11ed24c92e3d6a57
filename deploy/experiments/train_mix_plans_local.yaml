# As deploy/experiments/train_mix_plans_lookahead.yaml (all 22 viewpoint features), and each viewpoint's score
# also reads the encoder's first three feature maps sampled where the viewpoint is in the image
# (model.local_features): the map around a goal, which the global pooling of the image loses.
# One run of two, not kept (docs/results.md): 25.4 min; Table I +2.0 % at T 0.3 (3 wins), held-out
# plans -1.4 % per plan: inside the shipped config's spread.
# `l2e launch deploy/experiments/train_mix_plans_local.yaml --run-id train_mix_plans_local`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_local
learner:
  model: {local_features: true, viewpoint_features: 22}
