"""The robot side of trajcat.serve.v1.PolicyService, in Python: the same behaviour as the C++
runtime (include/trajcat/serve/action_queue.h), for Python robot stacks.

Observations are ``{stream name: sequence of floats}`` holding exactly the streams the server
reads (``PolicyClient.info().observation_streams``). Times are seconds on the robot's own
monotonic clock. Actions come back as lists of floats (one list per time).
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import grpc

from trajcat.serve.v1 import policy_pb2, policy_pb2_grpc

Observation = Dict[str, Sequence[float]]


class CallError(RuntimeError):
    """A failed call: ``code`` is the grpc.StatusCode, the message names address and field."""

    def __init__(self, message: str, code: grpc.StatusCode):
        super().__init__(message)
        self.code = code


@dataclass
class ServerInfo:
    protocol: str
    observation_streams: Dict[str, int]
    action_dim: int
    action_kinds: List[str]
    window_s: float
    trained_rates_hz: List[float]
    representation: str
    tasks: List[str]
    latency_ms: Dict[str, float]
    max_actions: int


class PolicyClient:
    """Blocking calls with a deadline (``timeout_s``); the channel reconnects by itself."""

    def __init__(self, address: str = "127.0.0.1:50051", token: Optional[str] = None,
                 tls_ca: Optional[str] = None, timeout_s: float = 1.0):
        if not (0 < timeout_s < 3600):
            raise ValueError(f"timeout_s {timeout_s}: expected > 0 and < 3600")
        self.address = address
        self.timeout_s = timeout_s
        self._metadata = (("authorization", f"Bearer {token}"),) if token else ()
        options = [("grpc.initial_reconnect_backoff_ms", 100),
                   ("grpc.min_reconnect_backoff_ms", 100),
                   ("grpc.max_reconnect_backoff_ms", 1000)]
        if tls_ca:
            with open(tls_ca, "rb") as f:
                credentials = grpc.ssl_channel_credentials(root_certificates=f.read())
            self._channel = grpc.secure_channel(address, credentials, options=options)
        else:
            self._channel = grpc.insecure_channel(address, options=options)
        self._stub = policy_pb2_grpc.PolicyServiceStub(self._channel)

    def _call(self, method: str, request):
        try:
            return getattr(self._stub, method)(request, timeout=self.timeout_s,
                                               metadata=self._metadata)
        except grpc.RpcError as e:
            raise CallError(f"{self.address} {method}: {e.code().name}: {e.details()}",
                            e.code()) from None

    def info(self) -> ServerInfo:
        r = self._call("GetInfo", policy_pb2.GetInfoRequest())
        return ServerInfo(
            protocol=r.protocol,
            observation_streams={s.name: s.size for s in r.observation_streams},
            action_dim=r.action_dim, action_kinds=list(r.action_kinds), window_s=r.window_s,
            trained_rates_hz=list(r.trained_rates_hz), representation=r.representation,
            tasks=list(r.tasks),
            latency_ms={"count": r.latency.count, "p50": r.latency.p50_ms,
                        "p90": r.latency.p90_ms, "p99": r.latency.p99_ms,
                        "max": r.latency.max_ms},
            max_actions=r.max_actions_per_request)

    def act(self, observation: Observation, observation_time_s: float, control_rate_hz: float,
            times_s: Optional[Sequence[float]] = None, count: Optional[int] = None,
            task: str = "", seed: Optional[int] = None):
        """Actions at ``times_s`` (or ``count`` steps from the observation):
        returns (times, actions), actions one list of action_dim floats per time."""
        request = policy_pb2.ActRequest(task=task, observation_time_s=observation_time_s,
                                        control_rate_hz=control_rate_hz)
        for name, values in observation.items():
            request.observation.add(name=name, values=[float(v) for v in values])
        if times_s is not None:
            request.times_s.extend(float(t) for t in times_s)
        if count is not None:
            request.count = count
        if seed is not None:
            request.seed = seed
        r = self._call("Act", request)
        d = r.action_dim
        if d < 1 or len(r.actions) != d * len(r.times_s):
            raise CallError(f"{self.address} Act: {len(r.actions)} values for "
                            f"{len(r.times_s)} times x {d} dims", grpc.StatusCode.INTERNAL)
        values = list(r.actions)
        return list(r.times_s), [values[i * d:(i + 1) * d] for i in range(len(r.times_s))]


@dataclass
class QueueStep:
    action: List[float]
    held: bool = False        # nothing queued for this step: the last action again
    requested: bool = False   # a request left at this step
    depth: int = 0            # actions still queued after this one
    latency_ms: float = -1.0  # round trip of a chunk that arrived before this step
    error: str = ""           # a request failure that arrived before this step


@dataclass
class _Timed:
    t: float
    a: List[float] = field(default_factory=list)


class ActionQueue:
    """An action queue at the robot's rate (see the C++ ActionQueue for the exact rules):
    asks for the next chunk on a background thread when fewer than ``refill`` x N actions are
    queued, for the times they will run at (after the measured latency), blends the overlap
    (``receding``, ``linear`` or ``none``) and holds the last action when nothing is queued."""

    _KEPT = 8

    def __init__(self, client: PolicyClient, fs: float, window_s: Optional[float] = None,
                 task: str = "", refill: float = 0.5, blend: str = "receding",
                 latency_margin_s: float = 0.0, retry_s: float = 0.05):
        if window_s is None:
            window_s = client.info().window_s
        if not (fs > 0 and math.isfinite(fs)) or round(fs * window_s) < 2:
            raise ValueError(f"fs {fs} Hz x window {window_s} s: fewer than 2 steps")
        if not (0 < refill <= 1):
            raise ValueError(f"refill {refill}: expected a fraction in (0, 1]")
        if blend not in ("receding", "linear", "none"):
            raise ValueError(f"blend '{blend}': expected receding, linear or none")
        self.client, self.fs, self.window_s, self.task = client, fs, window_s, task
        self.refill, self.blend = refill, blend
        self.latency_margin_s, self.retry_s = latency_margin_s, retry_s
        self.steps = round(fs * window_s)
        self._queue: List[_Timed] = []
        self._last: List[float] = []
        self._round_trips: List[float] = []
        self._retry_after = -math.inf
        self._seed: Optional[int] = None
        self._requests = 0
        self._lock = threading.Lock()
        self._thread: Optional[threading.Thread] = None
        self._finished = None  # (times, actions, error, round_trip_s)

    def latency_estimate_s(self) -> float:
        return max(self._round_trips, default=0.0) + self.latency_margin_s

    def _times(self, now: float, first: int) -> List[float]:
        return [now + k / self.fs for k in range(min(first, self.steps - 1), self.steps)]

    def _ask(self, obs: Observation, now: float, first: int):
        seed = None if self._seed is None else self._seed + self._requests
        self._requests += 1
        return dict(observation=obs, observation_time_s=now, control_rate_hz=self.fs,
                    times_s=self._times(now, first), task=self.task, seed=seed)

    def _note_round_trip(self, seconds: float):
        self._round_trips = (self._round_trips + [seconds])[-self._KEPT:]

    def start(self, observation: Observation, now: float, seed: Optional[int] = None):
        """Forgets the queue and waits for a first chunk for the whole window."""
        if self._thread is not None:
            self._thread.join()
        self._queue, self._last, self._finished = [], [], None
        self._retry_after, self._seed, self._requests = -math.inf, seed, 0
        t0 = time.monotonic()
        times, actions = self.client.act(**self._ask(observation, now, 0))
        self._note_round_trip(time.monotonic() - t0)
        self._merge(times, actions)

    def _merge(self, times, actions):
        half = 0.5 / self.fs
        incoming = [_Timed(t, list(a)) for t, a in zip(times, actions)]
        if not incoming:
            return
        if self.blend == "none":
            end = self._queue[-1].t + half if self._queue else -math.inf
            self._queue += [e for e in incoming if e.t > end]
            return
        start = incoming[0].t - half
        kept = [e for e in self._queue if e.t < start]
        overlap = [e for e in self._queue if e.t >= start]
        if self.blend == "linear":
            n = min(len(overlap), len(incoming))
            for i in range(n):
                w = (i + 1) / (n + 1)
                incoming[i].a = [(1 - w) * o + w * x for o, x in zip(overlap[i].a, incoming[i].a)]
        self._queue = kept + incoming

    def _work(self, request):
        t0 = time.monotonic()
        try:
            times, actions = self.client.act(**request)
            result = (times, actions, "", time.monotonic() - t0)
        except Exception as e:  # noqa: BLE001 - any failure: hold and retry
            result = ([], [], str(e), time.monotonic() - t0)
        with self._lock:
            self._finished = result

    def next(self, observation: Observation, now: float) -> QueueStep:
        """The action for the control step at ``now``; never waits for the server."""
        step = QueueStep(action=[])
        with self._lock:
            done, self._finished = self._finished, None
        if done is not None:
            times, actions, error, round_trip = done
            step.latency_ms = 1000 * round_trip
            if error:
                step.error = error
                self._retry_after = now + self.retry_s
            else:
                self._note_round_trip(round_trip)
                self._merge(times, actions)
        half = 0.5 / self.fs
        while self._queue and self._queue[0].t < now - half:
            self._queue.pop(0)
        if self._queue and self._queue[0].t <= now + half:
            self._last = self._queue.pop(0).a
        else:
            step.held = True
        step.action = list(self._last)
        step.depth = len(self._queue)
        busy = self._thread is not None and self._thread.is_alive()
        if step.depth < self.refill * self.steps and now >= self._retry_after and not busy:
            first = max(1, math.ceil(self.latency_estimate_s() * self.fs))
            self._thread = threading.Thread(target=self._work,
                                            args=(self._ask(observation, now, first),),
                                            daemon=True)
            self._thread.start()
            step.requested = True
        return step
