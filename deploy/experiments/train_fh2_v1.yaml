# The paper's training run on this 2-core machine (docs/results.md): NF demonstrations and BC in
# furnished_home_2, then discrete SAC in furnished_home_2 with random start poses.
# `l2e launch deploy/experiments/train_fh2_v1.yaml --run-id train_fh2_v1` (the first run: Table II)
run_name: train_fh2_v1
sim:
  home: furnished_home_2
learner:
  threads: 1
  replay_capacity: 20000
  bc:
    demo_episodes: 8
    updates: 1500
  sac:
    # kappa 0.8 (the default) kept the policy near uniform over ~10 viewpoints; sampled afresh each
    # second, the robot dithered between goals and training episodes fell to 40 m2 (docs/results.md)
    target_entropy_scale: 0.3
schedule:
  sac_env_steps: 4800          # 20 epochs of 240 decisions (about 4 min of sim interaction each)
  # half an update per decision: the learner, not the simulator, is the bottleneck on 2 cores
  updates_per_step: 0.5
  weights_every_updates: 50
  train_homes: [furnished_home_2]
learner_loop:
  checkpoint_period_s: 60
actors:
  count: 1
  log_maps_every: 10
transport:
  listen: ["tcp/127.0.0.1:7451"]
actor_transport:
  connect: ["tcp/127.0.0.1:7451"]
