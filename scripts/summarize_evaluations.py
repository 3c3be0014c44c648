#!/usr/bin/env python3
"""Markdown table of `spirl evaluate` JSON lines: per method, the mean over its seeds of each
mode's score (or success rate), each seed's value, and the pooled histogram of episode scores.

  for s in 0 1 2; do build/spirl evaluate runs/kitchen/spirl_s$s --episodes 50 > eval/spirl_s$s.json; done
  scripts/summarize_evaluations.py eval/spirl_s0.json eval/spirl_s1.json eval/spirl_s2.json \\
      --label eval/spirl_s0.json=SPiRL ...

Files are grouped by label (`--label FILE=NAME`, else the file name without `.json` and its
`_s<seed>` suffix), in the order first seen. The score is the domain's episode score
(`subtasks_completed`, `stacked_blocks`), else the success rate. Only the standard library.
"""
import argparse
import json
import os
import re
import sys

MODES = ("deterministic", "stochastic")


def load(path):
    try:
        with open(path) as f:
            lines = [l for l in f.read().splitlines() if l.strip()]
        return json.loads(lines[-1])
    except (OSError, IndexError, json.JSONDecodeError) as e:
        sys.exit(f"summarize_evaluations: cannot read a JSON line from {path}: {e}")


def score_key(result):
    for mode in MODES:
        if mode in result:
            for key in result[mode]:
                if key.endswith("_counts"):
                    return key[: -len("_counts")]
    return "success_rate"


def table(groups, key):
    """The markdown table's lines for {method: [evaluate JSON, one per seed]}."""
    lines = ["| method | seeds | deterministic | stochastic | episodes at each score (both modes, all seeds) |",
             "|---|---|---|---|---|"]
    for name, results in groups.items():
        cells = []
        counts = {}
        for mode in MODES:
            values = [r[mode][key] for r in results if mode in r]
            if not values:
                cells.append("-")
                continue
            per_seed = ", ".join(f"{v:.2f}" for v in values)
            cells.append(f"{sum(values) / len(values):.2f} ({per_seed})")
            for r in results:
                for score, n in r.get(mode, {}).get(key + "_counts", {}).items():
                    counts[int(score)] = counts.get(int(score), 0) + n
        histogram = ", ".join(f"{s}: {counts[s]}" for s in sorted(counts)) or "-"
        lines.append(f"| {name} | {len(results)} | {cells[0]} | {cells[1]} | {histogram} |")
    return lines


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("files", nargs="+")
    parser.add_argument("--label", action="append", default=[], help="FILE=NAME")
    args = parser.parse_args()
    labels = dict(item.split("=", 1) for item in args.label)
    groups = {}
    for path in args.files:
        name = labels.get(path, re.sub(r"_s\d+$", "", os.path.basename(path)[: -len(".json")]
                                       if path.endswith(".json") else os.path.basename(path)))
        groups.setdefault(name, []).append(load(path))
    first = next(iter(groups.values()))[0]
    key = score_key(first)
    episodes = first.get("episodes", "?")
    print(f"{key} over {episodes} episodes per mode and seed: mean over seeds (each seed's mean)\n")
    print("\n".join(table(groups, key)))


if __name__ == "__main__":
    main()
