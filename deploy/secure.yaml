# TLS and user/password authentication through a router (the router needs the same settings:
# run it from a config with l2e router-compatible zenoh settings, see docs/distributed.md).
run_name: secure
transport:
  mode: client
  connect: ["tls/router.l2e.svc:7447"]
  tls_root_ca: /etc/l2e/tls/ca.pem
  tls_certificate: /etc/l2e/tls/cert.pem
  tls_private_key: /etc/l2e/tls/key.pem
  user: l2e
  password: change-me
actor_transport:
  mode: client
  connect: ["tls/router.l2e.svc:7447"]
  tls_root_ca: /etc/l2e/tls/ca.pem
  tls_certificate: /etc/l2e/tls/cert.pem
  tls_private_key: /etc/l2e/tls/key.pem
  user: l2e
  password: change-me
