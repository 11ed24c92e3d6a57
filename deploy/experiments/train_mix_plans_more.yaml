# As deploy/train_mix_plans.yaml (the shipped config), with more of the training in real plans: there
# half the episodes were plans but, being short, only 32 % of the SAC decisions (48 % furnished_home_2).
# `l2e launch deploy/experiments/train_mix_plans_more.yaml --run-id train_mix_plans_more`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_more
schedule:
  train_homes: [furnished_home_2, 'plans:../shared/maps/floorplans#train', 'plans:../shared/maps/floorplans#train',
    'plans:../shared/maps/floorplans#train', generated, 'plans:../shared/maps/floorplans#train', 'plans:../shared/maps/floorplans#train',
    'plans:../shared/maps/floorplans#train']
