# L2E trained for generalization: as deploy/train_fh2.yaml (NF demonstrations and BC, then discrete
# SAC), but every other episode, demonstrations included, runs in a freshly generated home, and a
# goal switch costs 0.5 m2 of reward (as deploy/experiments/train_fh2_switch.yaml).
# The shipped config with other seeds: how much does one training run vary?
# `l2e launch deploy/experiments/train_mix_seed2.yaml --run-id train_mix_seed2`
run_name: train_mix_seed2
seed: 2                       # the actors' envs and sampling; the learner's below
sim:
  home: furnished_home_2
  switch_penalty_m2: 0.5      # about one second of exploring: leaving a live goal must pay for itself
  state:
    image_size_px: 96         # 1.5x the updates/s of 128 px on 2 cores (bench/learner_speed.py)
learner:
  seed: 2
  threads: 2                  # the actor waits for credits most of the time: give the learner both cores
  replay_capacity: 40000
  bc:
    demo_episodes: 8
    updates: 1500
  sac:
    # kappa 0.8 (the default) kept the policy near uniform over ~10 viewpoints; sampled afresh each
    # second, the robot dithered between goals and training episodes fell to 40 m2 (docs/results.md)
    target_entropy_scale: 0.15
schedule:
  sac_env_steps: 9600          # 40 epochs of 240 decisions (about 4 min of sim interaction each)
  updates_per_step: 1.0        # the actor waits for the learner (credits): one update per decision
  weights_every_updates: 50
  # every other episode in a freshly generated home (seeded per episode): layouts beyond the one
  # training home, for the floor plans the policy never sees
  train_homes: [furnished_home_2, generated]
learner_loop:
  checkpoint_period_s: 60
actors:
  count: 1
  log_maps_every: 10
transport:
  listen: ["tcp/127.0.0.1:7470"]
actor_transport:
  connect: ["tcp/127.0.0.1:7470"]
