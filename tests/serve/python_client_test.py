#!/usr/bin/env python3
"""The Python client against a real `trajcat serve`: metadata, seeded actions reproducible,
errors mapped to CallError naming the field, and the ActionQueue at 20 Hz in real time with
no step held. Run by ctest (tests/CMakeLists.txt) with the built binary and build/python."""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--trajcat", required=True)
    p.add_argument("--pythonpath", required=True)
    a = p.parse_args()
    sys.path.insert(0, a.pythonpath)
    from trajcat.serve import ActionQueue, CallError, PolicyClient  # noqa: E402
    import grpc  # noqa: E402

    with tempfile.TemporaryDirectory() as d:
        demos, ckpt = os.path.join(d, "lift.hdf5"), os.path.join(d, "raw.ckpt")
        run = lambda *args: subprocess.run([a.trajcat, *args], check=True,  # noqa: E731
                                           capture_output=True, text=True)
        run("sim", "collect", "--task", "lift", "--fs", "20", "--episodes", "3", "--out", demos)
        run("train-policy", "--data", demos, "--repr", "raw", "--preset", "tiny", "--steps", "20",
            "--threads", "1", "--quiet", "--out", ckpt)
        server = subprocess.Popen([a.trajcat, "serve", "--policy", ckpt, "--listen",
                                   "127.0.0.1:0"], stdout=subprocess.PIPE, text=True)
        try:
            port = None
            deadline = time.time() + 60
            while port is None and time.time() < deadline:
                line = server.stdout.readline()  # the log goes to stdout
                m = re.search(r"\(port (\d+)\)", line)
                port = m.group(1) if m else None
            assert port, "the server never said which port it listens on"
            check(PolicyClient(f"127.0.0.1:{port}", timeout_s=5.0), ActionQueue, CallError, grpc)
        finally:
            server.terminate()
            out = server.communicate(timeout=30)[0]
        assert server.returncode == 0, f"serve exited {server.returncode}: {out}"
        assert "latency (queue wait + prediction): n " in out, out
    print("python client: all checks passed")


def check(client, ActionQueue, CallError, grpc):
    info = client.info()
    assert info.protocol == "trajcat.serve.v1", info.protocol
    assert info.action_dim == 7 and info.representation == "raw", info
    assert abs(info.window_s - 1.0) < 1e-9
    obs = {name: [0.0] * size for name, size in info.observation_streams.items()}
    times, actions = client.act(obs, 5.0, 20.0, count=4, seed=3)
    assert len(times) == 4 and all(len(a) == 7 for a in actions), (times, actions)
    assert abs(times[1] - 5.05) < 1e-9
    assert client.act(obs, 5.0, 20.0, count=4, seed=3)[1] == actions  # same seed, same noise
    name = next(iter(obs))
    try:
        client.act({**obs, name: obs[name][:-1]}, 5.0, 20.0, count=4)
        raise AssertionError("a short stream was accepted")
    except CallError as e:
        assert e.code == grpc.StatusCode.INVALID_ARGUMENT and f"observation.{name}" in str(e), e
    try:
        client.act(obs, 5.0, float("nan"), count=4)
        raise AssertionError("a NaN rate was accepted")
    except CallError as e:
        assert "control_rate_hz" in str(e), e

    queue = ActionQueue(client, fs=20.0)
    start = time.monotonic()
    queue.start(obs, 0.0, seed=1)
    held = 0
    for k in range(40):  # 2 s at 20 Hz, paced at wall-clock time
        now = k / 20.0
        time.sleep(max(0.0, start + now - time.monotonic()))
        step = queue.next(obs, now)
        held += step.held
        assert len(step.action) == 7
    assert held == 0, f"{held} steps held"


if __name__ == "__main__":
    main()
