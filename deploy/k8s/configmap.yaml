# The service config every daemon loads; must equal deploy/configs/service_cluster.pbtxt
# (tests/deploy/check_manifests.py checks it). kubectl apply -f deploy/k8s/
apiVersion: v1
kind: ConfigMap
metadata:
  name: spirl-config
data:
  service.pbtxt: |
    # spirl.proto.ServiceConfig for deploy/k8s/: daemons in pods reached through Services, with
    # CURVE encryption and a client allow-list (keys mounted from the spirl-keys Secret).
    train {
      run { run_dir: "/runs/cluster" seed: 0 }
      skill_model: "/models/pretrain"
      env { layout: "demo" episode_length: 2000 goal_radius: 1.0 }
      agent { method: SPIRL }
      env_steps: 300000
    }
    replay { bind: "tcp://0.0.0.0:7460" checkpoint_every_s: 30 }
    learner { replay: "tcp://spirl-replay:7460" params_bind: "tcp://0.0.0.0:7461" snapshot_bind: "tcp://0.0.0.0:7462" }
    actor { replay: "tcp://spirl-replay:7460" params: "tcp://spirl-learner:7461" snapshot: "tcp://spirl-learner:7462" }
    security {
      server_key: "/keys/server.key"
      authorized_clients: "/keys/clients"
      client_key: "/keys/client.key"
      server_public_key: "/keys/server.pub"
    }
