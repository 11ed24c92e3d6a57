# As deploy/train_mix_plans.yaml (the shipped config), but gamma 0.95: a horizon of about 20 s
# instead of 50. gamma 0.99 (deploy/experiments/train_mix_plans_gamma99.yaml) lost every home: is the
# shipped horizon already too long for a critic fit on 9,600 decisions?
# One run, not kept (docs/results.md): Table I -0.6 % (3 wins), held-out plans -2.0 % per plan.
# `l2e launch deploy/experiments/train_mix_plans_gamma95.yaml --run-id train_mix_plans_gamma95`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_gamma95
learner:
  sac: {gamma: 0.95}
