"""A small Python client for the spirl service, written from docs/protocol.md and proto/service.proto.

Needs only pyzmq and protobuf (Debian: python3-zmq python3-protobuf) plus `protoc`
(protobuf-compiler) to generate the message classes; numpy is used when importable.

Bindings: the .proto files import each other as "proto/xxx.proto", so they are compiled with
the repository root as the include path:

    protoc -I <repo root> --python_out=<dir> proto/*.proto

which writes <dir>/proto/service_pb2.py and friends. `load_bindings()` does that into a
temporary directory the first time a message is needed (from $SPIRL_SOURCE_DIR, or the
checkout this file lives in), or imports bindings you generated yourself
(`load_bindings(out_dir=...)`, or $SPIRL_PROTO_PY_DIR).

Wire format (docs/protocol.md, "Framing"): every message is one ZeroMQ frame holding one
serialised `spirl.proto.Message`. Clients use DEALER sockets; the servers' ROUTER sockets
add and strip the routing id themselves.

    from spirl_client import ReplayClient, SnapshotClient
    actor = ReplayClient("tcp://127.0.0.1:7460", "ACTOR", "py-actor-0",
                         env_spec=(obs_dim, action_dim, horizon), config_fingerprint=fp)
    actor.hello()                        # raises HandshakeRefused with the server's reason
    ack = actor.insert(obs, action, reward, next_obs, done)   # waits for the InsertAck
    print(actor.stats().inserted_transitions)
    snap = SnapshotClient("tcp://127.0.0.1:7462").fetch()     # ParameterSnapshot

The clients are synchronous (one request in flight, waiting for its reply), except that
`ReplayClient.request_sample` / `receive_sample` let a learner keep several sample requests
outstanding, as the protocol allows. Not thread-safe: one client per thread.
"""

import atexit
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import zmq

try:  # optional: arrays come back as numpy arrays when it is there, as lists otherwise
    import numpy as _np
except ImportError:  # pragma: no cover - depends on the machine
    _np = None

PROTOCOL_VERSION = 1  # kProtocolVersion in common/net/protocol.h
DEFAULT_TIMEOUT_S = 10.0
TRANSIENT_ERROR_CODES = ("busy", "over_budget", "over_credit")  # IsTransientErrorCode

# ---------------------------------------------------------------------------------------
# Bindings


class BindingsError(RuntimeError):
    """The protobuf message classes could not be generated or imported."""


_pb = None  # the proto.service_pb2 module once loaded
_generated_dirs = []


def _repo_root_guess():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(os.path.dirname(here))  # clients/python/ -> repository root
    return root if os.path.isfile(os.path.join(root, "proto", "service.proto")) else None


def generate_bindings(source_dir, out_dir, protoc="protoc"):
    """Compiles source_dir/proto/*.proto into out_dir/proto/*_pb2.py; returns out_dir.

    `-I source_dir` (the repository root) is required because the files import each other as
    "proto/xxx.proto". An empty out_dir/proto/__init__.py is written so that `proto` is a
    regular package and wins over any unrelated `proto` package installed on sys.path.
    """
    protos = sorted(glob.glob(os.path.join(source_dir, "proto", "*.proto")))
    if not protos:
        raise BindingsError(f"no proto/*.proto under {source_dir}")
    if shutil.which(protoc) is None:
        raise BindingsError(f"'{protoc}' not found (Debian: apt-get install protobuf-compiler)")
    os.makedirs(out_dir, exist_ok=True)
    relative = [os.path.relpath(p, source_dir) for p in protos]
    result = subprocess.run([protoc, "-I", source_dir, "--python_out=" + out_dir] + relative,
                            cwd=source_dir, capture_output=True, text=True)
    if result.returncode != 0:
        raise BindingsError(f"protoc failed ({result.returncode}): {result.stderr.strip()}")
    open(os.path.join(out_dir, "proto", "__init__.py"), "a").close()
    return out_dir


def load_bindings(source_dir=None, out_dir=None):
    """Returns the generated `proto.service_pb2` module, generating it first when needed.

    out_dir (or $SPIRL_PROTO_PY_DIR): a directory holding proto/service_pb2.py already, or
    where to generate it. Otherwise the bindings are generated into a temporary directory
    (removed at exit) from source_dir, $SPIRL_SOURCE_DIR or the checkout holding this file.
    """
    global _pb
    if _pb is not None:
        return _pb
    out_dir = out_dir or os.environ.get("SPIRL_PROTO_PY_DIR")
    source_dir = source_dir or os.environ.get("SPIRL_SOURCE_DIR") or _repo_root_guess()
    if out_dir and os.path.isfile(os.path.join(out_dir, "proto", "service_pb2.py")):
        open(os.path.join(out_dir, "proto", "__init__.py"), "a").close()
    elif source_dir:
        if not out_dir:
            out_dir = tempfile.mkdtemp(prefix="spirl-proto-py-")
            _generated_dirs.append(out_dir)
        generate_bindings(source_dir, out_dir)
    else:
        raise BindingsError("no bindings: pass source_dir (the repository root, holding proto/) or "
                            "out_dir (holding proto/service_pb2.py), or set SPIRL_SOURCE_DIR")
    package_dir = os.path.join(os.path.abspath(out_dir), "proto")
    loaded = sys.modules.get("proto")
    if loaded is not None and package_dir not in [os.path.abspath(p) for p in getattr(loaded, "__path__", [])]:
        raise BindingsError(f"another module named 'proto' is already imported ({loaded}); "
                            "load the spirl bindings before it")
    sys.path.insert(0, os.path.abspath(out_dir))
    try:
        from proto import service_pb2  # noqa: E402 - generated above
    except ImportError as e:
        raise BindingsError(f"cannot import the generated bindings from {out_dir}: {e}") from e
    _pb = service_pb2
    return _pb


@atexit.register
def _remove_generated():
    for d in _generated_dirs:
        shutil.rmtree(d, ignore_errors=True)


# ---------------------------------------------------------------------------------------
# Errors


class SpirlError(RuntimeError):
    """A refusal from a server. `reason` is for people; `code` (the Stats.rejected key, e.g.
    "bad_shape", "sequence_gap", "no_hello"), `sequence` (the refused InsertBatch.sequence) and
    `request_id` (the refused SampleRequest.request_id) are "" / 0 from servers whose schema
    predates them."""

    def __init__(self, reason, code="", sequence=0, request_id=0):
        self.reason = reason
        self.code = code
        self.sequence = sequence
        self.request_id = request_id
        # Refused for load, not for the data (IsTransientErrorCode): retry after a pause.
        self.transient = code in TRANSIENT_ERROR_CODES
        # "expected sequence N" (a gap): the sequence the replay wants next.
        m = re.search(r"expected sequence (\d+)", reason or "")
        self.expected_sequence = int(m.group(1)) if m else None
        details = ", ".join(f"{k} {v}" for k, v in (("code", code), ("sequence", sequence),
                                                      ("request_id", request_id)) if v)
        super().__init__(f"{reason} ({details})" if details else reason)


class ServerError(SpirlError):
    """The server answered a request with spirl.proto.Error."""

    @classmethod
    def from_proto(cls, error):
        return cls(error.reason, getattr(error, "code", ""), getattr(error, "sequence", 0),
                   getattr(error, "request_id", 0))


class HandshakeRefused(SpirlError):
    """The replay answered Hello with accepted = false; `reason` says why (exit with it)."""


# ---------------------------------------------------------------------------------------
# Helpers


def _as_list(values, dtype=float):
    """Flattens a numpy array, a list of rows or a flat sequence into a flat list."""
    if values is None:
        return []
    if _np is not None and isinstance(values, _np.ndarray):
        return values.ravel().tolist()
    out = []
    for v in values:
        if isinstance(v, (list, tuple)) or (_np is not None and isinstance(v, _np.ndarray)):
            out.extend(_as_list(v, dtype))
        else:
            out.append(dtype(v))
    return out


def _rows(values, width, dtype="float32"):
    """count * width flat values -> a (count, width) array (numpy) or a list of rows."""
    values = list(values)
    if _np is not None:
        a = _np.asarray(values, dtype=dtype)
        return a.reshape(-1, width) if width else a.reshape(0, 0)
    return [values[i:i + width] for i in range(0, len(values), width)] if width else []


def _vector(values, dtype="float32"):
    values = list(values)
    return _np.asarray(values, dtype=dtype) if _np is not None else values


def make_env_spec(env_spec):
    """EnvSpec from an EnvSpec, a (obs_dim, action_dim, horizon) tuple or a dict."""
    pb = load_bindings()
    if isinstance(env_spec, pb.EnvSpec):
        return env_spec
    spec = pb.EnvSpec()
    if env_spec is None:
        return spec
    if isinstance(env_spec, dict):
        for k, v in env_spec.items():
            setattr(spec, k, int(v))
        return spec
    obs_dim, action_dim, horizon = env_spec
    spec.obs_dim, spec.action_dim, spec.horizon = int(obs_dim), int(action_dim), int(horizon)
    return spec


def parse_env_spec(text):
    """EnvSpec from the servers' log form "{obs_dim 14, action_dim 10, horizon 10}", or None."""
    m = re.search(r"obs_dim (\d+), action_dim (\d+), horizon (\d+)", text)
    return make_env_spec(tuple(int(g) for g in m.groups())) if m else None


def read_endpoint_file(path, timeout_s=DEFAULT_TIMEOUT_S, require=(), alive=None):
    """Waits (polling) for a daemon's --endpoint-file and returns the spirl.proto.Endpoints.

    require: fields that must be non-empty ("replay", "params", "snapshot"). alive: optional
    callable; returning False (the daemon died) stops the wait with RuntimeError.
    """
    from google.protobuf import text_format
    pb = load_bindings()
    deadline = time.monotonic() + timeout_s
    while True:
        if os.path.exists(path):
            with open(path) as f:
                endpoints = text_format.Parse(f.read(), pb.Endpoints())
            if all(getattr(endpoints, r) for r in require):
                return endpoints
        if alive is not None and not alive():
            raise RuntimeError(f"the daemon exited before writing {path}")
        if time.monotonic() >= deadline:
            raise TimeoutError(f"no endpoint file {path} after {timeout_s:.1f} s")
        time.sleep(0.02)


def config_fingerprint(service_config):
    """ConfigFingerprint (common/config/service_config.cc) of a ServiceConfig, in Python.

    Accepts a spirl.proto.ServiceConfig or its text format. Applies the defaults that
    ValidateServiceConfig gives the fields the fingerprint covers (the task, the agent,
    train.updates_per_transition, train.n_step_targets past one step and
    replay.samples_per_insert), keeps only those fields,
    and returns FNV-1a 64 of the deterministic serialisation as 16 lower-case hex digits.
    Keep in step with common/config/{service,train}_config.cc; the python client test checks
    it against the fingerprint a real replay logs.
    """
    pb = load_bindings()
    if isinstance(service_config, str):
        from google.protobuf import text_format
        service_config = text_format.Parse(service_config, pb.ServiceConfig())
    c = pb.ServiceConfig()
    c.CopyFrom(service_config)
    t, agent = c.train, c.train.agent
    domain = t.domain or ("kitchen" if t.HasField("kitchen") and not t.HasField("block_stack") else
                          "block_stack" if t.HasField("block_stack") else "maze")
    from proto import sac_pb2  # generated with service_pb2
    method = agent.method or sac_pb2.SPIRL
    prior_shaped = method != sac_pb2.FLAT_SAC
    # ValidateTrainConfig's domain defaults, then ResolveSacAgentConfig.
    if domain == "block_stack" and not agent.policy_extra_obs_parts and not agent.no_policy_extra_obs \
            and prior_shaped:
        agent.policy_extra_obs_parts.append("blocks")
    if domain == "kitchen" and not agent.policy_extra_obs_parts:
        agent.no_policy_extra_obs = True
    agent.method = method
    agent.gamma = agent.gamma or 0.99
    agent.tau = agent.tau or 5e-3
    agent.learning_rate = agent.learning_rate or 3e-4
    agent.batch_size = agent.batch_size or 256
    if not agent.critic_hidden:
        agent.critic_hidden.extend([256, 256])
    if not agent.flat_policy_hidden:
        agent.flat_policy_hidden.extend([256, 256])
    agent.initial_alpha = agent.initial_alpha or 1.0
    agent.kl_samples = agent.kl_samples or 10
    agent.kl_clamp = agent.kl_clamp or 100.0
    agent.skill_scale = agent.skill_scale or 2.0
    if not agent.policy_extra_obs_parts and not agent.no_policy_extra_obs and prior_shaped:
        agent.policy_extra_obs_parts.append("position")
    if domain == "maze" and not t.env.layout:
        t.env.layout = "demo"
    if domain == "block_stack":
        t.block_stack.SetInParent()
    if domain == "kitchen":
        t.kitchen.SetInParent()
    t.updates_per_transition = t.updates_per_transition or 1
    if c.replay.samples_per_insert == 0:
        c.replay.samples_per_insert = float(agent.batch_size) * t.updates_per_transition

    meaning = pb.ServiceConfig()
    if t.HasField("block_stack"):
        meaning.train.block_stack.CopyFrom(t.block_stack)
    elif t.HasField("kitchen"):
        meaning.train.kitchen.CopyFrom(t.kitchen)
    else:
        meaning.train.env.SetInParent()  # present even when empty, as mutable_env() makes it
        meaning.train.env.MergeFrom(t.env)
    if t.domain:
        meaning.train.domain = t.domain
    meaning.train.agent.CopyFrom(agent)
    meaning.train.updates_per_transition = t.updates_per_transition
    if t.n_step_targets > 1:  # 0 and 1 both mean one step
        meaning.train.n_step_targets = t.n_step_targets
    meaning.replay.samples_per_insert = c.replay.samples_per_insert
    h = 1469598103934665603
    for byte in meaning.SerializeToString(deterministic=True):
        h = ((h ^ byte) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def snapshot_tensors(snapshot):
    """{name: array} of a ParameterSnapshot's policy (numpy arrays of the tensor's shape,
    read column-major as tensor.proto stores them; without numpy: (shape, flat data))."""
    out = {}
    for t in snapshot.policy.tensors:
        shape = tuple(int(s) for s in t.shape)
        if _np is not None:
            out[t.name] = _np.asarray(list(t.data), dtype="float32").reshape(shape, order="F")
        else:
            out[t.name] = (shape, list(t.data))
    return out


class Sample:
    """A SampleBatch with its arrays shaped: obs/next_obs (count, obs_dim), action
    (count, action_dim), reward/done/key/probability/policy_version (count,), discount
    (count,) or empty: empty when every item is one-step (bootstrap with the config's gamma),
    else each item's bootstrap discount (gamma^k of a k-step transition; use it). numpy arrays
    when numpy is importable, else lists. `message` is the spirl.proto.SampleBatch."""

    def __init__(self, message, env_spec):
        self.message = message
        self.request_id = message.request_id
        self.count = message.count
        self.obs = _rows(message.obs, env_spec.obs_dim)
        self.next_obs = _rows(message.next_obs, env_spec.obs_dim)
        self.action = _rows(message.action, env_spec.action_dim)
        self.reward = _vector(message.reward)
        self.done = _vector(message.done)
        self.discount = _vector(message.discount)
        self.key = _vector(message.key, "uint64")
        self.probability = _vector(message.probability, "float64")
        self.policy_version = _vector(message.policy_version, "uint64")
        self.table_size = message.table_size
        self.inserted_transitions = message.inserted_transitions
        self.inserted_env_steps = message.inserted_env_steps

    def __repr__(self):
        return f"Sample(request_id={self.request_id}, count={self.count}, table_size={self.table_size})"


# ---------------------------------------------------------------------------------------
# Sockets


class _Connection:
    """A DEALER socket speaking one-frame spirl.proto.Message."""

    def __init__(self, endpoint, timeout_s, context=None, curve=None):
        self.endpoint = endpoint
        self.timeout_s = timeout_s
        self._context = context or zmq.Context.instance()
        self._curve = curve
        self._socket = None
        self.reconnect()

    def reconnect(self):
        """A fresh socket (a new routing id, so the replay sees a new connection: hello again)."""
        if self._socket is not None:
            self._socket.close(linger=0)
        s = self._context.socket(zmq.DEALER)
        s.setsockopt(zmq.LINGER, 0)
        s.setsockopt(zmq.RECONNECT_IVL, 100)
        s.setsockopt(zmq.RECONNECT_IVL_MAX, 5000)
        s.setsockopt(zmq.HEARTBEAT_IVL, 1000)
        s.setsockopt(zmq.HEARTBEAT_TIMEOUT, 3000)
        if self._curve:  # (server_public_key, client_public_key, client_secret_key), Z85
            s.curve_serverkey, s.curve_publickey, s.curve_secretkey = (
                k.encode() if isinstance(k, str) else k for k in self._curve)
        s.connect(self.endpoint)
        self._socket = s

    def close(self):
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None

    def send(self, message, what, timeout_s=None):
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        self._socket.setsockopt(zmq.SNDTIMEO, max(0, int(timeout_s * 1000)))
        try:
            self._socket.send(message.SerializeToString())
        except zmq.Again:
            raise TimeoutError(f"could not send {what} to {self.endpoint} within {timeout_s:.1f} s") from None

    def receive(self, what, accept, timeout_s=None):
        """Returns the first reply for which accept(message) is True; replies it rejects
        (False: late answers to earlier, timed-out requests) are dropped. accept may raise."""
        pb = load_bindings()
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        deadline = time.monotonic() + timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0 or not self._socket.poll(int(left * 1000) + 1, zmq.POLLIN):
                if time.monotonic() >= deadline:
                    raise TimeoutError(f"no reply to {what} from {self.endpoint} within {timeout_s:.1f} s")
                continue
            frames = self._socket.recv_multipart()
            if len(frames) != 1:
                continue  # not a protocol message (one frame each)
            message = pb.Message()
            try:
                message.ParseFromString(frames[0])
            except Exception:  # noqa: BLE001 - a garbled frame is skipped, not fatal
                continue
            if accept(message):
                return message


class ReplayClient:
    """One connection to the replay's ROUTER (actor, learner, evaluator or observer).

    endpoint: e.g. "tcp://127.0.0.1:7460". role: "ACTOR", "LEARNER", "EVALUATOR", "OBSERVER"
    or the spirl.proto.Role value. client_id: stable across restarts for actors ("actor-0").
    env_spec: EnvSpec, (obs_dim, action_dim, horizon) or a dict; must equal the replay's spec
    for ACTOR / LEARNER (others may leave it empty). config_fingerprint: the hex string of
    ConfigFingerprint(ServiceConfig) (see config_fingerprint()). curve: optional
    (server_public_key, client_public_key, client_secret_key) Z85 strings for CURVE.
    """

    def __init__(self, endpoint, role, client_id, env_spec=None, config_fingerprint="",
                 timeout_s=DEFAULT_TIMEOUT_S, context=None, curve=None,
                 protocol_version=PROTOCOL_VERSION):
        pb = load_bindings()
        self.role = pb.Role.Value(role) if isinstance(role, str) else int(role)
        self.client_id = client_id
        self.env_spec = make_env_spec(env_spec)
        self.config_fingerprint = config_fingerprint
        self.protocol_version = protocol_version
        self.next_sequence = 1      # of the next InsertBatch; hello() sets last_sequence + 1
        self.credits = 0            # unacknowledged batches the replay allows (informative here)
        self.server_instance = ""   # changes when the replay restarts: hello() again
        self.hello_reply = None
        self._next_request_id = 1
        self._pending_samples = set()
        self._conn = _Connection(endpoint, timeout_s, context, curve)

    def close(self):
        self._conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def reconnect(self):
        """Drops the connection (and so the session); call hello() again afterwards."""
        self._conn.reconnect()
        self._pending_samples.clear()

    # -- handshake ------------------------------------------------------------------------

    def hello(self, timeout_s=None):
        """Sends Hello, returns the accepted HelloReply; raises HandshakeRefused(reason)."""
        pb = load_bindings()
        m = pb.Message()
        h = m.hello
        h.protocol_version = self.protocol_version
        h.role = self.role
        h.client_id = self.client_id
        h.env.CopyFrom(self.env_spec)
        h.config_fingerprint = self.config_fingerprint
        self._conn.send(m, "Hello", timeout_s)
        reply = self._conn.receive("Hello", self._accept_hello, timeout_s).hello_reply
        self.server_instance = reply.server_instance
        if not reply.accepted:
            raise HandshakeRefused(reply.reason or "hello refused (no reason given)")
        self.hello_reply = reply
        if hasattr(reply, "env") and reply.HasField("env"):
            self.env_spec = reply.env  # the spec the replay holds (newer servers say it)
        self.next_sequence = reply.last_sequence + 1
        self.credits = reply.credits
        return reply

    @staticmethod
    def _accept_hello(m):
        if m.HasField("hello_reply"):
            return True
        if m.HasField("error"):  # e.g. a malformed hello
            raise ServerError.from_proto(m.error)
        return False

    # -- inserts (ACTOR) ----------------------------------------------------------------

    def insert(self, obs, action, reward, next_obs, done, env_steps=None, policy_version=None,
               sequence=None, timeout_s=None, discount=None):
        """Builds an InsertBatch from arrays and sends it (see insert_batch).

        obs, next_obs: count x obs_dim, action: count x action_dim (numpy arrays, lists of rows
        or flat, transition-major); reward, done: count. env_steps defaults to the spec's
        horizon per transition, policy_version to 0. count is len(reward). discount: None for
        one-step transitions, else count values in (0, 1], gamma^k for a k-step transition
        (reward = sum_j gamma^j R_j over its k skills; docs/protocol.md, "n-step transitions").
        """
        pb = load_bindings()
        reward = _as_list(reward)
        count = len(reward)
        b = pb.InsertBatch()
        b.count = count
        b.obs.extend(_as_list(obs))
        b.action.extend(_as_list(action))
        b.reward.extend(reward)
        b.next_obs.extend(_as_list(next_obs))
        b.done.extend(_as_list(done))
        b.env_steps.extend(_as_list(env_steps, int) if env_steps is not None
                           else [max(1, self.env_spec.horizon)] * count)
        b.policy_version.extend(_as_list(policy_version, int) if policy_version is not None else [0] * count)
        if discount is not None:
            b.discount.extend(_as_list(discount))
        return self.insert_batch(b, sequence=sequence, timeout_s=timeout_s)

    def insert_batch(self, batch, sequence=None, timeout_s=None):
        """Sends an InsertBatch and waits for its InsertAck, which it returns.

        The sequence is `sequence`, else batch.sequence when set, else next_sequence (1, 2, 3,
        ... continuing from the handshake's last_sequence + 1); next_sequence advances past a
        stored batch. An ack with duplicate = true means the replay had it already (a resend).
        Raises ServerError (reason, code, sequence, request_id, expected_sequence) on
        spirl.proto.Error, TimeoutError when no reply comes (the replay's rate limiter can
        delay acks; give a longer timeout_s then).
        """
        pb = load_bindings()
        m = pb.Message()
        m.insert.CopyFrom(batch)
        seq = sequence or batch.sequence or self.next_sequence
        m.insert.sequence = seq
        m.insert.client_id = self.client_id
        if m.insert.count == 0:
            m.insert.count = len(m.insert.reward)

        def accept(r):
            if r.HasField("insert_ack"):
                return r.insert_ack.sequence == seq  # else a late ack of an earlier send
            if r.HasField("error"):
                other = getattr(r.error, "sequence", 0) not in (0, seq) or getattr(r.error, "request_id", 0) != 0
                if not other:
                    raise ServerError.from_proto(r.error)
            return False

        self._conn.send(m, f"InsertBatch sequence {seq}", timeout_s)
        ack = self._conn.receive(f"InsertBatch sequence {seq}", accept, timeout_s).insert_ack
        if not ack.duplicate:
            self.next_sequence = max(self.next_sequence, seq + 1)
        self.credits = ack.credits
        return ack

    # -- samples (LEARNER) ------------------------------------------------------------

    def request_sample(self, batch_size, request_id=None, policy_version=0, timeout_s=None):
        """Sends a SampleRequest without waiting; returns its request_id (pipelining)."""
        pb = load_bindings()
        if request_id is None:
            request_id = self._next_request_id
        self._next_request_id = max(self._next_request_id, request_id + 1)
        m = pb.Message()
        m.sample_request.request_id = request_id
        m.sample_request.batch_size = batch_size
        m.sample_request.policy_version = policy_version
        self._conn.send(m, f"SampleRequest {request_id}", timeout_s)
        self._pending_samples.add(request_id)
        return request_id

    def receive_sample(self, request_id=None, timeout_s=None):
        """Waits for the SampleBatch of request_id (None: of any outstanding request) and
        returns it as a Sample. Raises ServerError on spirl.proto.Error, TimeoutError."""

        def accept(r):
            if r.HasField("sample_batch"):
                rid = r.sample_batch.request_id
                return rid == request_id if request_id is not None else rid in self._pending_samples
            if r.HasField("error"):
                rid = getattr(r.error, "request_id", 0)
                mine = rid == 0 or rid == request_id or (request_id is None and rid in self._pending_samples)
                if mine and getattr(r.error, "sequence", 0) == 0:
                    self._pending_samples.discard(rid if rid else request_id)
                    raise ServerError.from_proto(r.error)
            return False

        what = f"SampleRequest {request_id}" if request_id is not None else "SampleRequest"
        batch = self._conn.receive(what, accept, timeout_s).sample_batch
        self._pending_samples.discard(batch.request_id)
        return Sample(batch, self.env_spec)

    def sample(self, batch_size, request_id=None, policy_version=0, timeout_s=None):
        """Sends SampleRequest{request_id, batch_size, policy_version} and returns the Sample.

        The replay answers only once its rate limiter allows batch_size samples (and not before
        min_size_to_sample items are stored), so this can wait; TimeoutError after timeout_s.
        """
        rid = self.request_sample(batch_size, request_id, policy_version, timeout_s)
        return self.receive_sample(rid, timeout_s)

    # -- stats (anyone, no handshake) -------------------------------------------------

    def stats(self, timeout_s=None):
        """Sends StatsRequest and returns spirl.proto.Stats (needs no hello)."""
        pb = load_bindings()
        m = pb.Message()
        m.stats_request.SetInParent()
        self._conn.send(m, "StatsRequest", timeout_s)

        def accept(r):
            if r.HasField("stats"):
                return True
            if r.HasField("error") and not getattr(r.error, "sequence", 0) and not getattr(r.error, "request_id", 0):
                raise ServerError.from_proto(r.error)
            return False

        stats = self._conn.receive("StatsRequest", accept, timeout_s).stats
        return stats


class SnapshotClient:
    """Asks the learner's snapshot ROUTER (learner.snapshot_bind, default
    tcp://127.0.0.1:7462) for its current ParameterSnapshot. No handshake is needed."""

    def __init__(self, endpoint, timeout_s=DEFAULT_TIMEOUT_S, context=None, curve=None):
        load_bindings()
        self._conn = _Connection(endpoint, timeout_s, context, curve)

    def close(self):
        self._conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def fetch(self, have_version=0, timeout_s=None):
        """Sends SnapshotRequest{have_version}; returns the ParameterSnapshot (version,
        updates, env_steps, policy: a TensorSet). Its policy holds no tensors when the
        learner has nothing newer than have_version. Raises ServerError (e.g. "no snapshot
        yet"), TimeoutError. snapshot_tensors() turns the tensors into arrays."""
        pb = load_bindings()
        m = pb.Message()
        m.snapshot_request.have_version = have_version
        self._conn.send(m, "SnapshotRequest", timeout_s)

        def accept(r):
            if r.HasField("snapshot"):
                return True
            if r.HasField("error"):
                raise ServerError.from_proto(r.error)
            return False

        return self._conn.receive("SnapshotRequest", accept, timeout_s).snapshot
