#!/usr/bin/env bash
# Runs our learner benchmarks and the PyTorch reference (bench/pytorch_reference.py) at the
# same sizes, for each thread count, and prints one JSON object with the ratios
# (ratio = our rate / PyTorch's rate; > 1: ours is faster).
#
#   bench/compare_with_pytorch.sh [THREADS...]        (default: 1 2)
#
# Environment:
#   SPIRL_BENCH   our benchmark binary (default: build/spirl_bench, built beforehand)
#   BENCH_ARGS    extra spirl_bench flags, e.g. --benchmark_min_time=2
#   PYTORCH_ARGS  extra reference flags, e.g. "--seconds 3 --warmup 1"
#   PYTHON        interpreter with torch (default: the first of python3, /usr/bin/python3 that
#                 imports torch; Debian's python3-torch is for /usr/bin/python3)
#
# Ours is BM_PriorSacUpdate: a replay stream with the learner's prior-output cache (hit rate
# ~0.93; BM_PriorSacUpdateNoCache is the same without it), while PyTorch's reference evaluates
# the frozen prior on every batch, as a PyTorch learner without such a cache does.
#
# Eigen is built without OpenMP: our second thread is the benchmarks' own (the two critics'
# halves of the update, the prior's part of the pretraining step), so ours runs on
# min(T, 2) threads. Ours is rerun next to each PyTorch run so that each ratio compares
# measurements taken minutes apart. Rates are from
# wall-clock time on both sides (Google Benchmark's real_time; its updates_per_s counter is
# per CPU second). Ratios mean something only on a quiet machine, measured in one run.
# Without torch the PyTorch side is skipped: "pytorch": null, exit status 0.
set -euo pipefail
cd "$(dirname "$0")/.."

THREADS=("$@")
[[ ${#THREADS[@]} -gt 0 ]] || THREADS=(1 2)
SPIRL_BENCH=${SPIRL_BENCH:-build/spirl_bench}
# Anchored, per thread count: BM_PriorSacUpdate/256/T and BM_SkillPretrainStep/128/T (ours
# have 1 or 2 threads; more count as 2).
filter_for() {
  local ours=$(( $1 > 2 ? 2 : $1 ))
  echo "^BM_PriorSacUpdate/256/${ours}\$|^BM_SkillPretrainStep/128/${ours}\$"
}
read -r -a BENCH_EXTRA <<<"${BENCH_ARGS:-}"
read -r -a TORCH_EXTRA <<<"${PYTORCH_ARGS:-}"

if [[ ! -x $SPIRL_BENCH ]]; then
  echo "compare_with_pytorch: $SPIRL_BENCH not found; build it first (cmake --build build --target spirl_bench)" >&2
  exit 1
fi
for t in "${THREADS[@]}"; do
  [[ $t =~ ^[1-9][0-9]*$ ]] || { echo "compare_with_pytorch: bad thread count '$t'" >&2; exit 2; }
done

TORCH_PY=""
for py in ${PYTHON:-} python3 /usr/bin/python3; do
  if command -v "$py" >/dev/null 2>&1 && "$py" -c 'import torch' >/dev/null 2>&1; then
    TORCH_PY=$py
    break
  fi
done
[[ -n $TORCH_PY ]] || echo "compare_with_pytorch: python3-torch not installed (apt-get install python3-torch); PyTorch side skipped" >&2

WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

for t in "${THREADS[@]}"; do
  echo "compare_with_pytorch: threads $t: spirl_bench" >&2
  "$SPIRL_BENCH" --benchmark_filter="$(filter_for "$t")" --benchmark_format=json "${BENCH_EXTRA[@]}" \
    >"$WORK/ours_$t.json"
  if [[ -n $TORCH_PY ]]; then
    echo "compare_with_pytorch: threads $t: pytorch_reference.py" >&2
    rc=0
    "$TORCH_PY" bench/pytorch_reference.py --threads "$t" --json "${TORCH_EXTRA[@]}" \
      >"$WORK/torch_$t.json" || rc=$?
    if [[ $rc -eq 77 ]]; then
      rm -f "$WORK/torch_$t.json"
    elif [[ $rc -ne 0 ]]; then
      echo "compare_with_pytorch: pytorch_reference.py failed (exit $rc)" >&2
      exit "$rc"
    fi
  fi
done

# The machine and our build's flags (read from the build tree's cache, if any).
MODEL=$(lscpu 2>/dev/null | sed -n 's/^Model name:[[:space:]]*//p' | head -1)
AVX512=false
grep -qw avx512f /proc/cpuinfo 2>/dev/null && AVX512=true
CACHE="$(dirname "$SPIRL_BENCH")/CMakeCache.txt"
MARCH=$(sed -n 's/^SPIRL_MARCH_RESOLVED:INTERNAL=//p' "$CACHE" 2>/dev/null || true)
BUILD_TYPE=$(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$CACHE" 2>/dev/null || true)

python3 - "$WORK" "$MODEL" "$AVX512" "${MARCH:-unknown}" "${BUILD_TYPE:-unknown}" "${THREADS[@]}" <<'EOF'
import json, os, sys

work, model, avx512, march, build_type = sys.argv[1:6]
threads = sys.argv[6:]
SCALE = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}


def ours(path, threads):
    with open(path) as f:
        report = json.load(f)
    out = {"sac_update_threads": min(int(threads), 2), "pretrain_step_threads": min(int(threads), 2)}
    for b in report["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration":
            continue
        seconds = b["real_time"] * SCALE[b["time_unit"]]
        key = "sac_update" if b["name"].startswith("BM_PriorSacUpdate/") else "pretrain_step"
        out[key] = {"per_s": 1.0 / seconds, "ms": seconds * 1e3,
                    "per_cpu_s": 1.0 / (b["cpu_time"] * SCALE[b["time_unit"]]),
                    "iterations": b["iterations"]}
    return out


result = {
    "machine": {"cpu": model, "avx512f": avx512 == "true", "cpus": os.cpu_count(),
                "load_average": [round(x, 2) for x in os.getloadavg()],
                "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY", "unset")},
    "ours_build": {"build_type": build_type, "march": march},
    "ratio_is": "our rate / PyTorch rate (wall clock); > 1: ours faster",
    "ours_threads_note": "ours: the SAC update and the pretraining step on min(threads, 2) threads (SacAgent::SetThreads, SkillModel::LossAndBackward)",
    "threads": {},
}
for t in threads:
    o = ours(os.path.join(work, f"ours_{t}.json"), t)
    torch_path = os.path.join(work, f"torch_{t}.json")
    p, ratio = None, None
    if os.path.exists(torch_path):
        with open(torch_path) as f:
            p = json.loads(f.read().strip().splitlines()[-1])
        ratio = {"sac_update": o["sac_update"]["per_s"] / p["sac_update"]["updates_per_s"],
                 "pretrain_step": o["pretrain_step"]["per_s"] / p["pretrain_step"]["steps_per_s"]}
    result["threads"][t] = {"ours": o, "pytorch": p, "ratio": ratio}
print(json.dumps(result, indent=1))
EOF
