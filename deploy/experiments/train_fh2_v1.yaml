# The paper's training run on this 2-core machine (docs/results.md): NF demonstrations and BC in
# furnished_home_2, then discrete SAC in furnished_home_2 with random start poses.
# `l2e launch deploy/experiments/train_fh2_v1.yaml --run-id train_fh2_v1` (the first run: Table II)
base: ../train_fh2.yaml
run_name: train_fh2_v1
learner:
  replay_capacity: 20000
  sac: {target_entropy_scale: 0.3}
  threads: 1
schedule: {sac_env_steps: 4800, updates_per_step: 0.5}
sim:
  state: {image_size_px: 128}
