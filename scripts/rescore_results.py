#!/usr/bin/env python3
"""Re-score the agents shipped under results/ with `spirl evaluate` and print the table.

  scripts/rescore_results.py                       # every results/<domain>/<method>_s<seed>/
  scripts/rescore_results.py --domain kitchen --episodes 50
  scripts/rescore_results.py --check results/kitchen/spirl_s0 --episodes 3   # what CI runs

Each shipped directory is a `spirl export` of a `spirl train` run: config.pbtxt,
agent.spirlts (the policy only) and the pretrained models by relative path. Beside them,
published.json is the `spirl evaluate --episodes 50 --seed 0` line the published table was
made from, and published.csv its per-episode rows (`--csv`).

Without --check: evaluates every directory (same episodes: --seed 0), prints the markdown table
per domain (mean over seeds, each seed's mean, the pooled score histogram) and, where
published.json exists, each seed's difference to it in standard errors. Exits 1 when a mean
differs from the published one by more than 2 standard errors (the machine's float rounding may
flip a rare episode; a 2-sigma shift is not that).

With --check DIR: evaluates the first --episodes deterministic episodes of DIR and compares
them episode by episode (score and length) with published.csv; exits 1 when more than a third
differ.
Only the standard library.
"""
import argparse
import csv
import glob
import json
import os
import re
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from summarize_evaluations import MODES, score_key, table  # noqa: E402


def evaluate(spirl, run_dir, episodes, mode="both", csv_path=None):
    cmd = [spirl, "evaluate", run_dir, "--episodes", str(episodes), "--seed", "0", "--mode", mode]
    if csv_path:
        cmd += ["--csv", csv_path]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"rescore_results: {' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
    lines = [l for l in proc.stdout.splitlines() if l.strip()]
    return json.loads(lines[-1])


def read_rows(path, mode):
    with open(path) as f:
        return [row for row in csv.DictReader(f) if row["mode"] == mode]


def check(args):
    published = os.path.join(args.check, "published.csv")
    if not os.path.exists(published):
        sys.exit(f"rescore_results: {published} is missing")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "episodes.csv")
        result = evaluate(args.spirl, args.check, args.episodes, "deterministic", out)
        now = read_rows(out, "deterministic")
    before = read_rows(published, "deterministic")[: args.episodes]
    if len(before) < args.episodes:
        sys.exit(f"rescore_results: {published} has only {len(before)} deterministic episodes")
    key = score_key(result)
    # The published score per episode: the maze's success_rate is the `success` column (its
    # return, the steps spent at the goal over a fixed 2,000, shifts with the float rounding
    # of another instruction set while the episode's outcome does not).
    column = key if key in now[0] else "success" if key == "success_rate" and "success" in now[0] else "return"
    # The score and the episode's length (which depends on the whole trajectory) must match.
    # Block stacking's score is the tower's height in blocks: another instruction set's float
    # rounding moves the same tower's height by ~1e-4 (2.99523 against 2.99519), a different
    # tower moves it by 0.5 or more.
    tolerance = 1e-3 if column == "stacked_blocks" else 1e-6
    differ = [i for i, (a, b) in enumerate(zip(now, before))
              if abs(float(a[column]) - float(b[column])) > tolerance or a["length"] != b["length"]
              or a["seed"] != b["seed"]]
    for i, (a, b) in enumerate(zip(now, before)):
        mark = "  <- differs" if i in differ else ""
        print(f"episode {i} (seed {a['seed']}): {column} {float(a[column]):g} in {a['length']} "
              f"steps, published {float(b[column]):g} in {b['length']} steps{mark}")
    if 3 * len(differ) > args.episodes:
        print(f"rescore_results: {len(differ)} of {args.episodes} episodes differ from {published}")
        return 1
    print(f"rescore_results: {args.check} re-scores as published "
          f"({args.episodes - len(differ)} of {args.episodes} episodes identical)")
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--results", default="results", help="the shipped results (default results)")
    parser.add_argument("--spirl", default="build/spirl", help="the spirl binary (default build/spirl)")
    parser.add_argument("--domain", action="append", default=[], help="only these domains")
    parser.add_argument("--episodes", type=int, default=50, help="episodes per mode (default 50)")
    parser.add_argument("--check", metavar="DIR", help="compare DIR's first episodes with published.csv")
    args = parser.parse_args()
    if not os.path.exists(args.spirl):
        sys.exit(f"rescore_results: no spirl binary at {args.spirl} (build it, or pass --spirl)")
    if args.check:
        return check(args)

    runs = sorted(glob.glob(os.path.join(args.results, "*", "*_s[0-9]*", "agent.spirlts")))
    if not runs:
        sys.exit(f"rescore_results: no <domain>/<method>_s<seed>/agent.spirlts under {args.results}")
    tables = {}
    failed = False
    for agent in runs:
        run_dir = os.path.dirname(agent)
        domain = os.path.basename(os.path.dirname(run_dir))
        if args.domain and domain not in args.domain:
            continue
        method = re.sub(r"_s\d+$", "", os.path.basename(run_dir))
        result = evaluate(args.spirl, run_dir, args.episodes)
        key = score_key(result)
        notes = []
        published_path = os.path.join(run_dir, "published.json")
        if os.path.exists(published_path) and args.episodes == 50:
            with open(published_path) as f:
                published = json.loads(f.read().splitlines()[-1])
            for mode in MODES:
                a, b = result[mode][key], published[mode][key]
                # The maze's success_rate has its error as success_stderr. A rate's error is
                # floored at a binomial's with p in [1/n, 1 - 1/n]: an all-success table has
                # a standard error of 0, and one flipped episode is not infinitely many of it.
                err = published[mode].get(key + "_stderr",
                                          published[mode].get(key.replace("_rate", "") + "_stderr", 0.0))
                if key.endswith("_rate"):
                    n = max(int(published.get("episodes", args.episodes)), 1)
                    p = min(max(b, 1.0 / n), 1.0 - 1.0 / n)
                    err = max(err, (p * (1.0 - p) / n) ** 0.5)
                err = max(err, 1e-9)
                sigmas = abs(a - b) / err
                notes.append(f"{mode[:3]} {a - b:+.2f} ({sigmas:.1f} se)")
                failed = failed or (abs(a - b) > 1e-9 and sigmas > 2.0)
        print(f"{run_dir}: " + ", ".join(f"{m} {result[m][key]:.3f}" for m in MODES) +
              (f"  vs published: {'; '.join(notes)}" if notes else ""), file=sys.stderr)
        tables.setdefault(domain, {}).setdefault(method, []).append(result)

    for domain, methods in tables.items():
        first = next(iter(methods.values()))[0]
        key = score_key(first)
        print(f"\n{domain}: {key} over {args.episodes} episodes per mode and seed (spirl evaluate "
              f"--seed 0): mean over seeds (each seed's mean)\n")
        print("\n".join(table(methods, key)))
    if failed:
        print("\nrescore_results: a mean differs from published.json by more than 2 standard errors")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
