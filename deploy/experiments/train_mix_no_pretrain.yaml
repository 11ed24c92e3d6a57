# Table II's `no pretraining`: deploy/experiments/train_mix_switch.yaml without behaviour cloning (a random
# encoder; the actor still acts as NF until the first weights arrive).
# `l2e launch deploy/experiments/train_mix_no_pretrain.yaml --run-id train_mix_no_pretrain`
base: ../train_fh2.yaml
run_name: train_mix_no_pretrain
learner: {pretrain: false}
schedule:
  train_homes: [furnished_home_2, generated]
sim: {switch_penalty_m2: 0.5}
