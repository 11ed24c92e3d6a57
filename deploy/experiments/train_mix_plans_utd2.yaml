# As deploy/train_mix_plans.yaml (the shipped config), but two SAC updates per decision instead of
# one: the same 9,600 decisions, 19,200 updates. The picked epochs of the shipped config's runs
# (24-25 of 40) hint that more data stops helping; does fitting the same data harder?
# One run, not kept (docs/results.md): 43 min; Table I +0.2 % (4 wins), held-out plans -1.0 % per plan.
# `l2e launch deploy/experiments/train_mix_plans_utd2.yaml --run-id train_mix_plans_utd2`
run_name: train_mix_plans_utd2
sim:
  home: furnished_home_2
  switch_penalty_m2: 0.5      # about one second of exploring: leaving a live goal must pay for itself
  state:
    image_size_px: 96         # 1.5x the updates/s of 128 px on 2 cores (bench/learner_speed.py)
learner:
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
  updates_per_step: 2.0        # two updates per decision (the shipped config: one)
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
  listen: ["tcp/127.0.0.1:7512"]
actor_transport:
  connect: ["tcp/127.0.0.1:7512"]
