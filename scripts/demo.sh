#!/usr/bin/env bash
# The README's main-job command: installs what is missing, builds, and runs the whole SPiRL
# pipeline on the built-in default:
#   1. spirl collect   the default maze dataset (reused when $DATA exists)
#   2. spirl pretrain  the skill VAE and prior (reused when $RUN holds a finished model)
#   3. spirl prior-rollout  a picture of the prior's skills in an unseen maze
#   4. spirl evaluate --prior  the task's success before any update (the prior alone, 50
#                      episodes with its mode: the prior-initialised policy)
#   5. spirl run       the distributed service on the demo task (rooms:22x22:7): replay,
#                      learner, evaluator and 2 actors as separate processes
#   6. spirl evaluate  the trained agent, 50 episodes; prints step-0 and final success and the
#                      learning-curve picture's path.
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
  build/spirl prior-rollout "$RUN" --layout rooms:22x22:7 --layout-goal --episodes 20 --steps 2000 \
    --out "$RUN/prior_rollouts.svg"
fi
CONFIG=deploy/configs/service_demo_spirl.pbtxt
# The service config names runs/pretrain; a different $RUN goes in through a copy.
if [ "$RUN" != runs/pretrain ]; then
  mkdir -p runs
  sed "s#skill_model: \"runs/pretrain\"#skill_model: \"$RUN\"#" "$CONFIG" > runs/service_demo_config.pbtxt
  CONFIG=runs/service_demo_config.pbtxt
fi
build/spirl evaluate "$CONFIG" --prior --mode deterministic --episodes 50 > runs/demo_step0.json
rm -rf "$SERVICE"
build/spirl run "$CONFIG" --run-dir "$SERVICE" ${ENV_STEPS:+--env-steps "$ENV_STEPS"}
build/spirl evaluate "$SERVICE" --mode deterministic --episodes 50 > "$SERVICE/evaluate.json"
python3 - runs/demo_step0.json "$SERVICE/evaluate.json" "$SERVICE/summary.json" <<'PY'
import json, sys
step0, final = (json.load(open(p))["deterministic"] for p in sys.argv[1:3])
s = json.load(open(sys.argv[3]))
print(f"step 0 (the prior alone, 50 episodes): success {step0['success_rate']:.2f} "
      f"+- {step0['success_stderr']:.2f}")
print(f"after {s['env_steps']} env steps, {s['updates']} updates, {s['wall_s']:.0f} s of "
      f"spirl run (50 episodes): success {final['success_rate']:.2f} +- {final['success_stderr']:.2f}")
print(f"evaluator's curve: {s['initial_success_rate']:.2f} at {s['initial_updates']} updates -> "
      f"{s['final_success_rate']:.2f} (best {s['best_success_rate']:.2f}); "
      f"learning curve: {s['learning_curve']}")
PY
