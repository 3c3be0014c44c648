# Tested for real by deploy/compose-test.sh (CI runs it) and checked structurally by
# tests/deploy/check_manifests.py.
# A local cluster of spirl containers on one machine: replay, learner, evaluator and a
# scalable actor service sharing one run directory. Needs a pretrained skill model in
# ../runs/pretrain (scripts/demo.sh or `spirl pretrain`), or at $SPIRL_MODEL.
#   docker-compose -f deploy/docker-compose.yml up --build --scale actor=2
# The containers talk over compose's private network, binding 0.0.0.0 with --insecure; use
# deploy/configs/service_cluster.pbtxt's CURVE settings (see docs/deploy.md) on shared networks.
version: "2.4"

x-spirl: &spirl
  image: spirl:latest
  volumes:
    - runs:/runs
    - ${SPIRL_MODEL:-../runs/pretrain}:/models/pretrain:ro
    - ./configs/service_compose.pbtxt:/etc/spirl/service.pbtxt:ro
  restart: on-failure

services:
  replay:
    <<: *spirl
    build: {context: .., dockerfile: deploy/Dockerfile}   # the one image every service runs
    entrypoint: ["sh", "-c", "touch /tmp/expect-endpoints && exec spirl replay /etc/spirl/service.pbtxt --insecure --endpoint-file /tmp/endpoints"]
  learner:
    <<: *spirl
    depends_on: [replay]
    # The runs volume holds the learner's checkpoint; a restarted container resumes from it.
    entrypoint: ["sh", "-c", "touch /tmp/expect-endpoints; R=; [ -f /runs/compose/learner_checkpoint.spirlts ] && R=--resume; exec spirl learner /etc/spirl/service.pbtxt --insecure $$R --endpoint-file /tmp/endpoints"]
  evaluator:
    <<: *spirl
    depends_on: [learner]
    command: ["actor", "/etc/spirl/service.pbtxt", "--eval"]
  actor:
    <<: *spirl
    depends_on: [replay, learner]
    # Each replica needs its own id: compose's hostname is unique per replica.
    entrypoint: ["sh", "-c", "exec spirl actor /etc/spirl/service.pbtxt --id $$(hostname | cksum | cut -c1-6)"]

volumes:
  runs: {}
