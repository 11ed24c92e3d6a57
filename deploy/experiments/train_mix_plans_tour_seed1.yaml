# As deploy/experiments/train_mix_plans_tour.yaml (the tour planner demonstrates, the tour's view of
# each viewpoint among the features, a quarter of the episodes in large generated homes), with
# seed 1: #26 judges a config on three training seeds, not one run.
# `make train-many RUNS="train_mix_plans_tour train_mix_plans_tour_seed1 train_mix_plans_tour_seed2"`
base: train_mix_plans_tour.yaml
run_name: train_mix_plans_tour_seed1
seed: 1
