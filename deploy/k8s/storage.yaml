# Shared volumes: the pretrained skill model (copy runs/pretrain into it) and the run
# directory the learner and evaluator write (metrics, checkpoints, pictures).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: spirl-models
spec:
  accessModes: [ReadOnlyMany]
  resources: {requests: {storage: 1Gi}}
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: spirl-runs
spec:
  accessModes: [ReadWriteMany]
  resources: {requests: {storage: 10Gi}}
