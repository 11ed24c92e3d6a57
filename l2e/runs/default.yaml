# The default run (`l2e launch`, `l2e learner`, `l2e actor` with no config): 1 learner + 1 actor,
# peer to peer on 127.0.0.1 (a port `l2e launch` picks), sized for a 2-core laptop. A short budget
# (a few minutes): NF demonstrations, behaviour cloning, then a little SAC.
# Only overrides of RunConfig live here (l2e/runs/run_config.py has every field); `l2e config`
# prints what a config resolves to. Copy it, or name it as the base of your own:
#   base: <path to this file>   (`l2e config --path` prints it)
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
