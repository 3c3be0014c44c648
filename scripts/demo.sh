#!/usr/bin/env bash
# The README's main-job command: installs what is missing, builds, and runs SPiRL end to end
# on the built-in default in one process: collect the default maze dataset (if absent),
# pretrain the skill model and prior, roll the prior out, then learn the demo maze with
# prior-regularised SAC (`spirl train`). The distributed form (`spirl run`) lands with the
# service issue. Extra arguments go to `spirl pretrain`, e.g. --steps 2000 for a short run.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
DATA=${DATA:-data/maze.spirlds}
RUN=${RUN:-runs/pretrain}
TRAIN=${TRAIN:-runs/train}
if [ ! -f "$DATA" ]; then
  build/spirl collect --out "$DATA"
fi
build/spirl pretrain --dataset "$DATA" --run-dir "$RUN" "$@"
build/spirl prior-rollout "$RUN" --out "$RUN/prior_rollouts.svg"
build/spirl train --skill-model "$RUN" --run-dir "$TRAIN" --layout demo --env-steps "${ENV_STEPS:-100000}" \
  --eval-every 10000
echo "results: $RUN (skills, prior_rollouts.svg), $TRAIN/metrics.csv (success rate vs env steps)"
