# L2E trained for generalization: as deploy/train_fh2.yaml (NF demonstrations and BC, then discrete
# SAC), but every other episode, demonstrations included, runs in a freshly generated home, and a
# goal switch costs 0.5 m2 of reward (as deploy/experiments/train_fh2_switch.yaml); 3-step TD targets.
# `l2e launch deploy/experiments/train_mix_nstep.yaml --run-id train_mix_nstep`
base: ../train_fh2.yaml
run_name: train_mix_nstep
learner:
  sac: {n_step: 3}
schedule:
  train_homes: [furnished_home_2, generated]
sim: {switch_penalty_m2: 0.5}
