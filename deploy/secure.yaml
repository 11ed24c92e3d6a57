# Mutual TLS (each side shows a certificate the CA signed) and user/password through a router:
#   l2e router deploy/secure.yaml --listen tls/0.0.0.0:7447   (it reads transport.dictionary_file)
# docs/distributed.md, "Security model".
run_name: secure
transport:
  mode: client
  connect: ["tls/router.l2e.svc:7447"]
  tls_root_ca: /etc/l2e/tls/ca.pem
  tls_certificate: /etc/l2e/tls/cert.pem
  tls_private_key: /etc/l2e/tls/key.pem
  dictionary_file: /etc/l2e/zenoh-users        # for `l2e router`
  user: l2e
  password_file: /etc/l2e/zenoh-password   # or L2E_ZENOH_PASSWORD; never the password itself
actor_transport:
  mode: client
  connect: ["tls/router.l2e.svc:7447"]
  tls_root_ca: /etc/l2e/tls/ca.pem
  tls_certificate: /etc/l2e/tls/cert.pem
  tls_private_key: /etc/l2e/tls/key.pem
  user: l2e
  password_file: /etc/l2e/zenoh-password   # or L2E_ZENOH_PASSWORD; never the password itself
