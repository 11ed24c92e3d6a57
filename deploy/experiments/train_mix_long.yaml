# L2E trained for generalization: as deploy/train_fh2.yaml (NF demonstrations and BC, then discrete
# SAC), but every other episode, demonstrations included, runs in a freshly generated home, and a
# goal switch costs 0.5 m2 of reward (as deploy/experiments/train_fh2_switch.yaml).
# Twice the SAC decisions and updates of the shipped run (about 40 min on 2 cores): was the
# shorter run still improving?
# `l2e launch deploy/experiments/train_mix_long.yaml --run-id train_mix_long`
base: ../train_fh2.yaml
run_name: train_mix_long
schedule:
  sac_env_steps: 19200
  train_homes: [furnished_home_2, generated]
sim: {switch_penalty_m2: 0.5}
