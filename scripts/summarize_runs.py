#!/usr/bin/env python3
"""Markdown table of `spirl train` runs: a metrics.csv column at chosen environment steps,
the mean over each method's seeds (the latest evaluation at or before each step, give or
take --slack steps).

  scripts/summarize_runs.py runs/block_stack/spirl_s0 runs/block_stack/spirl_s1 \\
      runs/block_stack/ssp_s0 --label runs/block_stack/spirl_s0=SPiRL ... \\
      --metric stacked_blocks --metric stacked_blocks_stochastic --steps 0,25000,50000,100000,150000

Runs are grouped by their label (`--label DIR=NAME`, else the directory name without its
`_s<seed>` suffix). A step past a run's last evaluation is left out of that run's mean; a
cell no run reaches is "-". Only the standard library is used.
"""
import argparse
import csv
import os
import re
import sys


def read_metrics(run_dir):
    path = os.path.join(run_dir, "metrics.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"summarize_runs: cannot read {path}: {e.strerror}")
    if not rows or "env_steps" not in rows[0]:
        sys.exit(f"summarize_runs: {path} has no env_steps column or no rows")
    return rows


def value_at(rows, metric, step, slack):
    """The metric of the latest evaluation at or before `step` + `slack` (evaluations come
    at episode boundaries, a few steps past their grid point); None past the last one."""
    if int(float(rows[-1]["env_steps"])) + slack < step:
        return None
    best = None
    for row in rows:
        if int(float(row["env_steps"])) <= step + slack:
            best = row
    if best is None or metric not in best or best[metric] == "":
        return None
    return float(best[metric])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", help="run directories holding metrics.csv")
    parser.add_argument("--metric", action="append", required=True,
                        help="metrics.csv column; repeat for several (shown as a / b)")
    parser.add_argument("--steps", default="0,25000,50000,100000,150000",
                        help="comma-separated environment steps")
    parser.add_argument("--label", action="append", default=[], help="DIR=NAME")
    parser.add_argument("--slack", type=int, default=1000,
                        help="an evaluation this many steps past a grid point counts for it")
    args = parser.parse_intermixed_args()
    steps = [int(s) for s in args.steps.split(",") if s]
    labels = {}
    for item in args.label:
        if "=" not in item:
            sys.exit(f"summarize_runs: --label wants DIR=NAME, got {item!r}")
        d, name = item.split("=", 1)
        labels[os.path.normpath(d)] = name
    groups = {}
    for run in args.runs:
        key = os.path.normpath(run)
        name = labels.get(key, re.sub(r"_s\d+$", "", os.path.basename(key)))
        groups.setdefault(name, []).append(read_metrics(run))
    header = "| method | seeds | " + " | ".join(f"{s // 1000}k" for s in steps) + " |"
    print(f"{' / '.join(args.metric)} at environment steps (mean over seeds)\n")
    print(header)
    print("|" + "---|" * (2 + len(steps)))
    for name, runs in groups.items():
        cells = []
        for step in steps:
            parts = []
            for metric in args.metric:
                values = [v for v in (value_at(r, metric, step, args.slack) for r in runs) if v is not None]
                parts.append(f"{sum(values) / len(values):.2f}" if values else "-")
            cells.append(" / ".join(parts) if any(p != "-" for p in parts) else "-")
        print(f"| {name} | {len(runs)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
