#!/usr/bin/env bash
# The service's end-to-end figure (issue #18): `spirl run` on the demo config
# (deploy/configs/service_demo_spirl.pbtxt, one update per transition) with a given binary and
# learner thread count, and its steady rate: the mean of the learner's metrics rows after the
# first three (warm-up and start-up excluded). Prints one JSON line. Run it on a quiet machine
# (pause other jobs: kill -STOP / -CONT); compare binaries in one sitting.
#
#   scripts/service_throughput.sh [--spirl BIN] [--threads 1|2] [--skill-model DIR] [--out DIR]
#   defaults: build/spirl, the config's threads, results/maze_demo/skill_model, runs/throughput
set -euo pipefail
cd "$(dirname "$0")/.."
SPIRL=build/spirl THREADS="" MODEL=results/maze_demo/skill_model OUT=runs/throughput
while [[ $# -gt 0 ]]; do
  case $1 in
    --spirl) SPIRL=$2; shift 2 ;;
    --threads) THREADS=$2; shift 2 ;;
    --skill-model) MODEL=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    -h|--help) sed -n 2,9p "$0"; exit 0 ;;
    *) echo "service_throughput: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ -x $SPIRL ]] || { echo "service_throughput: $SPIRL not found; build it first" >&2; exit 1; }
[[ -f $MODEL/skill_model.pbtxt ]] || { echo "service_throughput: no skill model in $MODEL" >&2; exit 1; }
[[ -z $THREADS || $THREADS == 1 || $THREADS == 2 ]] || { echo "service_throughput: --threads is 1 or 2" >&2; exit 2; }
mkdir -p "$OUT"
cfg="$OUT/service_config.pbtxt"
sed -e "s|run_dir: \"runs/service_demo_spirl\"|run_dir: \"$OUT/run\"|" \
    -e "s|skill_model: \"runs/pretrain\"|skill_model: \"$MODEL\"|" \
    deploy/configs/service_demo_spirl.pbtxt > "$cfg"
[[ -n $THREADS ]] && sed -i -E "s/threads: [0-9]+/threads: $THREADS/" "$cfg"
rm -rf "$OUT/run"
start=$(date +%s.%N)
"$SPIRL" run "$cfg" > "$OUT/run.out" 2> "$OUT/run.err"
wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
awk -F, -v wall="$wall" -v spirl="$SPIRL" -v threads="${THREADS:-config}" '
  NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
  NR > 4 { u += $col["updates_per_s"]; e += $col["env_steps_per_s"]; n++ }
  END {
    if (n == 0) { print "service_throughput: too few metrics rows" > "/dev/stderr"; exit 1 }
    printf "{\"spirl\":\"%s\",\"threads\":\"%s\",\"env_steps_per_s\":%.0f,\"updates_per_s\":%.1f,\"rows\":%d,\"wall_s\":%.1f}\n",
           spirl, threads, e / n, u / n, n, wall
  }' "$OUT/run/learner_metrics.csv"
