#!/usr/bin/env bash
# Distributed-service scaling on this machine: `spirl run` on the demo maze with 1, 2, 4 and
# 8 actors, in two modes:
#   ratio: the default one-update-per-transition rate limiter (what training uses); total
#          throughput is then bounded by the learner;
#   free:  samples_per_insert 0.01, so actors are never held back (their raw throughput
#          while a learner trains beside them on the same 2 cores).
# Prints one JSON line per run (env steps/s and mean staleness from learner_metrics.csv).
# Usage: scripts/service_scaling.sh [OUT_DIR]   (needs build/spirl and runs/pretrain)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-runs/scaling}
mkdir -p "$OUT"
for mode in ratio free; do
  for n in 1 2 4 8; do
    cfg="$OUT/$mode-$n.pbtxt"
    if [ "$mode" = ratio ]; then steps=30000; replay='replay { }'; else steps=600000; replay='replay { samples_per_insert: 0.01 }'; fi
    cat > "$cfg" <<CFG
train {
  run { run_dir: "$OUT/$mode-$n" seed: 0 log_level: "warn" }
  skill_model: "runs/pretrain"
  env { layout: "demo" episode_length: 2000 goal_radius: 1.0 }
  agent { method: SPIRL }
  env_steps: $steps
  warmup_transitions: 5000
}
$replay
launch { actors: $n no_evaluator: true }
CFG
    rm -rf "$OUT/$mode-$n"
    build/spirl run "$cfg" > "$OUT/$mode-$n.log" 2>&1
    python3 - "$OUT/$mode-$n" "$mode" "$n" <<'PY'
import csv, json, sys
run, mode, n = sys.argv[1:]
rows = list(csv.DictReader(open(run + "/learner_metrics.csv")))
s = json.load(open(run + "/summary.json"))
rates = [float(r["env_steps_per_s"]) for r in (rows[1:] or rows) if r["env_steps_per_s"]]
stale = [float(r["staleness"]) for r in rows if r["staleness"]]
ups = [float(r["updates_per_s"]) for r in (rows[1:] or rows) if r["updates_per_s"]]
print(json.dumps({"mode": mode, "actors": int(n), "env_steps": s["env_steps"], "wall_s": s["wall_s"],
                  "env_steps_per_s": round(sum(rates) / max(len(rates), 1)),
                  "updates_per_s": round(sum(ups) / max(len(ups), 1), 1),
                  "mean_staleness_versions": round(sum(stale) / max(len(stale), 1), 2)}))
PY
  done
done
