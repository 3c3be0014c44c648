#!/usr/bin/env python3
"""How often a skill prior's own episodes reach far goals in unseen mazes (issue #19).

Runs `spirl prior-rollout --goal-distance D` for every prior, layout and distance and prints
one table: the fraction of episodes (random start, goal D cells of path away) that came within
the goal radius, for the prior, random skills z ~ N(0, I) and random actions, averaged over the
layouts, with travel and cells visited. The layouts are generator specs the datasets never
used (their seeds are not the collectors' derived seeds).

  scripts/prior_exploration.py runs/maze/pretrain_a runs/maze/pretrain_b [--distances 20 40 60]
      [--persistence K]   # also the prior with momentum (prior-rollout --persistence)
"""
import argparse
import json
import subprocess
import sys

DEFAULT_LAYOUTS = ["rooms:42x42:101", "rooms:42x42:102", "rooms:42x42:103",
                   "random:41x41:201", "random:41x41:202", "random:41x41:203"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("priors", nargs="+", help="`spirl pretrain` run directories")
    ap.add_argument("--layouts", nargs="+", default=DEFAULT_LAYOUTS)
    ap.add_argument("--distances", nargs="+", type=int, default=[20, 40, 60])
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--spirl", default="build/spirl")
    ap.add_argument("--persistence", type=int, default=0,
                    help="also roll out the prior with momentum: K samples per skill (0: off)")
    ap.add_argument("--json", help="also write every row here")
    args = ap.parse_args()
    rows = []
    print(f"{'prior':32s} {'dist':>4s} {'policy':15s} {'goal reached':>12s} {'travel':>8s} {'cells':>7s}")
    for prior in args.priors:
        for d in args.distances:
            cmd = [args.spirl, "prior-rollout", prior, "--goal-distance", str(d), "--episodes",
                   str(args.episodes), "--steps", str(args.steps), "--seed", str(args.seed),
                   "--out", "/dev/null", "--persistence", str(args.persistence)]
            for layout in args.layouts:
                cmd += ["--layout", layout]
            out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
            result = json.loads(out.strip().splitlines()[-1])
            per_layout = result["layouts"]
            policies = ["prior", "random_z", "random_actions"]
            if args.persistence > 0:
                policies.append("prior_persistent")
            for policy in policies:
                vals = [per_layout[l][policy] for l in args.layouts]
                row = {"prior": prior, "distance": d, "policy": policy,
                       "goal_reached": sum(v["goal_reached"] for v in vals) / len(vals),
                       "per_layout": {l: per_layout[l][policy]["goal_reached"] for l in args.layouts},
                       "travel": sum(v["travel"] for v in vals) / len(vals),
                       "cells_visited": sum(v["cells_visited"] for v in vals) / len(vals)}
                rows.append(row)
                print(f"{prior:32s} {d:4d} {policy:15s} {row['goal_reached']:12.3f} "
                      f"{row['travel']:8.1f} {row['cells_visited']:7.1f}")
            sys.stdout.flush()
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"layouts": args.layouts, "episodes": args.episodes, "steps": args.steps,
                       "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
