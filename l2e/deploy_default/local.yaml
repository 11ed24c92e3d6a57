# The default `l2e launch`: 1 learner + 1 actor, peer to peer on 127.0.0.1, sized for a 2-core laptop.
# A short budget (a few minutes): NF demonstrations, behaviour cloning, then a little SAC.
# Only overrides of RunConfig live here (see l2e/common/run_config.py for every field).
run_name: local
sim:
  home: furnished_home_2
learner:
  threads: 1            # the actor process uses the other core
  replay_capacity: 5000
  bc:
    demo_episodes: 2
    updates: 200
schedule:
  sac_env_steps: 300
  weights_every_updates: 25
  train_homes: [furnished_home_2]
actors:
  count: 1
transport:              # the learner listens on loopback only
  mode: peer
  listen: ["tcp/127.0.0.1:7447"]
actor_transport:        # actors connect to the learner
  mode: peer
  connect: ["tcp/127.0.0.1:7447"]
