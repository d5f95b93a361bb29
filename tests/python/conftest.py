"""Fixtures of the Python tests (run by scripts/test.sh after ctest):

    PYTHONPATH=build/python /usr/bin/python3 -m pytest -q tests/python

The binary is build/trajcat unless TRAJCAT_BIN names another; ../shared/data is found beside
the checkout (or TRAJCAT_SHARED_DATA)."""
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
BIN = os.environ.get("TRAJCAT_BIN", os.path.join(ROOT, "build", "trajcat"))
SHARED = os.environ.get("TRAJCAT_SHARED_DATA", os.path.join(os.path.dirname(ROOT), "shared", "data"))
G1 = os.path.join(SHARED, "lerobot-g1-pick-bottle")


def run(*args):
    """Runs the CLI; fails the test with its output when it fails."""
    r = subprocess.run([BIN, *args], capture_output=True, text=True)
    assert r.returncode == 0, f"trajcat {' '.join(args)}: {r.stdout}{r.stderr}"
    return r


@pytest.fixture(scope="session")
def g1():
    if not os.path.isdir(G1):
        pytest.skip("../shared/data is absent")
    return G1


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("trajcat")


@pytest.fixture(scope="session")
def tokenizer(g1, work):
    """A tiny CAT tokenizer on G1 episodes 0-4 (20 steps: shapes and equality, not quality)."""
    path = str(work / "cat.ckpt")
    run("train-tokenizer", "--data", g1, "--episodes", "0-4", "--preset", "tiny", "--steps", "20",
        "--batch", "8", "--threads", "1", "--quiet", "--out", path)
    return path


@pytest.fixture(scope="session")
def lift_demos(work):
    path = str(work / "lift.hdf5")
    run("sim", "collect", "--task", "lift", "--fs", "10", "--episodes", "3", "--out", path)
    return path


@pytest.fixture(scope="session")
def policy(lift_demos, work):
    """A tiny raw lift policy (20 steps)."""
    path = str(work / "raw.ckpt")
    run("train-policy", "--data", lift_demos, "--repr", "raw", "--preset", "tiny", "--steps", "20",
        "--threads", "1", "--quiet", "--out", path)
    return path
