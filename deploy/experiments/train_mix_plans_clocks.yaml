# As deploy/train_mix_plans.yaml (the shipped config), trained under the framework #26's goal
# benches play: the two defaults of 2026-12-24 (the retrace, the diagonal fallback), a goal returned
# to before the map grows resuming its stuck clock (`sim.keep_returned_goal_clocks`, on by default
# since 2026-12-25) and the stuck clock's approach measured along the path
# (`sim.progress_along_path`, off by default, set by every goal bench). All four are named so that
# the config keeps its meaning if a default moves. The shipped config's three runs under the older
# rules are `train_mix_plans_defaults*`; played with these two they were level with the rules at
# the short budgets and reached 90 % of the large homes 10.2 ± 8.1 % sooner than the best rule
# (docs/results.md): does training under them move that?
# `make train-many RUNS="train_mix_plans_clocks train_mix_plans_clocks_seed1 train_mix_plans_clocks_seed2"
#   PICK="--home furnished_home_2 --seeds 8 --last 24 --temperatures 1,0.5,0.3 --set sim.progress_along_path=true"`
base: ../train_mix_plans.yaml
run_name: train_mix_plans_clocks
sim:
  progress_along_path: true
  keep_returned_goal_clocks: true
  navigation: {retrace_m: 20.0}
  viewpoints: {diagonal_fallback: true}
