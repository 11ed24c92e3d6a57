# As deploy/train_mix_plans.yaml (the shipped config), trained again with today's framework: the
# retrace out of a closed pocket (`navigation.retrace_m`) and the diagonal fallback
# (`viewpoints.diagonal_fallback`), both on by default since 2026-12-24 and named here so that the
# config keeps its meaning if a default moves. The shipped checkpoint is one run of this config,
# trained with the code of its time; played along the path it was the strongest policy measured on
# #26's goal benches (docs/results.md, "The shipped policy on every goal bench"), so its config is judged on
# three training seeds, not that one run. Its three runs trained with the stuck clock measured in a
# straight line and fresh goal clocks, the defaults of their time (the kept goal clocks are on by
# default since 2026-12-25), so those are named here too.
# `make train-many RUNS="train_mix_plans_defaults train_mix_plans_defaults_seed1 train_mix_plans_defaults_seed2"
#   PICK="--home furnished_home_2 --seeds 8 --last 24 --temperatures 1,0.5,0.3 --set sim.progress_along_path=true"`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_defaults
sim:
  progress_along_path: false
  keep_returned_goal_clocks: false
  navigation: {retrace_m: 20.0}
  viewpoints: {diagonal_fallback: true}
