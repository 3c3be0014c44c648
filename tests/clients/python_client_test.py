#!/usr/bin/python3
"""Integration test of clients/python/spirl_client.py against real `spirl replay` and
`spirl learner` processes.

Makes a tiny pretrained skill model (`spirl collect`, `spirl pretrain`) and a small service
config in a temporary directory, starts the daemons on ports the OS picks (their
--endpoint-file), and checks through the Python client: the config fingerprint computed in
Python equals the replay's; a parameter snapshot (version >= 1, tensors) from the learner's
snapshot socket; refused handshakes (fingerprint, env spec); an ACTOR handshake and inserts
acked with sequences 1, 2, 3; a duplicate resend acked duplicate = true; bad-shape,
non-finite, gap and no-hello inserts refused with Error; a re-handshake resuming from
last_sequence; stats counting all of it; a LEARNER handshake, a refused insert from it, and
sampled (also pipelined) batches holding exactly the inserted transitions. The daemons are
killed at the end, failure or not. No fixed ports, no sleeping as synchronisation: every wait
polls a condition with a deadline.

Usage: python_client_test.py SPIRL_BINARY SOURCE_DIR
Exits 0 on success, 1 on failure, 77 (ctest's SKIP_RETURN_CODE) when pyzmq, protobuf or
protoc is missing. SPIRL_KEEP_TMP=1 keeps the temporary directory (logs, configs).
"""
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

SKIP = 77
DEADLINE_S = 30.0  # for any one thing the daemons should do


def missing_dependencies():
    missing = []
    for module, package in (("zmq", "python3-zmq"), ("google.protobuf", "python3-protobuf")):
        try:
            __import__(module)
        except ImportError:
            missing.append(package)
    if shutil.which("protoc") is None:
        missing.append("protobuf-compiler (protoc)")
    return missing


class Failed(Exception):
    pass


failures = []


def one_line(message):
    from google.protobuf import text_format
    return "{" + text_format.MessageToString(message, as_one_line=True) + "}"


def check(condition, what):
    """Records a failed expectation and goes on."""
    if not condition:
        failures.append(what)
        print(f"FAIL: {what}", flush=True)
    return condition


def require(condition, what):
    """A failed expectation the rest of the test depends on."""
    if not condition:
        raise Failed(what)


def wait_for(condition, what, timeout_s=DEADLINE_S, alive=None):
    """Polls condition() (returns a truthy value when met) until timeout_s; returns its value."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if alive is not None:
            dead = alive()
            if dead:
                raise Failed(f"{what}: {dead}")
        if time.monotonic() >= deadline:
            raise Failed(f"{what}: not within {timeout_s:.0f} s")
        time.sleep(0.02)  # polling interval, not synchronisation


def _die_with_parent():
    """In the child: SIGKILL when this test process dies, however it dies (ctest's timeout)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


class Daemon:
    """A `spirl ...` child process whose stdout and stderr go to a log file."""

    def __init__(self, name, argv, log_path):
        self.name, self.log_path = name, log_path
        self._log = open(log_path, "wb")
        self.process = subprocess.Popen(argv, stdout=self._log, stderr=subprocess.STDOUT,
                                        stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent)

    def log(self):
        with open(self.log_path, errors="replace") as f:
            return f.read()

    def dead(self):
        """None while running, else why it is not."""
        rc = self.process.poll()
        return None if rc is None else f"{self.name} exited with {rc}; log {self.log_path}:\n{self.log()[-3000:]}"

    def stop(self, timeout_s=DEADLINE_S):
        """SIGTERM and wait; returns the exit status (None if it had to be killed)."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.kill()
                return None
        self._log.close()
        return self.process.returncode

    def kill(self):
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self._log.close()


def run(argv, what, log_path):
    with open(log_path, "wb") as log:
        result = subprocess.run(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                timeout=120)
    if result.returncode != 0:
        with open(log_path, errors="replace") as f:
            raise Failed(f"{what} exited with {result.returncode}:\n{f.read()[-3000:]}")


def make_skill_model(spirl, tmp):
    """A small maze dataset and a tiny pretrained skill model (as tests/integration's
    MakeSkillModel does); returns the model's run directory."""
    data = os.path.join(tmp, "maze.spirlds")
    run([spirl, "collect", "--out", data, "--episodes", "40", "--seed", "3", "--workers", "1", "--no-progress"],
        "spirl collect", os.path.join(tmp, "collect.log"))
    skills = os.path.join(tmp, "skills")
    config = os.path.join(tmp, "pretrain.pbtxt")
    with open(config, "w") as f:
        f.write(f'run {{ run_dir: "{skills}" log_level: "warn" }}\n'
                f'dataset: "{data}"\n'
                'model { hidden: 32 prior_layers: 2 }\n'
                'steps: 200 batch_size: 32 log_every: 100 validation_every: 200 checkpoint_every: 200\n')
    run([spirl, "pretrain", config], "spirl pretrain", os.path.join(tmp, "pretrain.log"))
    return skills


def service_config_text(tmp, skills):
    """tests/integration/service_cluster.h's SmallServiceConfig, sampling from 8 items on, with
    3-step targets (so the fingerprint check covers n_step_targets)."""
    return f"""train {{
  run {{ run_dir: "{os.path.join(tmp, 'run')}" seed: 1 log_level: "info" }}
  skill_model: "{skills}"
  n_step_targets: 3
  env {{ layout: "demo" episode_length: 400 }}
  agent {{ batch_size: 32 critic_hidden: 32 critic_hidden: 32 }}
  warmup_transitions: 8
  replay_capacity: 100000
  env_steps: 100000000
  eval_episodes: 1
}}
replay {{ bind: "tcp://127.0.0.1:*" checkpoint_every_s: 1 }}
learner {{ params_bind: "tcp://127.0.0.1:*" snapshot_bind: "tcp://127.0.0.1:*" publish_every: 10 checkpoint_every: 50 }}
actor {{ envs: 4 batch_transitions: 8 eval_every_updates: 100 }}
"""


def log_match(daemon, pattern, skip=None):
    """The first match of pattern in the daemon's log (lines matching `skip` ignored)."""
    for line in daemon.log().splitlines():
        if skip and re.search(skip, line):
            continue
        m = re.search(pattern, line)
        if m:
            return m
    return None


def find_env_spec(sc, replay, endpoint, fingerprint):
    """The EnvSpec the replay holds. From its log: the spec it pins at start or the one the
    learner's hello fixed ("env spec {obs_dim N, action_dim M, horizon H} ..." or "env spec
    N,M,H (obs_dim,action_dim,horizon) ..."; refusals, which name other specs, are skipped). Failing that, from the protocol: an OBSERVER hello
    with a spec no run has is refused naming the replay's ("... differs from the replay's
    {...}"); an observer does not fix the spec, so the probe is harmless."""
    refusal = r"refused|differs|rejected"
    m = log_match(replay, r"env spec \{(obs_dim \d+, action_dim \d+, horizon \d+)\}", skip=refusal)
    if m:
        return sc.parse_env_spec(m.group(1))
    m = log_match(replay, r"env spec (\d+),(\d+),(\d+) \(obs_dim,action_dim,horizon\)", skip=refusal)
    if m:
        return sc.make_env_spec(tuple(int(g) for g in m.groups()))
    probe = sc.ReplayClient(endpoint, "OBSERVER", "python-spec-probe", (1, 1, 1), fingerprint, timeout_s=DEADLINE_S)
    try:
        probe.hello()
    except sc.HandshakeRefused as e:
        m = re.search(r"the replay's \{(obs_dim \d+, action_dim \d+, horizon \d+)\}", e.reason)
        if m:
            return sc.parse_env_spec(m.group(1))
    finally:
        probe.close()
    return None


def transitions(first, count, spec):
    """count transitions numbered from `first`, with values float32 represents exactly."""
    rows = []
    for i in range(first, first + count):
        rows.append({
            "obs": [i + j / 16 for j in range(spec.obs_dim)],
            "next_obs": [i + 0.5 + j / 16 for j in range(spec.obs_dim)],
            "action": [-i - k / 8 for k in range(spec.action_dim)],
            "reward": i * 0.25,
            "done": float(i % 2),
            "env_steps": spec.horizon + i % 3,
            "policy_version": i + 1,
        })
    return rows


def insert(client, rows, **kwargs):
    return client.insert(obs=[r["obs"] for r in rows], action=[r["action"] for r in rows],
                         reward=[r["reward"] for r in rows], next_obs=[r["next_obs"] for r in rows],
                         done=[r["done"] for r in rows], env_steps=[r["env_steps"] for r in rows],
                         policy_version=[r["policy_version"] for r in rows], **kwargs)


def expect_error(sc, what, call, code=None, reason=None, sequence=None):
    """call() must raise ServerError; checks its reason, and its code / sequence when the
    server's schema has them (older servers leave them empty)."""
    try:
        call()
    except sc.ServerError as e:
        print(f"  {what}: Error{{reason '{e.reason}', code '{e.code}', sequence {e.sequence}}}", flush=True)
        if reason:
            check(re.search(reason, e.reason), f"{what}: reason '{e.reason}' does not match '{reason}'")
        if code and e.code:
            check(e.code == code, f"{what}: code '{e.code}', expected '{code}'")
        if sequence is not None and e.sequence:
            check(e.sequence == sequence, f"{what}: Error.sequence {e.sequence}, expected {sequence}")
        return e
    check(False, f"{what}: accepted, expected an Error")
    return None


def expect_refused(sc, what, client, reason):
    try:
        client.hello()
    except sc.HandshakeRefused as e:
        print(f"  {what}: refused: {e.reason}", flush=True)
        check(re.search(reason, e.reason), f"{what}: reason '{e.reason}' does not match '{reason}'")
        return
    check(False, f"{what}: accepted, expected a refusal")


def test(spirl, source, tmp, daemons):
    sys.dont_write_bytecode = True  # no __pycache__ in the source tree
    sys.path.insert(0, os.path.join(source, "clients", "python"))
    import spirl_client as sc
    sc.load_bindings(source_dir=source, out_dir=os.path.join(tmp, "py"))
    from google.protobuf import text_format

    started = time.monotonic()
    skills = make_skill_model(spirl, tmp)
    print(f"skill model ready in {time.monotonic() - started:.1f} s", flush=True)
    config_text = service_config_text(tmp, skills)
    config_path = os.path.join(tmp, "service.pbtxt")
    with open(config_path, "w") as f:
        f.write(config_text)

    # The replay, on a port the OS picks.
    replay_file = os.path.join(tmp, "replay.endpoints")
    replay = Daemon("replay", [spirl, "replay", config_path, "--bind", "tcp://127.0.0.1:*",
                               "--endpoint-file", replay_file], os.path.join(tmp, "replay.log"))
    daemons.append(replay)
    endpoint = sc.read_endpoint_file(replay_file, DEADLINE_S, ["replay"], alive=lambda: not replay.dead()).replay
    m = wait_for(lambda: log_match(replay, r"serving on .*fingerprint ([0-9a-f]{16})"),
                 "replay's 'serving on ... fingerprint' log line", alive=replay.dead)
    fingerprint = m.group(1)
    python_fingerprint = sc.config_fingerprint(text_format.Parse(config_text, sc.load_bindings().ServiceConfig()))
    print(f"replay at {endpoint}, fingerprint {fingerprint} (python: {python_fingerprint})", flush=True)
    check(python_fingerprint == fingerprint,
          f"config_fingerprint() {python_fingerprint} differs from the replay's {fingerprint}")
    one_step = text_format.Parse(config_text, sc.load_bindings().ServiceConfig())
    one_step.train.n_step_targets = 1
    one_step_fingerprint = sc.config_fingerprint(one_step)
    check(one_step_fingerprint != fingerprint, "one-step and 3-step configs share a fingerprint")
    one_step.train.n_step_targets = 0
    check(sc.config_fingerprint(one_step) == one_step_fingerprint, "n_step_targets 0 and 1 differ")

    # The learner: it says hello to the replay (fixing the env spec there) and serves snapshots.
    learner_file = os.path.join(tmp, "learner.endpoints")
    learner = Daemon("learner", [spirl, "learner", config_path, "--replay", endpoint,
                                 "--params-bind", "tcp://127.0.0.1:*", "--snapshot-bind", "tcp://127.0.0.1:*",
                                 "--endpoint-file", learner_file], os.path.join(tmp, "learner.log"))
    daemons.append(learner)
    learner_endpoints = sc.read_endpoint_file(learner_file, DEADLINE_S, ["params", "snapshot"],
                                              alive=lambda: not learner.dead())
    spec = wait_for(lambda: find_env_spec(sc, replay, endpoint, fingerprint), "the replay's env spec",
                    alive=lambda: learner.dead() or replay.dead())
    print(f"env spec {{obs_dim {spec.obs_dim}, action_dim {spec.action_dim}, horizon {spec.horizon}}}; "
          f"learner snapshots at {learner_endpoints.snapshot}", flush=True)
    require(spec.obs_dim > 0 and spec.action_dim > 0, "the env spec has a zero dimension")

    # Parameter snapshot from the learner's ROUTER: version 1 (the prior) before any update.
    with sc.SnapshotClient(learner_endpoints.snapshot) as snapshots:
        snapshot = snapshots.fetch(have_version=0)
        tensors = sc.snapshot_tensors(snapshot)
        print(f"snapshot version {snapshot.version}: {len(tensors)} tensors, e.g. "
              + ", ".join(f"{t.name} {list(t.shape)}" for t in snapshot.policy.tensors[:3]), flush=True)
        check(snapshot.version >= 1, f"snapshot version {snapshot.version}, expected >= 1")
        check(len(snapshot.policy.tensors) > 0, "the snapshot holds no tensors")
        names = [t.name for t in snapshot.policy.tensors]
        check(len(set(names)) == len(names), f"tensor names repeat: {names}")
        for t in snapshot.policy.tensors:
            size = math.prod(t.shape) if t.shape else 0
            check(len(t.data) == size, f"tensor {t.name}: {len(t.data)} values for shape {list(t.shape)}")
            check(all(math.isfinite(v) for v in t.data), f"tensor {t.name} has a non-finite value")
        header = snapshots.fetch(have_version=snapshot.version)
        check(header.version == snapshot.version and len(header.policy.tensors) == 0,
              f"fetch(have_version={snapshot.version}): version {header.version}, "
              f"{len(header.policy.tensors)} tensors; expected the header only")
    # The learner is done with: stop it, so that it does not sample (and train) from what
    # this test inserts. Its queued sample requests may still be served (counted below).
    rc = learner.stop()
    check(rc == 0, f"learner exited with {rc} after SIGTERM")

    # Refused handshakes, each on its own connection.
    for what, client, reason in (
            ("wrong fingerprint", sc.ReplayClient(endpoint, "ACTOR", "py-actor-x", spec, "0123456789abcdef"),
             "fingerprint"),
            ("wrong env spec", sc.ReplayClient(endpoint, "ACTOR", "py-actor-x",
                                               (spec.obs_dim + 1, spec.action_dim, spec.horizon), fingerprint),
             "env spec"),
            ("wrong protocol version", sc.ReplayClient(endpoint, "ACTOR", "py-actor-x", spec, fingerprint,
                                                       protocol_version=sc.PROTOCOL_VERSION + 1),
             "protocol version")):
        with client:
            expect_refused(sc, what, client, reason)

    # The actor.
    actor = sc.ReplayClient(endpoint, "ACTOR", "py-actor-0", spec, fingerprint)
    rows = transitions(0, 12, spec)
    expect_error(sc, "insert before hello", lambda: insert(actor, rows[:4]), code="no_hello", reason="hello first")
    reply = actor.hello()
    print(f"actor hello accepted: last_sequence {reply.last_sequence}, credits {reply.credits}, "
          f"instance {reply.server_instance}", flush=True)
    check(reply.accepted and reply.last_sequence == 0, f"actor hello: {one_line(reply)}")
    check(reply.credits >= 1, f"actor hello: credits {reply.credits}")
    check(reply.server_instance != "", "actor hello: no server_instance")
    check(actor.next_sequence == 1, f"next_sequence {actor.next_sequence} after hello, expected 1")
    for n in range(3):
        ack = insert(actor, rows[4 * n:4 * n + 4])
        check(ack.sequence == n + 1 and not ack.duplicate, f"insert {n + 1}: ack {one_line(ack)}")
    resent = insert(actor, rows[4:8], sequence=2)
    check(resent.sequence == 2 and resent.duplicate, f"resend of 2: ack {one_line(resent)}, expected duplicate")
    check(actor.next_sequence == 4, f"next_sequence {actor.next_sequence} after a duplicate, expected 4")

    extra = transitions(100, 2, spec)
    short = [list(r["obs"]) for r in extra]
    short[1] = short[1][:-1]  # one float missing
    expect_error(sc, "bad-shape insert", lambda: actor.insert(
        obs=short, action=[r["action"] for r in extra], reward=[r["reward"] for r in extra],
        next_obs=[r["next_obs"] for r in extra], done=[r["done"] for r in extra]),
        code="bad_shape", reason="obs", sequence=4)
    expect_error(sc, "non-finite insert", lambda: actor.insert(
        obs=[r["obs"] for r in extra], action=[r["action"] for r in extra], reward=[float("nan"), 0.0],
        next_obs=[r["next_obs"] for r in extra], done=[r["done"] for r in extra]),
        code="not_finite", reason="reward", sequence=4)
    expect_error(sc, "insert with a discount of 0", lambda: insert(actor, extra, discount=[0.9, 0.0]),
                 code="bad_value", reason=r"discount\[1\]", sequence=4)
    gap = expect_error(sc, "insert after a gap", lambda: insert(actor, extra, sequence=6),
                       code="sequence_gap", reason="expected sequence 4", sequence=6)
    check(gap is None or gap.expected_sequence == 4, f"expected_sequence {gap and gap.expected_sequence}")
    check(actor.next_sequence == 4, f"next_sequence {actor.next_sequence} after refusals, expected 4")

    # A restarted actor (same client_id, new connection) resumes after the stored sequence.
    with sc.ReplayClient(endpoint, "ACTOR", "py-actor-0", spec, fingerprint) as again:
        check(again.hello().last_sequence == 3, "re-hello: last_sequence is not 3")
        check(again.next_sequence == 4, f"re-hello: next_sequence {again.next_sequence}")

    env_steps = sum(r["env_steps"] for r in rows)

    def stats_settled():
        s = actor.stats()
        ok = (s.inserted_transitions == 12 and s.size == 12 and s.duplicates_dropped == 1
              and s.rejected.get("bad_shape", 0) == 1 and s.rejected.get("not_finite", 0) == 1
              and s.rejected.get("sequence_gap", 0) == 1 and s.rejected.get("no_hello", 0) == 1)
        return s if ok else None

    try:
        stats = wait_for(stats_settled, "stats counting the inserts and refusals", timeout_s=DEADLINE_S)
    except Failed as e:
        stats = actor.stats()
        check(False, f"{e}; stats: {text_format.MessageToString(stats, as_one_line=True)}")
    print("stats: " + text_format.MessageToString(stats, as_one_line=True), flush=True)
    check(stats.inserted_env_steps == env_steps, f"inserted_env_steps {stats.inserted_env_steps}, expected {env_steps}")
    check(stats.newest_policy_version == 12, f"newest_policy_version {stats.newest_policy_version}")
    check(stats.rejected.get("refused_hello", 0) >= 3, f"refused_hello {stats.rejected.get('refused_hello', 0)}")
    check(stats.server_instance == reply.server_instance, "stats: another server_instance")
    with sc.ReplayClient(endpoint, "OBSERVER", "py-observer") as observer:  # stats need no hello
        check(observer.stats().inserted_transitions == 12, "stats without hello")

    # The learner side: hello, no inserts, samples holding what was inserted.
    learner_client = sc.ReplayClient(endpoint, "LEARNER", "py-learner", spec, fingerprint)
    check(learner_client.hello().accepted, "learner hello")
    expect_error(sc, "insert from a LEARNER", lambda: insert(learner_client, rows[:1]), code="wrong_role",
                 reason="only actors")
    by_reward = {r["reward"]: r for r in rows}

    def check_sample(sample, request_id, size):
        check(sample.request_id == request_id, f"sample request_id {sample.request_id}, expected {request_id}")
        check(sample.count == size, f"sample count {sample.count}, expected {size}")
        check(sample.table_size == 12 and sample.inserted_transitions == 12,
              f"sample table_size {sample.table_size}, inserted_transitions {sample.inserted_transitions}")
        check(sample.inserted_env_steps == env_steps, f"sample inserted_env_steps {sample.inserted_env_steps}")
        check(len(sample.obs) == size and all(len(o) == spec.obs_dim for o in sample.obs), "sample obs shape")
        check(len(sample.action) == size and all(len(a) == spec.action_dim for a in sample.action),
              "sample action shape")
        for i in range(sample.count):
            r = by_reward.get(float(sample.reward[i]))
            if not check(r is not None, f"sampled reward {sample.reward[i]} was never inserted"):
                continue
            got = {"obs": [float(v) for v in sample.obs[i]], "next_obs": [float(v) for v in sample.next_obs[i]],
                   "action": [float(v) for v in sample.action[i]], "done": float(sample.done[i]),
                   "policy_version": int(sample.policy_version[i])}
            for field, value in got.items():
                check(value == r[field], f"sampled transition {rows.index(r)}: {field} {value}, inserted {r[field]}")
            check(abs(float(sample.probability[i]) - 1 / 12) < 1e-9, f"probability {sample.probability[i]}")
        check(len(sample.discount) == 0, f"one-step items only, yet {len(sample.discount)} discounts")

    sample = learner_client.sample(8, request_id=7, policy_version=20, timeout_s=DEADLINE_S)
    print(f"sampled {sample}", flush=True)
    check_sample(sample, 7, 8)
    first = learner_client.request_sample(5)   # pipelined: two outstanding
    second = learner_client.request_sample(3)
    check(first != second and first > 7, f"request ids {first}, {second}")
    check_sample(learner_client.receive_sample(first, timeout_s=DEADLINE_S), first, 5)
    check_sample(learner_client.receive_sample(second, timeout_s=DEADLINE_S), second, 3)
    expect_error(sc, "sample of batch_size 0", lambda: learner_client.sample(0, timeout_s=DEADLINE_S), code="malformed",
                 reason="batch_size")
    check(actor.stats().sampled_transitions >= 16, "stats: sampled_transitions below 16")
    actor.close()
    learner_client.close()

    # A clean stop: the replay's JSON summary line.
    rc = replay.stop()
    check(rc == 0, f"replay exited with {rc} after SIGTERM")
    check('"inserted_transitions":12' in replay.log(), "replay's summary line lacks inserted_transitions 12")


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    spirl, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    missing = missing_dependencies()
    system_python = "/usr/bin/python3"
    if missing and os.path.exists(system_python) and not os.environ.get("SPIRL_PYTHON_CLIENT_REEXEC") \
            and os.path.realpath(sys.executable) != os.path.realpath(system_python):
        # Run as `python3 ...` under another interpreter (pyenv, a venv): Debian's packages
        # live with the system one, so try that before skipping.
        os.environ["SPIRL_PYTHON_CLIENT_REEXEC"] = "1"
        os.execv(system_python, [system_python, os.path.abspath(__file__)] + sys.argv[1:])
    if missing:
        print(f"SKIP: the Python client test needs {', '.join(missing)} (scripts/install-deps.sh installs them)")
        return SKIP
    if not os.access(spirl, os.X_OK):
        print(f"FAIL: {spirl} is not an executable")
        return 1
    # SIGTERM (ctest, a user) ends the test through the clean-up below.
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    started = time.monotonic()
    tmp = tempfile.mkdtemp(prefix="spirl-python-client-")
    daemons = []
    try:
        test(spirl, source, tmp, daemons)
    except (Failed, TimeoutError) as e:
        failures.append(str(e))
        print(f"FAIL: {e}", flush=True)
    except Exception as e:  # noqa: BLE001 - report anything with the logs below
        import traceback
        traceback.print_exc()
        failures.append(f"{type(e).__name__}: {e}")
    finally:
        for d in daemons:
            d.kill()
        if failures:
            for d in daemons:
                print(f"--- {d.name} log ({d.log_path}), last lines:\n{d.log()[-4000:]}")
        if os.environ.get("SPIRL_KEEP_TMP"):
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    elapsed = time.monotonic() - started
    if failures:
        print(f"{len(failures)} failure(s) in {elapsed:.1f} s:")
        for f in failures:
            print(f"  {f.splitlines()[0] if f else f}")
        return 1
    print(f"PASS in {elapsed:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
