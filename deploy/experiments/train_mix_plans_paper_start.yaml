# Table II's `paper's start` for the shipped config: deploy/train_mix_plans.yaml with the paper's
# pretraining instead of ours: NF demonstrates, every head is re-initialized after BC (only the
# encoder is kept) and SAC starts at once (no critic warm-up). It ablates our three changes together.
# `l2e launch deploy/experiments/train_mix_plans_paper_start.yaml --run-id train_mix_plans_paper_start`
base: ../train_fh2.yaml
run_name: train_mix_plans_paper_start
schedule:
  train_homes: [furnished_home_2, 'plans:../shared/maps/floorplans#train', generated, 'plans:../shared/maps/floorplans#train']
sim: {switch_penalty_m2: 0.5}
