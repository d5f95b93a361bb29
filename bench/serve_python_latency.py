#!/usr/bin/env python3
"""Round-trip latency of the Python client (trajcat.serve.PolicyClient.act) against a running
`trajcat serve`: --requests sequential Act calls for a full chunk at --fs from a zero
observation; prints p50/p90/p99/max in ms. Then, with --queue-seconds S, the Python
ActionQueue paced at --fs for S seconds of wall-clock time: steps, steps held (control
deadlines missed), requests. With --json, writes both.

    PYTHONPATH=build/python /usr/bin/python3 bench/serve_python_latency.py \
        --server 127.0.0.1:50051 --fs 50 --requests 500 --queue-seconds 60 --json py.json
"""
import argparse
import json
import math
import os
import sys
import tempfile
import time


def percentile(values, q):
    s = sorted(values)
    return s[max(1, math.ceil(q * len(s))) - 1]


def paced_queue(client, obs, fs, seconds):
    """The ActionQueue at fs for `seconds` of wall-clock time, as a robot loop runs it."""
    from trajcat.serve import ActionQueue
    queue = ActionQueue(client, fs=fs)
    queue.start(obs, 0.0, seed=0)
    start = time.monotonic()
    steps = held = requests = late = 0
    latencies = []
    for k in range(round(seconds * fs)):
        tick = start + k / fs
        if time.monotonic() - tick > 1 / fs:
            late += 1
        time.sleep(max(0.0, tick - time.monotonic()))
        step = queue.next(obs, k / fs)
        steps += 1
        held += step.held
        requests += step.requested
        if step.latency_ms >= 0 and not step.error:
            latencies.append(step.latency_ms)
    return {"seconds": seconds, "steps": steps, "held": held, "late_steps": late,
            "requests": requests, "round_trip_p50_ms": percentile(latencies, 0.5),
            "round_trip_p99_ms": percentile(latencies, 0.99)}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--server", default="127.0.0.1:50051")
    p.add_argument("--fs", type=float, default=50.0)
    p.add_argument("--requests", type=int, default=500)
    p.add_argument("--queue-seconds", type=float, default=0)
    p.add_argument("--json")
    a = p.parse_args()
    from trajcat.serve import PolicyClient
    client = PolicyClient(a.server, timeout_s=5.0)
    info = client.info()
    obs = {name: [0.0] * size for name, size in info.observation_streams.items()}
    n = round(a.fs * info.window_s)
    times = [k / a.fs for k in range(1, n)]
    ms = []
    for i in range(a.requests):
        t0 = time.perf_counter()
        client.act(obs, 0.0, a.fs, times_s=times, seed=i)
        ms.append(1000 * (time.perf_counter() - t0))
    result = {"server": a.server, "representation": info.representation, "fs": a.fs,
              "actions_per_request": len(times), "requests": a.requests,
              "p50_ms": percentile(ms, 0.5), "p90_ms": percentile(ms, 0.9),
              "p99_ms": percentile(ms, 0.99), "max_ms": max(ms)}
    if a.queue_seconds > 0:
        result["queue"] = paced_queue(client, obs, a.fs, a.queue_seconds)
    print(json.dumps(result))
    if a.json:
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(a.json)))
        with os.fdopen(fd, "w") as f:
            json.dump(result, f, indent=2)
        os.chmod(tmp, 0o644)
        os.replace(tmp, a.json)


if __name__ == "__main__":
    sys.exit(main())
