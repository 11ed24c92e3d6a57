# As deploy/train_mix_plans.yaml (the shipped config), but the scoring net reads all 22 viewpoint
# features: the 17 of the shipped policy plus five that look past the next goal (isolation, others
# within 3 m, a two-step nearest-first tour through it, the unknown area at twice the window, seconds
# the robot already spent near it; l2e/explore/state.py). The critics' argmax plays no better than
# the policy (docs/results.md): do values that know more about what comes after help?
# One run, not kept (docs/results.md): 24.3 min; Table I +1.2 % (3 wins; empty_home_1 won, +0.7 %),
# held-out plans -1.7 % per plan: inside the shipped config's spread.
# `l2e launch deploy/experiments/train_mix_plans_lookahead.yaml --run-id train_mix_plans_lookahead`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_lookahead
learner:
  model: {viewpoint_features: 22}
