# As deploy/train_mix_plans.yaml (the shipped config), but the image also marks every pixel the
# robot has passed through (sim.state.path_in_image), read as a fourth input channel
# (learner.model.path_channel): where it has already been, which the map alone does not say.
# One run, not kept (docs/results.md): Table I -0.4 % at T 0.5 (3 wins; empty_home_1 -5.0 %), held-out
# plans -1.2 % per plan.
# `l2e launch deploy/experiments/train_mix_plans_path.yaml --run-id train_mix_plans_path`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_path
learner:
  model: {path_channel: true}
sim:
  state: {path_in_image: true}
