#!/usr/bin/env python3
"""Plot `spirl value-trace` CSVs: the critics' Q of the action taken and the soft return that
followed, averaged over the trace's episodes at each step, one panel per CSV.

Usage: scripts/plot_value_trace.py TRACE.csv[=TITLE] ... --out PNG
"""
import argparse
import collections
import csv
import statistics
import sys


def curves(path):
    by_step = collections.defaultdict(lambda: ([], []))
    with open(path) as f:
        for row in csv.DictReader(f):
            q, g = by_step[int(row["step"])]
            q.append(float(row["q_min"]))
            g.append(float(row["soft_return"]))
    steps = sorted(by_step)
    return (steps, [statistics.mean(by_step[s][0]) for s in steps],
            [statistics.mean(by_step[s][1]) for s in steps])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("traces", nargs="+", help="value-trace CSV, optionally =TITLE")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(args.traces), figsize=(5 * len(args.traces), 3.6),
                             sharey=True, squeeze=False)
    for ax, spec in zip(axes[0], args.traces):
        path, _, title = spec.partition("=")
        steps, q, g = curves(path)
        ax.plot(steps, q, label="critics' Q (min of two)")
        ax.plot(steps, g, label="soft return that followed")
        ax.set_title(title or path, fontsize=9)
        ax.set_xlabel("env step of the decision")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("mean over the episodes")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
