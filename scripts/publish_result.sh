#!/usr/bin/env bash
# Ships a trained agent under results/: `spirl export` of the run, then the 50-episode
# `spirl evaluate --seed 0` that the published table quotes (published.json) and its episodes
# (published.csv), which scripts/rescore_results.py compares against.
#
#   scripts/publish_result.sh RUN_DIR results/<domain>/<method>_s<seed> [--skill-model REL] [--flat-prior REL]
#
# REL: the shared model directory relative to the output (e.g. ../../maze_task_skill_model);
# without it the model is copied in. SPIRL: the binary that scores it (default build/spirl;
# the published tables use an -DSPIRL_ARCH=x86-64-v3 build, README "Building by hand").
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -lt 2 ]]; then
  sed -n '2,10p' "$0" >&2
  exit 2
fi
RUN=$1 OUT=$2
shift 2
SPIRL=${SPIRL:-build/spirl}
case $OUT in results/*/*_s[0-9]*) ;; *) echo "publish_result: OUT must be results/<domain>/<method>_s<seed>, got $OUT" >&2; exit 2;; esac
"$SPIRL" export "$RUN" "$OUT" "$@" > /dev/null
"$SPIRL" evaluate "$OUT" --episodes 50 --seed 0 --csv "$OUT/published.csv" > "$OUT/published.json"
tail -n 1 "$OUT/published.json"
