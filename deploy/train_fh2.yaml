# The paper's training run on this 2-core machine (docs/results.md): NF demonstrations and BC in
# furnished_home_2, then discrete SAC in furnished_home_2 with random start poses.
# `l2e launch deploy/train_fh2.yaml --run-id train_fh2`
run_name: train_fh2
sim:
  home: furnished_home_2
  state:
    image_size_px: 96         # 1.5x the updates/s of 128 px on 2 cores (bench/learner_speed.py)
learner:
  threads: 2                  # the actor waits for credits most of the time: give the learner both cores
  replay_capacity: 40000
  bc:
    demo_episodes: 8
    updates: 1500
  sac:
    # kappa 0.8 (the default) kept the policy near uniform over ~10 viewpoints; sampled afresh each
    # second, the robot dithered between goals and training episodes fell to 40 m2; 0.3 still
    # switched goals on most decisions (docs/results.md)
    target_entropy_scale: 0.15
schedule:
  sac_env_steps: 9600          # 40 epochs of 240 decisions (about 4 min of sim interaction each)
  updates_per_step: 1.0        # the actor waits for the learner (credits): one update per decision
  weights_every_updates: 50
  train_homes: [furnished_home_2]
learner_loop:
  checkpoint_period_s: 60
actors:
  count: 1
  log_maps_every: 10
