#!/usr/bin/env bash
# The README's main-job command: installs what is missing, builds, and runs the whole SPiRL
# pipeline on the built-in default:
#   1. spirl collect   the default maze dataset (reused when $DATA exists)
#   2. spirl pretrain  the skill VAE and prior (reused when $RUN holds a finished model)
#   3. spirl prior-rollout  a picture of the prior's skills in an unseen maze
#   4. spirl run       the distributed service on the demo maze: replay, learner, evaluator
#                      and 2 actors as separate processes; prints the success rate and the
#                      learning-curve picture at the end.
# Extra arguments go to `spirl pretrain`, e.g. --steps 2000 for a short pretraining.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET=spirl scripts/build.sh
DATA=${DATA:-data/maze.spirlds}
RUN=${RUN:-runs/pretrain}
SERVICE=${SERVICE:-runs/service_demo}
if [ ! -f "$DATA" ]; then
  build/spirl collect --out "$DATA"
fi
if [ -f "$RUN/skill_model.spirlts" ] && [ $# -eq 0 ]; then
  echo "reusing the skill model in $RUN (delete it to pretrain again)"
else
  build/spirl pretrain --dataset "$DATA" --run-dir "$RUN" "$@"
  build/spirl prior-rollout "$RUN" --out "$RUN/prior_rollouts.svg"
fi
rm -rf "$SERVICE"
build/spirl run deploy/configs/service_demo_spirl.pbtxt --run-dir "$SERVICE" \
  ${ENV_STEPS:+--env-steps "$ENV_STEPS"}
python3 - "$SERVICE/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"success rate {s['final_success_rate']:.2f} (best {s['best_success_rate']:.2f}) after "
      f"{s['env_steps']} env steps, {s['updates']} updates, {s['wall_s']:.0f} s; "
      f"learning curve: {s['learning_curve']}")
PY
