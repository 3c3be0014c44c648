# The learner: publishes snapshots to the actors and checkpoints into the shared run
# directory; a restarted pod resumes from its checkpoint.
apiVersion: v1
kind: Service
metadata:
  name: spirl-learner
spec:
  selector: {app: spirl, role: learner}
  ports:
    - {name: params, port: 7461, targetPort: 7461}
    - {name: snapshot, port: 7462, targetPort: 7462}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: spirl-learner
spec:
  replicas: 1
  strategy: {type: Recreate}
  selector: {matchLabels: {app: spirl, role: learner}}
  template:
    metadata: {labels: {app: spirl, role: learner}}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001, fsGroup: 10001}
      containers:
        - name: learner
          image: spirl:latest
          command: ["sh", "-c"]
          args:
            - R=; [ -f /runs/cluster/learner_checkpoint.spirlts ] && R=--resume;
              exec spirl learner /etc/spirl-config/service.pbtxt $R --endpoint-file /tmp/endpoints
          ports: [{containerPort: 7461, name: params}, {containerPort: 7462, name: snapshot}]
          readinessProbe: {exec: {command: ["test", "-s", "/tmp/endpoints"]}, periodSeconds: 5}
          resources: {requests: {cpu: "1", memory: 2Gi}}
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
              - {key: server.key, path: server.key}
              - {key: server.pub, path: server.pub}
              - {key: client.key, path: client.key}
              - {key: client.pub, path: clients/client.pub}
        - name: runs
          persistentVolumeClaim: {claimName: spirl-runs}
        - name: models
          persistentVolumeClaim: {claimName: spirl-models}
