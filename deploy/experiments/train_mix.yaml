# L2E trained for generalization: as deploy/train_fh2.yaml (NF demonstrations and BC, then discrete
# SAC), but every other episode, demonstrations included, runs in a freshly generated home.
# `l2e launch deploy/experiments/train_mix.yaml --run-id train_mix`
base: ../train_fh2.yaml
run_name: train_mix
schedule:
  train_homes: [furnished_home_2, generated]
