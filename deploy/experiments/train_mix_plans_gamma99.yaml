# As deploy/train_mix_plans.yaml (the shipped config), but gamma 0.99: a horizon of about 100 s
# instead of 50, near the homes' budgets (60-300 s), so that leaving a patch unseen to come back
# for it later costs what it costs at the end of the budget.
# One run, not kept (docs/results.md): Table I -5.0 % (0 wins), held-out plans -1.5 % per plan.
# `l2e launch deploy/experiments/train_mix_plans_gamma99.yaml --run-id train_mix_plans_gamma99`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_gamma99
learner:
  sac: {gamma: 0.99}
