# The replay server: one pod with its own persistent volume for the table checkpoint, so a
# rescheduled pod restores it. Keys come from the spirl-keys Secret (docs/deploy.md).
apiVersion: v1
kind: Service
metadata:
  name: spirl-replay
spec:
  selector: {app: spirl, role: replay}
  ports: [{name: replay, port: 7460, targetPort: 7460}]
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: spirl-replay
spec:
  serviceName: spirl-replay
  replicas: 1
  selector: {matchLabels: {app: spirl, role: replay}}
  template:
    metadata: {labels: {app: spirl, role: replay}}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001, fsGroup: 10001}
      containers:
        - name: replay
          image: spirl:latest
          args: ["replay", "/etc/spirl-config/service.pbtxt", "--endpoint-file", "/tmp/endpoints"]
          ports: [{containerPort: 7460, name: replay}]
          readinessProbe: {exec: {command: ["test", "-s", "/tmp/endpoints"]}, periodSeconds: 5}
          resources: {requests: {cpu: "1", memory: 2Gi}}
          volumeMounts:
            - {name: config, mountPath: /etc/spirl-config}
            - {name: keys, mountPath: /keys, readOnly: true}
            - {name: table, mountPath: /runs/cluster/replay}
      volumes:
        - name: config
          configMap: {name: spirl-config}
        - name: keys
          secret:
            secretName: spirl-keys
            items:
              - {key: server.key, path: server.key}
              - {key: server.pub, path: server.pub}
              - {key: client.pub, path: clients/client.pub}
  volumeClaimTemplates:
    - metadata: {name: table}
      spec:
        accessModes: [ReadWriteOnce]
        resources: {requests: {storage: 10Gi}}
