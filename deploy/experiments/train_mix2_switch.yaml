# L2E trained for generalization: as deploy/train_fh2.yaml (NF demonstrations and BC, then discrete
# SAC), but two episodes of three, demonstrations included, run in a freshly generated home, and a
# goal switch costs 0.5 m2 of reward (as deploy/experiments/train_fh2_switch.yaml).
# `l2e launch deploy/experiments/train_mix2_switch.yaml --run-id train_mix2_switch`
base: ../train_fh2.yaml
run_name: train_mix2_switch
schedule:
  train_homes: [generated, furnished_home_2, generated]
sim: {switch_penalty_m2: 0.5}
