# As deploy/experiments/train_mix_plans_lookahead.yaml (all 22 viewpoint features), and each viewpoint's score
# also reads the encoder's first three feature maps sampled where the viewpoint is in the image
# (model.local_features): the map around a goal, which the global pooling of the image loses.
# This one with seed 3: the fourth run of the config, trained with both framework fixes. Not kept
# (docs/results_log.md): 24.0 min; Table I -0.8 % at T 0.5 (2 wins), held-out plans over three
# seeds -0.0 % per plan. The config's four runs average +1.8 % on the homes.
# `l2e launch deploy/experiments/train_mix_plans_local_seed3.yaml --run-id train_mix_plans_local_seed3`
run_name: train_mix_plans_local_seed3
seed: 3                       # the actors' envs and sampling; the learner's below
sim:
  home: furnished_home_2
  switch_penalty_m2: 0.5      # about one second of exploring: leaving a live goal must pay for itself
  state:
    image_size_px: 96         # 1.5x the updates/s of 128 px on 2 cores (bench/learner_speed.py)
learner:
  seed: 3
  model:
    viewpoint_features: 22    # all of them (17: the shipped policy's)
    local_features: true
  threads: 2                  # the actor waits for credits most of the time: give the learner both cores
  replay_capacity: 40000
  bc:
    demo_episodes: 8
    updates: 1500
    expert: nfig              # the best baseline on average (docs/baselines.md)
    keep_policy_head: true
  sac:
    # kappa 0.8 (the default) kept the policy near uniform over ~10 viewpoints; sampled afresh each
    # second, the robot dithered between goals and training episodes fell to 40 m2 (docs/results.md)
    target_entropy_scale: 0.15
    critic_warmup_updates: 1000   # about 4 epochs of the cloned policy's own data
schedule:
  sac_env_steps: 9600          # 40 epochs of 240 decisions (about 4 min of sim interaction each)
  updates_per_step: 1.0        # the actor waits for the learner (credits): one update per decision
  weights_every_updates: 50
  # half the episodes in real apartments: a random plan of the shared folder's train half (a hash
  # of the file name picks the half; `l2e bench --homes plans:...#heldout` judges the other half),
  # a quarter in furnished_home_2 and a quarter in generated (furnished) homes. The path is taken
  # from the directory `l2e launch` runs in (the repository root).
  train_homes: [furnished_home_2, "plans:../shared/maps/floorplans#train", generated, "plans:../shared/maps/floorplans#train"]
learner_loop:
  checkpoint_period_s: 60
actors:
  count: 1
  log_maps_every: 10
transport:
  listen: ["tcp/127.0.0.1:7530"]
actor_transport:
  connect: ["tcp/127.0.0.1:7530"]
