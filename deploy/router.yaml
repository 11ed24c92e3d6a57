# Everyone connects through one zenoh router (clients never talk to each other directly).
# Router host:   l2e router deploy/router.yaml --listen tcp/0.0.0.0:7447
# Learner:       l2e learner deploy/router.yaml
# Actors:        l2e actor deploy/router.yaml --id N
# Replace router.l2e.svc with the router's address (in Kubernetes: the router Service's name).
# The router accepts the user:password lines of transport.dictionary_file; the learner and the
# actors present theirs (files readable by them alone, or L2E_ZENOH_PASSWORD). In Kubernetes both
# files come from the Secret `l2e-auth` mounted at /etc/l2e (deploy/k8s/).
run_name: cluster
transport:
  mode: client
  connect: ["tcp/router.l2e.svc:7447"]
  user: learner
  password_file: /etc/l2e/zenoh-password
  dictionary_file: /etc/l2e/zenoh-users       # read by `l2e router` (it listens); the learner only connects
actor_transport:
  mode: client
  connect: ["tcp/router.l2e.svc:7447"]
  user: actor
  password_file: /etc/l2e/zenoh-password
actors:
  count: 8
