# Table II's `no pretraining` for the shipped config: deploy/train_mix_plans.yaml without the
# NF+IG demonstrations and behaviour cloning (a random encoder and policy head). The critic warm-up
# goes with them: it exists to let the critics learn the cloned policy's values before that
# policy moves, and there is no cloned policy here. Everything else is the shipped config's.
# `l2e launch deploy/experiments/train_mix_plans_no_pretrain.yaml --run-id train_mix_plans_no_pretrain`
base: ../train_fh2.yaml
run_name: train_mix_plans_no_pretrain
learner: {pretrain: false}
schedule:
  train_homes: [furnished_home_2, 'plans:../shared/maps/floorplans#train', generated, 'plans:../shared/maps/floorplans#train']
sim: {switch_penalty_m2: 0.5}
