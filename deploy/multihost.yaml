# Two or more machines, peer to peer: the learner listens on the network, actors connect to it.
# Learner host:  l2e learner deploy/multihost.yaml --run-dir runs/multihost
# Actor hosts:   l2e actor deploy/multihost.yaml --id 0   (a distinct --id per actor)
# Replace 10.0.0.1 with the learner host's address. Listening beyond loopback needs
# authentication: the learner accepts only the user:password lines of its dictionary file, and
# each actor host keeps its password in a file readable by it alone (chmod 600), or in
# L2E_ZENOH_PASSWORD. The run secret that signs every message (L2E_RUN_SECRET or
# security.secret_file) must be the same on every host. docs/distributed.md, "Security model".
run_name: multihost
transport:
  mode: peer
  listen: ["tcp/0.0.0.0:7447"]
  dictionary_file: /etc/l2e/zenoh-users      # lines like  actor:<password>
actor_transport:
  mode: peer
  connect: ["tcp/10.0.0.1:7447"]
  user: actor
  password_file: /etc/l2e/zenoh-password
actors:
  count: 4
