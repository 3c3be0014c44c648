#!/usr/bin/env bash
# The README's main-job command: installs what is missing, builds, and runs the main job on
# the built-in default. Today that is SPiRL's offline phase on the maze: collect the default
# dataset (if absent), pretrain the skill model and prior on it, and roll the prior out.
# (`spirl run`, the distributed SAC service, lands with the SAC and service issues.)
# Extra arguments go to `spirl pretrain`, e.g. --steps 2000 for a short smoke run.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
DATA=${DATA:-data/maze.spirlds}
RUN=${RUN:-runs/pretrain}
if [ ! -f "$DATA" ]; then
  build/spirl collect --out "$DATA"
fi
build/spirl pretrain --dataset "$DATA" --run-dir "$RUN" "$@"
if build/spirl prior-rollout --help >/dev/null 2>&1; then
  build/spirl prior-rollout "$RUN" --out "$RUN/prior_rollouts.svg"
fi
