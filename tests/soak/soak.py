#!/usr/bin/env python3
"""Soak test of the distributed service (not in the default CI; see docs/reliability.md).

Runs `spirl run` on the demo maze for a bounded time, SIGKILLs actors at random seeded
times and, once each, the learner and the replay, and lets the supervisor restart them.
Every SAMPLE_S seconds it records every daemon's RSS (/proc/PID/status) and the replay's
Stats (`spirl stats`). At the end it stops the cluster with SIGINT and checks:
  - no daemon died except those it killed (every restart matches one of its kills);
  - RSS stays bounded: each daemon alive at the end ends at most RSS_GROWTH x (its RSS at
    the middle of its life) + RSS_SLACK_MIB (the replay once its table is full);
  - transitions: an actor kill loses at most the killed actor's unacknowledged window (its
    acknowledged sequence survives: the restart continues right after it); a replay kill
    loses no acknowledged transition (acks are durable: the replay's insert log), so the
    actors log no loss at all;
  - policy versions keep increasing, across the learner's restart too.
Writes <run_dir>/soak_samples.csv, <run_dir>/soak_kills.csv and <run_dir>/soak_summary.json,
prints the summary, and exits 1 when a check fails.
Threading: single-threaded; the cluster runs as a child process group.
"""

import csv
import json
import os
import random
import re
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def env(name, default):
    return type(default)(os.environ.get(name, default))


SECONDS = env("SOAK_SECONDS", 600)
SEED = env("SOAK_SEED", 1)
SAMPLE_S = env("SOAK_SAMPLE_S", 5.0)
ACTORS = env("SOAK_ACTORS", 2)
ACTOR_KILL_EVERY_S = env("SOAK_ACTOR_KILL_EVERY_S", 60.0)  # mean gap between actor kills
SPIRL = os.path.abspath(os.environ.get("SPIRL", os.path.join(ROOT, "build-soak", "spirl")))
RUN_DIR = os.path.abspath(os.environ.get("SOAK_RUN_DIR", f"/tmp/spirl-soak-s{SEED}"))
SKILL_MODEL = os.path.abspath(os.environ.get("SOAK_SKILL_MODEL", os.path.join(ROOT, "runs", "pretrain")))
CAPACITY = env("SOAK_REPLAY_CAPACITY", 10000)
CHECKPOINT_EVERY_S = env("SOAK_CHECKPOINT_EVERY_S", 30)
RSS_GROWTH = env("SOAK_RSS_GROWTH", 1.25)
RSS_SLACK_MIB = env("SOAK_RSS_SLACK_MIB", 32.0)
QUIET_S = env("SOAK_QUIET_S", 60.0)  # no kills in the first and last QUIET_S seconds

CONFIG = """# Written by tests/soak/soak.py: the demo maze service with a small replay (it fills and
# evicts within the soak) and restarts enough for every kill.
train {{
  run {{ run_dir: "{run_dir}" seed: {seed} }}
  skill_model: "{skill_model}"
  env {{ layout: "demo" episode_length: 2000 goal_radius: 1.0 }}
  agent {{ method: SPIRL batch_size: 256 target_divergence: 1.0 }}
  env_steps: 100000000
  warmup_transitions: 2000
  replay_capacity: {capacity}
  eval_every: 20000
  eval_episodes: 2
}}
replay {{ sampler: "uniform" checkpoint_every_s: {checkpoint_every_s} }}
learner {{ publish_every: 50 prefetch: 4 }}
actor {{ envs: 16 batch_transitions: 32 }}
launch {{ actors: {actors} max_restarts: 1000 }}
"""

PROGRESS = re.compile(r"acked seq (\d+), pending (\d+)")
CONTINUE = re.compile(r"sequences continue at (\d+)")
LOST = re.compile(r"the replay lost (\d+) acknowledged batches \(about (\d+) transitions\)")
RESTART = re.compile(r"\] (\S+) ended \((.*)\); restarting")


def role_of(cmdline):
    """The daemon name `spirl run` gives a child, from its argv."""
    if len(cmdline) < 2:
        return None
    if cmdline[1] in ("replay", "learner"):
        return cmdline[1]
    if cmdline[1] == "actor":
        if "--eval" in cmdline:
            return "evaluator"
        if "--id" in cmdline:
            return "actor-" + cmdline[cmdline.index("--id") + 1]
    return None


def children(parent):
    """{role: pid} of the live children of `parent`."""
    found = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                stat = f.read()
            ppid = int(stat[stat.rindex(")") + 2:].split()[1])
            if ppid != parent:
                continue
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                argv = [a.decode() for a in f.read().split(b"\0") if a]
        except (OSError, ValueError, IndexError):
            continue
        role = role_of(argv)
        if role:
            found[role] = int(entry)
    return found


def rss_mib(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def replay_endpoint():
    try:
        with open(os.path.join(RUN_DIR, "endpoints", "replay.pbtxt")) as f:
            m = re.search(r'replay:\s*"([^"]+)"', f.read())
            return m.group(1) if m else None
    except OSError:
        return None


def replay_stats():
    endpoint = replay_endpoint()
    if not endpoint:
        return None
    try:
        out = subprocess.run([SPIRL, "stats", endpoint, "--timeout-ms", "2000"], capture_output=True, text=True,
                             timeout=10)
    except subprocess.TimeoutExpired:
        return None
    if out.returncode != 0:
        return None
    try:
        stats = json.loads(out.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return None
    # protobuf's JSON names fields in lowerCamelCase; this script uses the proto's names.
    return {re.sub(r"[A-Z]", lambda m: "_" + m.group(0).lower(), k): v for k, v in stats.items()}


def learner_version():
    """The policy version of the newest learner_metrics.csv row (None before the first)."""
    try:
        with open(os.path.join(RUN_DIR, "learner_metrics.csv")) as f:
            rows = list(csv.DictReader(f))
        return int(float(rows[-1]["policy_version"])) if rows else None
    except (OSError, KeyError, ValueError):
        return None


def read_log(role):
    try:
        with open(os.path.join(RUN_DIR, "logs", role + ".log"), errors="replace") as f:
            return f.read()
    except OSError:
        return ""


def kill_schedule(rng):
    """[(time_s, target)]: actors at exponential gaps, the learner once, the replay once."""
    kills = []
    lo, hi = QUIET_S, SECONDS - QUIET_S
    if hi <= lo:
        return kills
    t = lo + rng.expovariate(1.0 / ACTOR_KILL_EVERY_S)
    while t < hi:
        kills.append((t, "actor-%d" % rng.randrange(ACTORS)))
        t += rng.expovariate(1.0 / ACTOR_KILL_EVERY_S)
    kills.append((lo + (hi - lo) * rng.uniform(0.25, 0.4), "learner"))
    kills.append((lo + (hi - lo) * rng.uniform(0.6, 0.75), "replay"))
    return sorted(kills)


def main():
    if not os.access(SPIRL, os.X_OK):
        sys.exit(f"soak: no spirl binary at {SPIRL} (build it: cmake --build build-soak --target spirl, or set SPIRL)")
    if not os.path.exists(os.path.join(SKILL_MODEL, "skill_model.spirlts")):
        sys.exit(f"soak: no skill model in {SKILL_MODEL} (scripts/demo.sh pretrains one; or set SOAK_SKILL_MODEL)")
    if os.path.exists(RUN_DIR):
        subprocess.run(["rm", "-rf", RUN_DIR], check=True)
    os.makedirs(RUN_DIR)
    config_path = os.path.join(RUN_DIR, "soak_config.pbtxt")
    with open(config_path, "w") as f:
        f.write(CONFIG.format(run_dir=RUN_DIR, seed=SEED, skill_model=SKILL_MODEL, capacity=CAPACITY,
                              checkpoint_every_s=CHECKPOINT_EVERY_S, actors=ACTORS))
    rng = random.Random(SEED)
    schedule = kill_schedule(rng)
    print(f"soak: {SECONDS} s, seed {SEED}, {ACTORS} actors, {len(schedule)} kills planned, run dir {RUN_DIR}",
          flush=True)
    run_out = open(os.path.join(RUN_DIR, "soak_spirl_run.out"), "w")
    cluster = subprocess.Popen([SPIRL, "run", config_path, "--run-dir", RUN_DIR], stdout=run_out,
                               stderr=subprocess.STDOUT, start_new_session=True)
    start = time.monotonic()
    samples, kills, failures = [], [], []
    first_seen = {}  # pid -> time it was first sampled
    next_sample = start
    pending_kills = list(schedule)
    last_stats = None
    insert_rate = []  # (t, inserted) for the replay-kill bound
    try:
        while True:
            now = time.monotonic() - start
            if cluster.poll() is not None:
                failures.append(f"spirl run exited on its own ({cluster.returncode}) at {now:.0f} s")
                break
            if now >= SECONDS:
                break
            live = children(cluster.pid)
            if pending_kills and now >= pending_kills[0][0]:
                _, target = pending_kills.pop(0)
                pid = live.get(target)
                # `spirl run` restarts the learner with --resume, which fails without a learner
                # checkpoint; a replay killed before its first checkpoint restarts empty. Both
                # kills wait for their daemon's first checkpoint.
                needs = {"learner": "learner_checkpoint.spirlts", "replay": "replay/checkpoint.spirlrb"}.get(target)
                if needs and not os.path.exists(os.path.join(RUN_DIR, needs)):
                    pending_kills.append((now + 10, target))
                    pending_kills.sort()
                    print(f"soak: [{now:5.0f}s] {target} has no checkpoint yet; its kill waits 10 s", flush=True)
                    continue
                if pid is None:
                    print(f"soak: [{now:5.0f}s] {target} not running; kill skipped", flush=True)
                else:
                    log = read_log(target)
                    acked = pending = None
                    for m in PROGRESS.finditer(log):
                        acked, pending = int(m.group(1)), int(m.group(2))
                    kill = {"t_s": round(now, 1), "target": target, "pid": pid, "log_offset": len(log),
                            "acked_seq_logged": acked, "pending_logged": pending,
                            "replay_inserted_before": last_stats["inserted_transitions"] if last_stats else None,
                            "replay_checkpoint_inserts_before":
                                last_stats["last_checkpoint_inserts"] if last_stats else None}
                    os.kill(pid, signal.SIGKILL)
                    kills.append(kill)
                    print(f"soak: [{now:5.0f}s] SIGKILL {target} (pid {pid})", flush=True)
            if time.monotonic() >= next_sample:
                next_sample += SAMPLE_S
                stats = replay_stats()
                version = learner_version()
                row = {"t_s": round(now, 1), "learner_version": version}
                if stats:
                    last_stats = {k: int(stats.get(k, 0)) for k in
                                  ("inserted_transitions", "size", "capacity", "newest_policy_version",
                                   "duplicates_dropped", "checkpoints", "last_checkpoint_inserts", "clients")}
                    last_stats["server_instance"] = stats.get("server_instance", "")
                    last_stats["rejected"] = sum(int(v) for v in stats.get("rejected", {}).values())
                    row.update({"replay_" + k: v for k, v in last_stats.items()})
                    insert_rate.append((now, last_stats["inserted_transitions"]))
                for role, pid in sorted(live.items()):
                    first_seen.setdefault(pid, now)
                    samples.append({"t_s": round(now, 1), "role": role, "pid": pid, "rss_mib": rss_mib(pid),
                                    "age_s": round(now - first_seen[pid], 1)})
                row["processes"] = len(live)
                samples.append({"t_s": row["t_s"], "role": "_cluster", "pid": cluster.pid,
                                "rss_mib": None, "age_s": None, **{k: v for k, v in row.items() if k != "t_s"}})
                print(f"soak: [{now:5.0f}s] " + ", ".join(f"{r} {rss_mib(p) or 0:.0f} MiB" for r, p in
                                                         sorted(live.items())) +
                      (f" | replay {last_stats['size']}/{last_stats['capacity']} inserted "
                       f"{last_stats['inserted_transitions']}" if stats else " | replay -") +
                      f" | version {version}", flush=True)
            time.sleep(0.2)
    finally:
        final_live = children(cluster.pid)
        final_rss = {role: rss_mib(pid) for role, pid in final_live.items()}
        final_stats = replay_stats()
        if cluster.poll() is None:
            cluster.send_signal(signal.SIGINT)  # spirl run stops its daemons in order
            try:
                cluster.wait(timeout=180)
            except subprocess.TimeoutExpired:
                failures.append("spirl run did not stop within 180 s of SIGINT")
                os.killpg(cluster.pid, signal.SIGKILL)
                cluster.wait()
        run_out.close()

    wall = time.monotonic() - start
    write_outputs(samples, kills, {"passed": False, "failures": ["analysis did not finish"]})  # raw data first
    summary = analyse(samples, kills, failures, final_live, final_rss, final_stats, insert_rate, cluster.returncode,
                      wall)
    write_outputs(samples, kills, summary)
    print(json.dumps(summary, indent=2))
    print("soak: " + ("PASS" if summary["passed"] else "FAIL: " + "; ".join(summary["failures"])))
    return 0 if summary["passed"] else 1


def analyse(samples, kills, failures, final_live, final_rss, final_stats, insert_rate, exit_code, wall):
    failures = list(failures)
    if exit_code not in (0, None):
        failures.append(f"spirl run exited {exit_code} after SIGINT")
    # 1. Restarts: every one must be one of our kills.
    with open(os.path.join(RUN_DIR, "soak_spirl_run.out"), errors="replace") as f:
        run_out = f.read()
    restarts = [(m.group(1), m.group(2)) for m in RESTART.finditer(run_out)]
    restarted = {}
    for role, _ in restarts:
        restarted[role] = restarted.get(role, 0) + 1
    killed = {}
    for k in kills:
        killed[k["target"]] = killed.get(k["target"], 0) + 1
    unexpected = {r: n - killed.get(r, 0) for r, n in restarted.items() if n > killed.get(r, 0)}
    if unexpected:
        failures.append(f"unexpected deaths (restarts beyond our kills): {unexpected}; see {RUN_DIR}/logs")
    missing = {r: n - restarted.get(r, 0) for r, n in killed.items() if n > restarted.get(r, 0)}
    if missing:
        failures.append(f"killed but not restarted: {missing}")
    expected_roles = {"replay", "learner", "evaluator"} | {f"actor-{i}" for i in range(ACTORS)}
    if set(final_live) != expected_roles:
        failures.append(f"alive at the end: {sorted(final_live)}, expected {sorted(expected_roles)}")

    # 2. RSS per role: first/last/max over the run; the bound on each daemon alive at the end.
    rss = {}
    by_pid = {}
    for s in samples:
        if s["role"] == "_cluster" or s["rss_mib"] is None:
            continue
        r = rss.setdefault(s["role"], {"first_mib": s["rss_mib"], "max_mib": s["rss_mib"], "instances": set()})
        r["last_mib"] = s["rss_mib"]
        r["max_mib"] = max(r["max_mib"], s["rss_mib"])
        r["instances"].add(s["pid"])
        by_pid.setdefault(s["pid"], []).append(s)
    cluster_rows = [s for s in samples if s["role"] == "_cluster"]
    full_at = next((s["t_s"] for s in cluster_rows if s.get("replay_size") and
                    s.get("replay_size") >= s.get("replay_capacity", 1 << 62)), None)
    rss_checks = {}
    for role, pid in final_live.items():
        life = by_pid.get(pid, [])
        if role == "replay" and full_at is not None:
            life = [s for s in life if s["t_s"] >= full_at]
        if len(life) < 4:
            rss_checks[role] = {"judged": False, "why": f"only {len(life)} samples in its judged life"}
            continue
        mid = life[len(life) // 2]["rss_mib"]
        end = final_rss.get(role) or life[-1]["rss_mib"]
        bound = RSS_GROWTH * mid + RSS_SLACK_MIB
        rss_checks[role] = {"judged": True, "mid_mib": round(mid, 1), "final_mib": round(end, 1),
                            "bound_mib": round(bound, 1), "life_s": life[-1]["t_s"] - life[0]["t_s"]}
        if role == "replay" and full_at is None:
            rss_checks[role]["note"] = "table never full: growth is the table filling"
        elif end > bound:
            failures.append(f"{role} RSS grew to {end:.0f} MiB, beyond {bound:.0f} MiB "
                            f"({RSS_GROWTH} x {mid:.0f} MiB at mid-life + {RSS_SLACK_MIB:.0f} MiB)")
    # RSS per role once a minute (the newest sample at or before each minute mark).
    timeline = {}
    for s in samples:
        if s["role"] == "_cluster" or s["rss_mib"] is None:
            continue
        timeline.setdefault(s["role"], {})[int(s["t_s"] // 60)] = round(s["rss_mib"], 1)
    for r in rss.values():
        r["instances"] = len(r["instances"])
        for k in ("first_mib", "last_mib", "max_mib"):
            r[k] = round(r[k], 1)

    # 3. Transitions. Actor kills: the restart continues right after the last acked sequence
    #    logged before the kill (acked data survives); the loss is at most what was pending.
    credits = 8
    actor_kills = []
    for k in kills:
        if not k["target"].startswith("actor-"):
            continue
        after = read_log(k["target"])[k["log_offset"]:]
        m = CONTINUE.search(after)
        entry = {"t_s": k["t_s"], "actor": k["target"], "acked_seq_logged": k["acked_seq_logged"],
                 "pending_logged": k["pending_logged"], "continued_at": int(m.group(1)) if m else None}
        if entry["continued_at"] is None:
            failures.append(f"{k['target']} killed at {k['t_s']} s never reconnected")
        elif k["acked_seq_logged"] is not None and entry["continued_at"] <= k["acked_seq_logged"]:
            failures.append(f"{k['target']} killed at {k['t_s']} s: acknowledged sequence {k['acked_seq_logged']} "
                            f"was lost (continued at {entry['continued_at']})")
        if None not in (entry["continued_at"], k["acked_seq_logged"], k["pending_logged"]):
            # Held at the last log line and not stored: an estimate (the actor went on stepping
            # until the kill; some of what it held was stored but its ack not yet received).
            entry["lost_batches_estimate"] = max(
                0, k["acked_seq_logged"] + k["pending_logged"] - (entry["continued_at"] - 1))
        actor_kills.append(entry)
    pending = [e["pending_logged"] for e in actor_kills if e["pending_logged"] is not None]
    lost_estimate = sum(e.get("lost_batches_estimate", 0) for e in actor_kills)
    #    Replay kill: what was acknowledged after its last checkpoint is at risk; actors' resend
    #    windows recover it, and they log what they could not.
    lost_logged = 0
    for i in range(ACTORS):
        for m in LOST.finditer(read_log(f"actor-{i}")):
            lost_logged += int(m.group(2))
    replay_kills = []
    rates = [(b[1] - a[1]) / (b[0] - a[0]) for a, b in zip(insert_rate, insert_rate[1:])
             if b[0] > a[0] and b[1] >= a[1]]
    mean_rate = sum(rates) / len(rates) if rates else 0.0
    for k in kills:
        if k["target"] != "replay":
            continue
        restored = next((s.get("replay_inserted_transitions") for s in cluster_rows
                         if s["t_s"] > k["t_s"] and s.get("replay_inserted_transitions") is not None), None)
        at_risk = (k["replay_inserted_before"] or 0) - (k["replay_checkpoint_inserts_before"] or 0)
        replay_kills.append({"t_s": k["t_s"], "inserted_before": k["replay_inserted_before"],
                             "checkpointed_before": k["replay_checkpoint_inserts_before"],
                             "acked_after_checkpoint": at_risk, "first_inserted_after_restart": restored})
    # Acks are durable (the replay's insert log): a replay kill loses nothing acknowledged.
    bound = 0
    if lost_logged > bound:
        failures.append(f"actors logged {lost_logged} acknowledged transitions lost by the replay; durable acks "
                        f"allow none")
    final_inserted = final_stats.get("inserted_transitions") if final_stats else None
    if final_inserted is not None:
        final_inserted = int(final_inserted)
    before = max((k["replay_inserted_before"] or 0 for k in kills if k["target"] == "replay"), default=0)
    if final_inserted is not None and final_inserted <= before:
        failures.append(f"the replay's insert counter did not pass its value before the kill ({final_inserted} <= "
                        f"{before}): inserts stopped")

    # 4. Policy versions: the learner's, non-decreasing over the samples and increasing overall,
    #    and higher after its restart than before it.
    versions = [(s["t_s"], s["learner_version"]) for s in cluster_rows if s.get("learner_version") is not None]
    # A resumed learner rewrites learner_metrics.csv back to its checkpoint, so the newest row's
    # version may drop once, right after the learner's kill; the check below it (after the
    # restart above before) holds the published versions to increasing.
    learner_kills = [k["t_s"] for k in kills if k["target"] == "learner"]
    drops = [(a, b) for a, b in zip(versions, versions[1:]) if b[1] < a[1]
             and not any(a[0] <= t + 1.0 and b[0] >= t and b[0] - t <= 60.0 for t in learner_kills)]
    if drops:
        failures.append(f"learner policy version went down: {drops[:3]}")
    if len(versions) < 2 or versions[-1][1] <= versions[0][1]:
        failures.append(f"learner policy version did not increase: {versions[:1]} .. {versions[-1:]}")
    learner_kill = next((k["t_s"] for k in kills if k["target"] == "learner"), None)
    version_around_kill = None
    if learner_kill is not None:
        pre = [v for t, v in versions if t <= learner_kill]
        post = [v for t, v in versions if t > learner_kill]
        version_around_kill = {"before": pre[-1] if pre else None, "after_final": post[-1] if post else None}
        if pre and post and post[-1] <= pre[-1]:
            failures.append(f"policy version after the learner restart ({post[-1]}) not above before ({pre[-1]})")

    return {
        "passed": not failures,
        "failures": failures,
        "seconds": SECONDS, "wall_s": round(wall, 1), "seed": SEED, "actors": ACTORS, "run_dir": RUN_DIR,
        "kills": {t: n for t, n in sorted(killed.items())},
        "restarts": {r: n for r, n in sorted(restarted.items())},
        "unexpected_deaths": unexpected,
        "rss_mib": rss, "rss_checks": rss_checks,
        "rss_mib_by_minute": {role: [v for _, v in sorted(t.items())] for role, t in sorted(timeline.items())}, "replay_full_at_s": full_at,
        "actor_kills": actor_kills,
        # A killed actor loses what it held unacknowledged: about `pending` batches at its last
        # log line; at most max_pending_batches (256), about 2 x credits while connected.
        "actor_kill_loss": {"max_pending_logged_batches": max(pending) if pending else None,
                            "estimated_lost_transitions": 32 * lost_estimate,
                            "bound_batches_per_kill": 256, "connected_window_batches": 2 * credits,
                            "batch_transitions": 32},
        "replay_kills": replay_kills,
        "replay_kill_loss": {"lost_logged_by_actors": lost_logged, "bound_transitions": bound,
                             "mean_insert_rate_per_s": round(mean_rate, 1), "checkpoint_every_s": CHECKPOINT_EVERY_S},
        "final_replay": final_stats and {k: final_stats.get(k) if k == "rejected" else int(final_stats.get(k, 0)) for k in
                                         ("inserted_transitions", "size", "duplicates_dropped", "rejected",
                                          "checkpoints", "newest_policy_version")},
        "learner_versions": {"first": versions[0] if versions else None, "last": versions[-1] if versions else None,
                             "around_learner_kill": version_around_kill},
    }


def write_outputs(samples, kills, summary):
    keys = []
    for s in samples:
        for k in s:
            if k not in keys:
                keys.append(k)
    with open(os.path.join(RUN_DIR, "soak_samples.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(samples)
    with open(os.path.join(RUN_DIR, "soak_kills.csv"), "w", newline="") as f:
        fields = ["t_s", "target", "pid", "acked_seq_logged", "pending_logged", "replay_inserted_before",
                  "replay_checkpoint_inserts_before"]
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(kills)
    with open(os.path.join(RUN_DIR, "soak_summary.json"), "w") as f:
        json.dump(summary, f, indent=2)


if __name__ == "__main__":
    sys.exit(main())
