# As deploy/experiments/train_mix_plans_attention_hold_path.yaml, trained with the two framework
# defaults of 2026-12-24 that the path config's three seeds were trained without and only played
# with (docs/results.md, "The retrace out of a closed pocket"): the retrace out of a closed pocket
# (`navigation.retrace_m`) and a viewpoint for a frontier seen as a diagonal ray through a doorway
# (`viewpoints.diagonal_fallback`). Both are on by default; they are named here so that the config
# keeps its meaning if a default moves. Played that way the path config was the steadiest on the
# large suite (AUC -1.7 ± 2.9 % against the tour): does training under them move it?
# `make train-many RUNS="train_mix_plans_attention_hold_path_defaults
#   train_mix_plans_attention_hold_path_defaults_seed1 train_mix_plans_attention_hold_path_defaults_seed2"
#   PICK="--home furnished_home_2 --seeds 8 --last 24 --temperatures 1,0.5,0.3 --set sim.progress_along_path=true"`
base: train_mix_plans_attention_hold_path.yaml
run_name: train_mix_plans_attention_hold_path_defaults
sim:
  navigation: {retrace_m: 20.0}
  viewpoints: {diagonal_fallback: true}
learner:
  # one thread, not the two this config's bases give it: beside the actor on two cores the
  # learner's two threads wait on each other; bench/training_threads.py, in turns on a quiet
  # machine: 5.83 / 5.18 SAC updates/s on 1 thread, 5.11 / 4.58 on 2 (docs/scaling.md)
  threads: 1
