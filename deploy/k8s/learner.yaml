# The learner: one replica, a volume for checkpoints and MCAP logs (resumes after a reschedule).
apiVersion: v1
kind: PersistentVolumeClaim
metadata: {name: l2e-runs, namespace: l2e}
spec:
  accessModes: [ReadWriteOnce]
  resources: {requests: {storage: 20Gi}}
---
apiVersion: apps/v1
kind: Deployment
metadata: {name: learner, namespace: l2e}
spec:
  replicas: 1
  strategy: {type: Recreate}
  selector: {matchLabels: {app: l2e-learner}}
  template:
    metadata: {labels: {app: l2e-learner}}
    spec:
      containers:
        - name: learner
          image: l2e:latest
          args: ["learner", "/app/deploy/router.yaml", "--run-dir", "/runs/cluster", "--resume"]
          resources: {requests: {cpu: "4", memory: 8Gi}}
          env:
            - name: L2E_RUN_SECRET
              valueFrom: {secretKeyRef: {name: l2e-auth, key: run-secret}}
          volumeMounts:
            - {name: runs, mountPath: /runs}
            - {name: auth, mountPath: /etc/l2e, readOnly: true}
      volumes:
        - name: runs
          persistentVolumeClaim: {claimName: l2e-runs}
        - {name: auth, secret: {secretName: l2e-auth, defaultMode: 0400}}
