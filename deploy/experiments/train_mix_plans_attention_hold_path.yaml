# As deploy/experiments/train_mix_plans_attention_hold.yaml, with the stuck clock measured along the
# path (`sim.progress_along_path`, #26): a goal whose path leads away from it round a wall is no
# longer blacklisted on the way after 4 s of a growing straight line. The hold config's actors keep
# a goal until it is reached, gone or blacklisted, so that rule decided when many of its decisions
# ended; played with it, the hold config's 2x policies (trained without) gained on the large suite
# (docs/results.md, "The stuck clock along the path"). Trained, picked (pick-epoch --set
# sim.progress_along_path=true) and evaluated (bench --set sim.progress_along_path=true, the rules
# with it too) under the same rule.
# Measured, three seeds (2026-12-24, docs/results.md "Trained with it: three seeds"): large suite
# at 6x AUC -0.3 / -5.1 / -2.1 % against the tour (-2.5 ± 6.0 %), median T90 +11.8 / +5.0 / -5.2 %
# against NF+IG (+3.8 ± 21.2 %); built-in homes -4.1 ± 3.2 %, held-out plans -8.2 ± 2.5 % against
# the best rule; 0 collisions. Level with the straight-line config's 2x seeds played with the rule:
# no goal met. (Both stuck-clock rules are on by default since 2026-12-25; this config trained with
# fresh goal clocks, named below so that it keeps its meaning.)
# `make train-many RUNS="train_mix_plans_attention_hold_path train_mix_plans_attention_hold_path_seed1
#   train_mix_plans_attention_hold_path_seed2" PICK="--home furnished_home_2 --seeds 8 --last 24
#   --temperatures 1,0.5,0.3 --set sim.progress_along_path=true"`
base: train_mix_plans_attention_hold.yaml
run_name: train_mix_plans_attention_hold_path
sim:
  progress_along_path: true
  keep_returned_goal_clocks: false
