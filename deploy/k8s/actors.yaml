# The actors (a StatefulSet, so every pod has a stable ordinal for its actor id, and a
# restarted actor continues its sequence numbers) and the evaluator.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: spirl-actor
spec:
  serviceName: spirl-actor
  replicas: 4
  podManagementPolicy: Parallel
  selector: {matchLabels: {app: spirl, role: actor}}
  template:
    metadata: {labels: {app: spirl, role: actor}}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001}
      containers:
        - name: actor
          image: spirl:latest
          command: ["sh", "-c"]
          args: ["exec spirl actor /etc/spirl-config/service.pbtxt --id ${HOSTNAME##*-}"]
          resources: {requests: {cpu: "1", memory: 1Gi}}
          volumeMounts:
            - {name: config, mountPath: /etc/spirl-config}
            - {name: keys, mountPath: /keys, readOnly: true}
            - {name: models, mountPath: /models, readOnly: true}
      volumes:
        - name: config
          configMap: {name: spirl-config}
        - name: keys
          secret:
            secretName: spirl-keys
            items:
              - {key: server.pub, path: server.pub}
              - {key: client.key, path: client.key}
        - name: models
          persistentVolumeClaim: {claimName: spirl-models}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: spirl-evaluator
spec:
  replicas: 1
  selector: {matchLabels: {app: spirl, role: evaluator}}
  template:
    metadata: {labels: {app: spirl, role: evaluator}}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001, fsGroup: 10001}
      containers:
        - name: evaluator
          image: spirl:latest
          args: ["actor", "/etc/spirl-config/service.pbtxt", "--eval"]
          resources: {requests: {cpu: "1", memory: 1Gi}}
          volumeMounts:
            - {name: config, mountPath: /etc/spirl-config}
            - {name: keys, mountPath: /keys, readOnly: true}
            - {name: runs, mountPath: /runs}
            - {name: models, mountPath: /models, readOnly: true}
      volumes:
        - name: config
          configMap: {name: spirl-config}
        - name: keys
          secret:
            secretName: spirl-keys
            items:
              - {key: server.pub, path: server.pub}
              - {key: client.key, path: client.key}
        - name: runs
          persistentVolumeClaim: {claimName: spirl-runs}
        - name: models
          persistentVolumeClaim: {claimName: spirl-models}
