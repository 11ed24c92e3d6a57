# Everyone connects through one zenoh router (clients never talk to each other directly).
# Router host:   l2e router --listen tcp/0.0.0.0:7447
# Learner:       l2e learner deploy/router.yaml
# Actors:        l2e actor deploy/router.yaml --id N
# Replace router.l2e.svc with the router's address (in Kubernetes: the router Service's name).
run_name: cluster
transport:
  mode: client
  connect: ["tcp/router.l2e.svc:7447"]
actor_transport:
  mode: client
  connect: ["tcp/router.l2e.svc:7447"]
actors:
  count: 8
