# As deploy/train_mix_plans.yaml (the shipped config), with more of the training in real plans: there
# half the episodes were plans but, being short, only 32 % of the SAC decisions (48 % furnished_home_2).
# `l2e launch deploy/experiments/train_mix_plans_more.yaml --run-id train_mix_plans_more`
run_name: train_mix_plans_more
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
  # six episodes in eight in train-half plans: about 60 % of the decisions (plan episodes are short)
  train_homes: [furnished_home_2, "plans:../shared/maps/floorplans#train", "plans:../shared/maps/floorplans#train", "plans:../shared/maps/floorplans#train", generated, "plans:../shared/maps/floorplans#train", "plans:../shared/maps/floorplans#train", "plans:../shared/maps/floorplans#train"]
learner_loop:
  checkpoint_period_s: 60
actors:
  count: 1
  log_maps_every: 10
transport:
  listen: ["tcp/127.0.0.1:7490"]
actor_transport:
  connect: ["tcp/127.0.0.1:7490"]
