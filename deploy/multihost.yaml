# Two or more machines, peer to peer: the learner listens on the network, actors connect to it.
# Learner host:  l2e learner deploy/multihost.yaml --run-dir runs/multihost
# Actor hosts:   l2e actor deploy/multihost.yaml --id 0   (a distinct --id per actor)
# Replace 10.0.0.1 with the learner host's address. Use tls/ endpoints off a trusted network
# (see docs/distributed.md, "Security").
run_name: multihost
transport:
  mode: peer
  listen: ["tcp/0.0.0.0:7447"]
actor_transport:
  mode: peer
  connect: ["tcp/10.0.0.1:7447"]
actors:
  count: 4
