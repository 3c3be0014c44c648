#!/usr/bin/env bash
# One learning run of a comparison, restartable: `spirl train` into RUN_DIR (continued with
# --resume when RUN_DIR already holds a checkpoint of an unfinished run), then the
# 50-episode `spirl evaluate --seed 0` of its final agent into RUN_DIR/evaluate_50.json.
# Does nothing when that file exists, so a list of these lines is a queue that can be
# killed and started again (nohup a file of them; runs/ keeps the logs).
#
#   scripts/train_and_evaluate.sh RUN_DIR [spirl train arguments, without --run-dir]
#   e.g. scripts/train_and_evaluate.sh runs/maze/rl/r304_sspent_s0 \
#          deploy/configs/maze/train_maze_task_spirl.pbtxt --method ssp-entropy \
#          --layout rooms:42x42:304 --skill-model results/maze_task_skill_model --seed 0
#
# SPIRL: the binary (default build/spirl; copy it aside first if you will rebuild meanwhile).
# Two queues may list the same run (e.g. one per core, in opposite orders): a run another
# queue is working on (RUN.lock held) is skipped, not run twice.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -lt 1 ]]; then
  sed -n '2,12p' "$0" >&2
  exit 2
fi
RUN=$1
shift
SPIRL=${SPIRL:-build/spirl}
if [[ -f $RUN/evaluate_50.json ]]; then
  echo "train_and_evaluate: $RUN is done: $(tail -n 1 "$RUN/evaluate_50.json")"
  exit 0
fi
mkdir -p "$(dirname "$RUN")"
exec 9> "$RUN.lock"
if ! flock -n 9; then
  echo "train_and_evaluate: $RUN is being run by another queue; skipped"
  exit 0
fi
if [[ -f $RUN/evaluate_50.json ]]; then  # finished by the other queue since the check
  echo "train_and_evaluate: $RUN is done: $(tail -n 1 "$RUN/evaluate_50.json")"
  exit 0
fi
# RUN/trained marks a `spirl train` that exited 0 (a stopped one also writes agent.spirlts,
# but exits non-zero: then this script stops, and its next start resumes the run).
if [[ ! -f $RUN/trained ]]; then
  RESUME=()
  if [[ -f $RUN/checkpoint.spirlts ]]; then RESUME=(--resume); fi
  echo "$(date +%T) train_and_evaluate: $RUN ${RESUME[*]}"
  "$SPIRL" train "$@" --run-dir "$RUN" "${RESUME[@]}" >> "$RUN.log" 2>&1
  touch "$RUN/trained"
fi
"$SPIRL" evaluate "$RUN" --episodes 50 --seed 0 > "$RUN/evaluate_50.json.tmp" 2> "$RUN/evaluate_50.err"
mv "$RUN/evaluate_50.json.tmp" "$RUN/evaluate_50.json"
echo "$(date +%T) train_and_evaluate: $RUN done: $(tail -n 1 "$RUN/evaluate_50.json")"
