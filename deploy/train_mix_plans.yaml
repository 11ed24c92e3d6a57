# As deploy/experiments/train_mix_from_nfig.yaml (the shipped config), but half the episodes are in real
# apartment plans instead of generated homes: a policy trained on generated layouts only stayed ~1 %
# below the best rule per plan on HouseExpo (docs/results.md). Judged on the held-out half only.
# `l2e launch deploy/train_mix_plans.yaml --run-id train_mix_plans`
run_name: train_mix_plans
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
