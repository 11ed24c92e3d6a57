# The zenoh router every learner and actor connects to (deploy/router.yaml).
apiVersion: apps/v1
kind: Deployment
metadata: {name: router, namespace: l2e}
spec:
  replicas: 1
  selector: {matchLabels: {app: l2e-router}}
  template:
    metadata: {labels: {app: l2e-router}}
    spec:
      containers:
        - name: router
          image: l2e:latest
          args: ["router", "/app/deploy/router.yaml", "--listen", "tcp/0.0.0.0:7447"]
          ports: [{containerPort: 7447}]
          volumeMounts: [{name: auth, mountPath: /etc/l2e, readOnly: true}]
      volumes:
        # kubectl -n l2e create secret generic l2e-auth --from-file=zenoh-users --from-file=zenoh-password
        - {name: auth, secret: {secretName: l2e-auth, defaultMode: 0400}}
---
apiVersion: v1
kind: Service
metadata: {name: router, namespace: l2e}
spec:
  selector: {app: l2e-router}
  ports: [{port: 7447, targetPort: 7447}]
