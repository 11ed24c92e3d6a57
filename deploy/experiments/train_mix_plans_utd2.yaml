# As deploy/train_mix_plans.yaml (the shipped config), but two SAC updates per decision instead of
# one: the same 9,600 decisions, 19,200 updates. The picked epochs of the shipped config's runs
# (24-25 of 40) hint that more data stops helping; does fitting the same data harder?
# One run, not kept (docs/results.md): 43 min; Table I +0.2 % (4 wins), held-out plans -1.0 % per plan.
# `l2e launch deploy/experiments/train_mix_plans_utd2.yaml --run-id train_mix_plans_utd2`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_utd2
schedule: {updates_per_step: 2.0}
