apiVersion: v1
kind: Namespace
metadata: {name: l2e}
