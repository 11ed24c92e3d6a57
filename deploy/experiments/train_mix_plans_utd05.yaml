# As deploy/train_mix_plans.yaml (the shipped config), but twice the decisions for the same updates:
# 19,200 SAC decisions, one update per two (9,600 updates, as shipped). Two updates per decision did
# not help (deploy/experiments/train_mix_plans_utd2.yaml), and the critics' argmax says the values know no more
# than the policy plays: do more, more varied episodes (about 570 instead of 284) teach them more?
# `l2e launch deploy/experiments/train_mix_plans_utd05.yaml --run-id train_mix_plans_utd05`, then
# `l2e pick-epoch runs/train_mix_plans_utd05 --home furnished_home_2 --seeds 8 --last 48 --temperatures 1,0.5,0.3`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_utd05
learner: {replay_capacity: 60000}
schedule: {sac_env_steps: 19200, updates_per_step: 0.5, weights_every_updates: 25}
