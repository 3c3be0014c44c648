#!/usr/bin/env python3
"""What an exact critic could score in a `spirl rank-candidates` CSV.

At each decision, the candidates' true spread is the sample variance of their R-rollout mean
soft returns less the mean of each candidate's rollout variance over R (the noise on a
mean). Averaged over decisions, an exact critic's expected correlation with the measured
means is sqrt(true / (true + noise)): the ceiling the reported Spearman is to be read
against. (The continuations' seeds are shared by the candidates; this ignores that, which
is conservative when the continuations diverge, as they do in the block-stacking physics.)

Usage: scripts/rank_ceiling.py RANK.csv [RANK.csv ...] [--rollouts R]   (R: default 4)
       scripts/rank_ceiling.py --self-test   (synthetic CSVs of known spread; ctest runs it)
"""
import collections
import csv
import io
import random
import statistics
import sys


def summarize(rows_by_decision, rollouts):
    """(true spread, noise on a mean, ceiling correlation, Q spread), or None without data."""
    true_var, noise_var, q_spread = [], [], []
    for rows in rows_by_decision.values():
        if len(rows) < 2:
            continue
        means = [float(r["soft_return"]) for r in rows]
        noise = statistics.mean(float(r["soft_return_std"]) ** 2 / rollouts for r in rows)
        true_var.append(statistics.variance(means) - noise)
        noise_var.append(noise)
        q_spread.append(statistics.pstdev(float(r["q_min"]) for r in rows))
    if not true_var:
        return None
    true, noise = max(statistics.mean(true_var), 0.0), statistics.mean(noise_var)
    ceiling = (true / (true + noise)) ** 0.5 if true + noise > 0 else 0.0
    return true ** 0.5, noise ** 0.5, ceiling, statistics.mean(q_spread), len(true_var)


def read(f):
    by_decision = collections.defaultdict(list)
    for row in csv.DictReader(f):
        by_decision[(row["episode"], row["decision"])].append(row)
    return by_decision


def synthetic_csv(true_spread, noise, rollouts, decisions=400, candidates=8, seed=1):
    """A rank-candidates CSV whose candidates' values have std true_spread and whose
    rollouts have std noise."""
    rng = random.Random(seed)
    out = io.StringIO()
    out.write("episode,decision,step,candidate,q_min,discounted_return,soft_return,score,"
              "soft_return_std\n")
    for d in range(decisions):
        for c in range(candidates):
            value = 1000 + rng.gauss(0, true_spread)
            returns = [value + rng.gauss(0, noise) for _ in range(rollouts)]
            mean = statistics.mean(returns)
            out.write(f"0,{d},{10 * d},{c},{value:.3f},{mean:.3f},{mean:.3f},0,"
                      f"{statistics.stdev(returns):.3f}\n")
    out.seek(0)
    return out


def self_test():
    failures = 0
    for true_spread, noise, rollouts in ((200, 400, 4), (0, 400, 4), (150, 300, 16)):
        got_true, got_noise, ceiling, _, _ = summarize(
            read(synthetic_csv(true_spread, noise, rollouts)), rollouts)
        noise_on_mean = noise / rollouts ** 0.5
        want = (true_spread ** 2 / (true_spread ** 2 + noise_on_mean ** 2)) ** 0.5
        ok = (abs(got_true - true_spread) < 0.1 * noise_on_mean + 0.1 * true_spread + 1e-9 or
              (true_spread == 0 and got_true < 0.35 * noise_on_mean)) and \
            abs(got_noise - noise_on_mean) < 0.05 * noise_on_mean and abs(ceiling - want) < 0.1
        print(f"self-test: true {true_spread} noise {noise} x{rollouts}: estimated true "
              f"{got_true:.0f}, noise on a mean {got_noise:.0f} (want {noise_on_mean:.0f}), "
              f"ceiling {ceiling:.2f} (want {want:.2f}): {'ok' if ok else 'FAILED'}")
        failures += not ok
    return 1 if failures else 0


def main(argv):
    if argv == ["--self-test"]:
        return self_test()
    rollouts = 4
    if "--rollouts" in argv:
        i = argv.index("--rollouts")
        rollouts = int(argv[i + 1])
        argv = argv[:i] + argv[i + 2:]
    if not argv:
        print(__doc__, file=sys.stderr)
        return 2
    for path in argv:
        with open(path) as f:
            summary = summarize(read(f), rollouts)
        if summary is None:
            print(f"{path}: no decision with two or more candidates", file=sys.stderr)
            return 1
        true, noise, ceiling, q_spread, decisions = summary
        print(f"{path}: {decisions} decisions; candidates' true spread {true:.0f}, "
              f"noise on a mean {noise:.0f}, ceiling correlation {ceiling:.2f}; "
              f"the critics' Q spread {q_spread:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
