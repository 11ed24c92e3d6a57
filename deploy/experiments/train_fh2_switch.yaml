# The paper's training run on this 2-core machine (docs/results.md): NF demonstrations and BC in
# furnished_home_2, then discrete SAC in furnished_home_2 with random start poses; a goal switch
# costs 0.5 m2 of reward (docs/results.md: the dithering it removes).
# `l2e launch deploy/experiments/train_fh2_switch.yaml --run-id train_fh2_switch`
base: ../train_fh2.yaml
run_name: train_fh2_switch
sim: {switch_penalty_m2: 0.5}
