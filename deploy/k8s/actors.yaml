# Actors: scale with `replicas` (kubectl scale deployment/actors --replicas=32). Each pod takes its
# actor id from its name's hash so ids are distinct; logs go to the pod's own disk.
apiVersion: apps/v1
kind: Deployment
metadata: {name: actors, namespace: l2e}
spec:
  replicas: 8
  selector: {matchLabels: {app: l2e-actor}}
  template:
    metadata: {labels: {app: l2e-actor}}
    spec:
      containers:
        - name: actor
          image: l2e:latest
          command: ["sh", "-c"]
          args: ["exec l2e actor /app/deploy/router.yaml --id $(( $(echo $POD_NAME | cksum | cut -d' ' -f1) % 100000 )) --run-dir /tmp/runs"]
          env:
            - name: POD_NAME
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
            - name: L2E_RUN_SECRET
              valueFrom: {secretKeyRef: {name: l2e-auth, key: run-secret}}
          resources: {requests: {cpu: "1", memory: 2Gi}}
          volumeMounts: [{name: auth, mountPath: /etc/l2e, readOnly: true}]
      volumes:
        # kubectl -n l2e create secret generic l2e-auth --from-file=zenoh-users \
        #   --from-file=zenoh-password --from-literal=run-secret=$(openssl rand -hex 32)
        - {name: auth, secret: {secretName: l2e-auth, defaultMode: 0400}}
