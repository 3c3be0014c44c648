#!/usr/bin/env python3
"""Issue #19's bar on each shipped maze task, from the published scores alone.

  scripts/maze_family_bar.py                 # every results/maze_<task>/ but the demo's
  scripts/maze_family_bar.py --results DIR   # another tree of the same shape
  scripts/maze_family_bar.py --self-test     # the verdict rules on a made-up tree

Reads each shipped agent's published.json (the 50-episode `spirl evaluate --seed 0` line the
tables were made from; `scripts/rescore_results.py` re-checks those against the agents) and
its config.pbtxt's layout, and prints one markdown row per task and critic-target variant:
the mean deterministic success over seeds of SPiRL (`spirl_s*`, or `spirl-n5_s*` with 5-step
targets), the reference's entropy SSP (`ssp-entropy[-n5]_s*`) and the three flat methods
(`flat-prior`, `bc-sac`, `sac`, one-step in both variants), then the verdict. The bar: SPiRL
>= 0.9, SSP <= 0.5 and every flat method <= 0.1, each over 3 seeds. A variant whose SPiRL was
not shipped gets no row; a method with fewer than 3 seeds makes the row "incomplete".
Only the standard library.
"""
import argparse
import glob
import json
import os
import re
import sys
import tempfile

SEEDS = 3
SPIRL_MIN, SSP_MAX, FLAT_MAX = 0.9, 0.5, 0.1
FLAT_METHODS = ["flat-prior", "bc-sac", "sac"]
VARIANTS = [("one-step", "spirl", "ssp-entropy"), ("5-step", "spirl-n5", "ssp-entropy-n5")]


def read_task(task_dir):
    """{method: [success per seed, in seed order]} and the layout of one results/maze_* dir."""
    scores, layout = {}, None
    for path in sorted(glob.glob(os.path.join(task_dir, "*_s[0-9]*", "published.json"))):
        agent_dir = os.path.dirname(path)
        match = re.fullmatch(r"(.+)_s(\d+)", os.path.basename(agent_dir))
        if not match:
            continue
        with open(path) as f:
            lines = [line for line in f.read().splitlines() if line.strip()]
        if not lines:
            sys.exit(f"maze_family_bar: {path} is empty")
        try:
            success = json.loads(lines[-1])["deterministic"]["success_rate"]
        except (ValueError, KeyError, TypeError) as e:
            sys.exit(f"maze_family_bar: {path}: no deterministic success_rate ({e})")
        scores.setdefault(match.group(1), []).append((int(match.group(2)), float(success)))
        config = os.path.join(agent_dir, "config.pbtxt")
        if layout is None and os.path.exists(config):
            with open(config) as f:
                found = re.search(r'^\s*layout:\s*"([^"]+)"', f.read(), re.MULTILINE)
            layout = found.group(1) if found else None
    return {m: [v for _, v in sorted(s)] for m, s in scores.items()}, layout


def mean(values):
    return sum(values) / len(values)


def verdict(scores, spirl, ssp):
    """(met: bool or None for incomplete, reason) for one variant of one task."""
    needed = [spirl, ssp] + FLAT_METHODS
    short = [m for m in needed if len(scores.get(m, [])) < SEEDS]
    if short:
        return None, "incomplete: " + ", ".join(
            f"{m} {len(scores.get(m, []))} of {SEEDS} seeds" for m in short)
    failures = []
    if mean(scores[spirl]) < SPIRL_MIN:
        failures.append(f"SPiRL {mean(scores[spirl]):.2f} < {SPIRL_MIN}")
    if mean(scores[ssp]) > SSP_MAX:
        failures.append(f"SSP {mean(scores[ssp]):.2f} > {SSP_MAX}")
    for m in FLAT_METHODS:
        if mean(scores[m]) > FLAT_MAX:
            failures.append(f"{m} {mean(scores[m]):.2f} > {FLAT_MAX}")
    return (False, "not met: " + "; ".join(failures)) if failures else (True, "met")


def cell(scores, method):
    values = scores.get(method)
    if not values:
        return "-"
    return f"{mean(values):.2f} ({', '.join(f'{v:.2f}' for v in values)})"


def report(results):
    rows, tally = [], {name: [0, 0] for name, _, _ in VARIANTS}
    for task_dir in sorted(glob.glob(os.path.join(results, "maze_*"))):
        scores, layout = read_task(task_dir)
        if os.path.isdir(os.path.join(task_dir, "skill_model")) or not scores:
            continue  # the demo's agents (with their own skill model), the shared models
        for name, spirl, ssp in VARIANTS:
            if spirl not in scores:
                continue
            met, reason = verdict(scores, spirl, ssp)
            if met is not None:
                tally[name][0] += met
                tally[name][1] += 1
            rows.append((os.path.basename(task_dir), layout or "?", name, cell(scores, spirl),
                         cell(scores, ssp), *(cell(scores, m) for m in FLAT_METHODS), reason))
    lines = ["| results | layout | targets | SPiRL | SSP, entropy | flat prior | BC + SAC | SAC | bar |",
             "|---|---|---|---|---|---|---|---|---|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    lines.append("")
    for name, (met, complete) in tally.items():
        lines.append(f"{name}: the bar is met on {met} of the {complete} tasks shipped complete")
    return "\n".join(lines), tally


def write_agent(root, task, method, seed, success, layout):
    d = os.path.join(root, task, f"{method}_s{seed}")
    os.makedirs(d)
    with open(os.path.join(d, "published.json"), "w") as f:
        f.write(json.dumps({"deterministic": {"success_rate": success}}) + "\n")
    with open(os.path.join(d, "config.pbtxt"), "w") as f:
        f.write(f'maze {{\n  layout: "{layout}"\n}}\n')


def self_test():
    with tempfile.TemporaryDirectory() as root:
        flat = {"flat-prior": 0.0, "bc-sac": 0.0, "sac": 0.0}
        tasks = {
            # met with 5-step targets; one-step SPiRL lost it on one seed
            "maze_a": ({"spirl": [1, 0, 1], "ssp-entropy": [0, 0, 0], "spirl-n5": [1, 1, 1],
                        "ssp-entropy-n5": [1, 0, 0]}, flat),
            # the flat prior learns it
            "maze_b": ({"spirl": [1, 1, 1], "ssp-entropy": [0, 0, 0]},
                       dict(flat, **{"flat-prior": 0.9})),
            # the SSP's 5-step seeds solve it twice: 0.67 > 0.5
            "maze_c": ({"spirl-n5": [1, 1, 1], "ssp-entropy-n5": [1, 1, 0]}, flat),
            # one seed short
            "maze_d": ({"spirl-n5": [1, 1], "ssp-entropy-n5": [0, 0, 0]}, flat),
        }
        for task, (methods, flats) in tasks.items():
            for method, values in methods.items():
                for seed, v in enumerate(values):
                    write_agent(root, task, method, seed, v, f"rooms:42x42:{task}")
            for method, v in flats.items():
                for seed in range(SEEDS):
                    write_agent(root, task, method, seed, v, f"rooms:42x42:{task}")
        os.makedirs(os.path.join(root, "maze_demo", "spirl_s0"))  # no published.json: ignored
        text, tally = report(root)
        expect = {
            ("maze_a", "one-step"): "not met: SPiRL 0.67 < 0.9",
            ("maze_a", "5-step"): "met",
            ("maze_b", "one-step"): "not met: flat-prior 0.90 > 0.1",
            ("maze_c", "5-step"): "not met: SSP 0.67 > 0.5",
            ("maze_d", "5-step"): "incomplete: spirl-n5 2 of 3 seeds",
        }
        rows = {}
        for line in text.splitlines():
            cells = [c.strip() for c in line.strip("|").split("|")]
            if len(cells) == 9 and cells[0].startswith("maze_"):
                rows[(cells[0], cells[2])] = cells[8]
        errors = [f"{key}: got {rows.get(key)!r}, want {want!r}"
                  for key, want in expect.items() if rows.get(key) != want]
        if set(rows) != set(expect):
            errors.append(f"rows {sorted(rows)} != {sorted(expect)}")
        if tally != {"one-step": [0, 2], "5-step": [1, 2]}:
            errors.append(f"tally {tally}")
        if "rooms:42x42:maze_a" not in text:
            errors.append("the layout is not read from config.pbtxt")
        if errors:
            print(text)
            sys.exit("maze_family_bar self-test failed:\n" + "\n".join(errors))
    print("maze_family_bar self-test: ok")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser.add_argument("--results", default=os.path.join(here, "results"))
    parser.add_argument("--self-test", action="store_true")
    args = parser.parse_args()
    if args.self_test:
        self_test()
        return
    if not os.path.isdir(args.results):
        sys.exit(f"maze_family_bar: {args.results} is not a directory")
    print(report(args.results)[0])


if __name__ == "__main__":
    main()
