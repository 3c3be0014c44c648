#!/usr/bin/python3
"""Learning curves of `spirl train` runs: success rate (or another metrics.csv column) against
environment steps, one line per method with the mean over its seeds and a min-max band.

  scripts/plot_learning_curves.py runs/train/spirl_s0 runs/train/spirl_s1 runs/train/ssp_s0 \
      --out docs/images/demo_curves.png [--metric success_rate] [--title "demo maze"]

Runs are grouped by their label: `--label DIR=NAME`, else the method in DIR/config.pbtxt.
"""
import argparse
import csv
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def method_of(run_dir):
    path = os.path.join(run_dir, "config.pbtxt")
    try:
        text = open(path).read()
    except OSError:
        return os.path.basename(run_dir.rstrip("/"))
    m = re.search(r"method:\s*(\w+)", text)
    return m.group(1) if m else "SPIRL"


def read_curve(run_dir, metric, x_column="env_steps"):
    with open(os.path.join(run_dir, "metrics.csv")) as f:
        rows = list(csv.DictReader(f))
    if rows and metric not in rows[0]:
        sys.exit(f"{run_dir}/metrics.csv has no column '{metric}' (has {', '.join(rows[0])})")
    xs, ys = [], []
    for r in rows:
        if r.get(metric, "") == "":
            continue
        xs.append(float(r[x_column]))
        ys.append(float(r[metric]))
    return xs, ys


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", help="run directories holding metrics.csv")
    p.add_argument("--out", required=True, help="picture to write (.png or .svg)")
    p.add_argument("--metric", default="success_rate")
    p.add_argument("--title", default="")
    p.add_argument("--label", action="append", default=[], help="DIR=NAME to name a run's group")
    p.add_argument("--max-steps", type=float, default=0, help="drop evaluations past this many env steps")
    p.add_argument("--every", type=float, default=0,
                   help="resample every run on a grid of this many env steps (the latest evaluation at or "
                        "before each grid point), for runs that evaluate at different steps")
    p.add_argument("--symlog-steps", type=float, default=0,
                   help="logarithmic step axis above this many env steps (linear below, so step 0 "
                        "shows), for methods run to very different budgets")
    p.add_argument("--x", choices=("env_steps", "updates"), default="env_steps",
                   help="the horizontal axis: environment steps (default) or gradient updates, to "
                        "compare flat and skill-space methods at equal updates (--max-steps and "
                        "--every then count updates)")
    a = p.parse_args()
    labels = dict(item.split("=", 1) for item in a.label)
    groups = {}
    for run in a.runs:
        xs, ys = read_curve(run, a.metric, a.x)
        if a.max_steps > 0:
            xs, ys = [x for x in xs if x <= a.max_steps], [y for x, y in zip(xs, ys) if x <= a.max_steps]
        if a.every > 0 and xs:
            grid, values, i = [], [], 0
            g = 0.0
            while g <= xs[-1]:
                while i + 1 < len(xs) and xs[i + 1] <= g:
                    i += 1
                if xs[i] <= g:
                    grid.append(g)
                    values.append(ys[i])
                g += a.every
            xs, ys = grid, values
        groups.setdefault(labels.get(run, method_of(run)), []).append((xs, ys))
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for name, curves in sorted(groups.items()):
        # Evaluation points every run of the group has (runs may evaluate at other intervals).
        xs = sorted(set.intersection(*(set(c[0]) for c in curves)))
        if not xs:
            sys.exit(f"runs of '{name}' share no evaluation step")
        columns = [[dict(zip(*c))[x] for c in curves] for x in xs]
        mean = [sum(col) / len(col) for col in columns]
        (line,) = ax.plot(xs, mean, label=f"{name} ({len(curves)} seed{'s' if len(curves) > 1 else ''})")
        if len(curves) > 1:
            ax.fill_between(xs, [min(c) for c in columns], [max(c) for c in columns], alpha=0.2,
                            color=line.get_color())
    if a.symlog_steps > 0:
        ax.set_xscale("symlog", linthresh=a.symlog_steps)
    x_name = "environment steps (after warm-up)" if a.x == "env_steps" else "gradient updates"
    ax.set_xlabel(x_name + (", log scale" if a.symlog_steps > 0 else ""))
    ax.set_ylabel(a.metric.replace("_", " "))
    if a.title:
        ax.set_title(a.title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
