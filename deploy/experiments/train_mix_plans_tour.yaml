# As deploy/train_mix_plans.yaml (the shipped config), but learning starts from the strongest rule
# we have (#25): the tour planner demonstrates, and the scoring net reads the tour's view of each
# viewpoint (its place on the shortest open tour and what going there first adds to the tour:
# columns 24-25 of the viewpoint features, l2e/explore/state.py). A quarter of the episodes are in
# large generated homes (`large-train`: seeds apart from the evaluation suite's), where the tour
# matters most. Not yet trained to the end: #26 measures it with three seeds.
# `l2e launch deploy/experiments/train_mix_plans_tour.yaml --run-id train_mix_plans_tour`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_tour
sim:
  state: {tour_features: true}
learner:
  model: {tour_features: true}
  bc: {expert: tour}
schedule:
  train_homes: [furnished_home_2, "plans:../shared/maps/floorplans#train", large-train, "plans:../shared/maps/floorplans#train"]
