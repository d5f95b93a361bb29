"""The examples of docs/python.md run (with small budgets here)."""
import os
import subprocess
import sys

import pytest

from conftest import ROOT

EXAMPLES = os.path.join(ROOT, "python", "examples")


def run_example(name, *args):
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "build", "python"))
    r = subprocess.run([sys.executable, os.path.join(EXAMPLES, name), *args], env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_policy_in_sim(policy):
    out = run_example("policy_in_sim.py", "--policy", policy, "--fs", "10", "--episodes", "2")
    assert "/2 successes" in out and "last frame (240, 320, 3)" in out


def test_cat_in_a_torch_loop(g1, tmp_path):
    pytest.importorskip("torch")
    out = run_example("cat_in_a_torch_loop.py", "--data", g1, "--out", str(tmp_path / "c.ckpt"),
                      "--steps", "5", "--loop-steps", "50")
    assert "decoded at 50 Hz: (4, 50, 26)" in out and "policy step 50" in out
