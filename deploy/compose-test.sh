#!/usr/bin/env bash
# The docker-compose cluster tested for real (CI runs this): builds a debian:bookworm base
# image when none exists (debootstrap + docker import: there is no registry here), starts
# dockerd when none is running, builds the spirl image, brings up replay, learner, evaluator
# and 2 actors on a tiny pretrained model, checks that transitions flow and parameter
# versions increase, kills an actor container and checks that it comes back and the data keep
# flowing, then tears down everything it started.
# Usage: deploy/compose-test.sh   (root; needs build/spirl: the image, the tiny model)
#        FROM_SOURCE=1 deploy/compose-test.sh   (the image compiles spirl itself)
set -euo pipefail
cd "$(dirname "$0")/.."
EXTRA_PACKAGES="docker.io docker-compose debootstrap" scripts/install-deps.sh
PROJECT=spirlcompose
WORK=$(mktemp -d /tmp/spirl-compose.XXXXXX)
DOCKERD_PID=""
compose() { SPIRL_MODEL="$WORK/skills" docker-compose -p "$PROJECT" -f deploy/docker-compose.yml "$@"; }
cleanup() {
  compose down -v --remove-orphans >/dev/null 2>&1 || true
  if [ -n "$DOCKERD_PID" ]; then kill "$DOCKERD_PID" 2>/dev/null || true; fi
  rm -rf "$WORK"
}
trap cleanup EXIT
fail() { echo "compose-test: FAILED: $*" >&2; compose logs --tail=30 >&2 || true; exit 1; }
# Polls `$@` every 2 s for up to $TIMEOUT seconds.
wait_for() { local t=0; until "$@"; do t=$((t + 2)); [ "$t" -ge "${TIMEOUT:-180}" ] && return 1; sleep 2; done; }

if ! docker info >/dev/null 2>&1; then
  dockerd >"$WORK/dockerd.log" 2>&1 &
  DOCKERD_PID=$!
  if ! TIMEOUT=60 wait_for docker info >/dev/null 2>&1; then
    # A machine that cannot run a docker daemon at all (no privileges for it) cannot run this
    # test; say so loudly rather than pass or fail silently.
    tail -n 5 "$WORK/dockerd.log" >&2
    echo "compose-test: SKIPPED: dockerd cannot start on this machine (see above)"
    exit 0
  fi
fi
if ! docker image inspect debian:bookworm >/dev/null 2>&1; then
  echo "compose-test: building the debian:bookworm base image (debootstrap)"
  debootstrap --variant=minbase bookworm "$WORK/rootfs" http://deb.debian.org/debian >"$WORK/debootstrap.log"
  tar -C "$WORK/rootfs" -c . | docker import - debian:bookworm >/dev/null
  rm -rf "$WORK/rootfs"
fi

# A tiny skill model (seconds) for the containers to mount.
build/spirl collect --out "$WORK/maze.spirlds" -n 100 >/dev/null
build/spirl pretrain --dataset "$WORK/maze.spirlds" --run-dir "$WORK/skills" --steps 200 >/dev/null
chmod -R a+rX "$WORK"

# The image takes the host's build/spirl (Dockerfile target `prebuilt`), so CI compiles the
# tree once; FROM_SOURCE=1 builds the default image, which compiles spirl inside.
if [ "${FROM_SOURCE:-0}" = 1 ]; then
  compose build --quiet
else
  docker build -q -f deploy/Dockerfile --target prebuilt -t spirl:latest . >/dev/null
fi
compose up -d --no-build --scale actor=2
# Ask the replay for its stats from inside the compose network.
stats() { compose exec -T replay spirl stats tcp://127.0.0.1:7460 --timeout-ms 2000 2>/dev/null; }
field() { stats | python3 -c "import json,sys; print(int(json.load(sys.stdin).get('$1', 0)))" 2>/dev/null || echo 0; }
transitions_above() { [ "$(field insertedTransitions)" -gt "$1" ]; }
version_above() { [ "$(field newestPolicyVersion)" -gt "$1" ]; }
restarted_and_running() {
  local state
  state=$(docker inspect -f '{{.State.Running}} {{.RestartCount}}' "$1")
  [ "${state%% *}" = true ] && [ "${state##* }" -ge 1 ]
}
TIMEOUT=240 wait_for transitions_above 300 || fail "no transitions reached the replay"
v1=$(field newestPolicyVersion)
TIMEOUT=240 wait_for version_above "$v1" || fail "parameter versions do not increase (stuck at $v1)"
echo "compose-test: transitions flow; policy version $v1 -> $(field newestPolicyVersion)"

actor=$(compose ps -q actor | awk "NR == 1")
before=$(field insertedTransitions)
# Crash it: SIGKILL its process from outside (`docker kill` counts as a manual stop, which
# restart policies leave alone).
kill -9 "$(docker inspect -f '{{.State.Pid}}' "$actor")"
TIMEOUT=120 wait_for restarted_and_running "$actor" || fail "the killed actor did not come back"
TIMEOUT=120 wait_for transitions_above $((before + 200)) || fail "transitions stopped after the actor restart"
echo "compose-test: the killed actor restarted ($(docker inspect -f '{{.RestartCount}}' "$actor") restart(s)); transitions keep flowing"
echo "compose-test: OK"
