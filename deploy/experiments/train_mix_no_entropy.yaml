# Table II's `no entropy`: deploy/experiments/train_mix_switch.yaml with alpha fixed at 0.
# `l2e launch deploy/experiments/train_mix_no_entropy.yaml --run-id train_mix_no_entropy`
base: ../train_fh2.yaml
run_name: train_mix_no_entropy
learner:
  sac: {entropy: false}
schedule:
  train_homes: [furnished_home_2, generated]
sim: {switch_penalty_m2: 0.5}
