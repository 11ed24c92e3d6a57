# As deploy/experiments/train_mix_plans_attention.yaml (the attention scoring heads), but the quarter
# of the episodes that were in generated furnished homes is in large generated homes instead
# (`large-train`: seeds apart from the evaluation suite's `large`), as the tour config does (#26).
# The attention head trained in no large home and thrashed between goals in the large suite (one of
# its three seeds switched goals 651 times per episode there). One change; three seeds.
# `make train-many RUNS="train_mix_plans_attention_large train_mix_plans_attention_large_seed1 train_mix_plans_attention_large_seed2"`
base: train_mix_plans_attention.yaml
run_name: train_mix_plans_attention_large
schedule:
  train_homes: [furnished_home_2, "plans:../shared/maps/floorplans#train", large-train, "plans:../shared/maps/floorplans#train"]
