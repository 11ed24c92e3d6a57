# L2E trained for generalization: as deploy/train_fh2.yaml (NF demonstrations and BC, then discrete
# SAC), but every other episode, demonstrations included, runs in a freshly generated home, and a
# goal switch costs 0.5 m2 of reward (as deploy/experiments/train_fh2_switch.yaml).
# The shipped config with other seeds: how much does one training run vary?
# `l2e launch deploy/experiments/train_mix_seed2.yaml --run-id train_mix_seed2`
base: train_mix.yaml
run_name: train_mix_seed2
seed: 2
sim: {switch_penalty_m2: 0.5}
