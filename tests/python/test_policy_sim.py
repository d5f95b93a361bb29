"""trajcat.sim with the Gymnasium conventions, and trajcat.Policy acting in it."""
import numpy as np
import pytest

import trajcat


def test_gym_style_loop():
    env = trajcat.sim.make("lift", fs=20.0, seed=5)
    obs, info = env.reset()
    assert info["seed"] == 5 and obs["eef_pos"].shape == (3,)
    again, _ = env.reset(seed=5)
    np.testing.assert_array_equal(again["cube_pos"], obs["cube_pos"])  # same seed, same scene
    steps = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_dim))
        steps += 1
        if terminated or truncated:
            break
    assert truncated and not terminated and reward == 0.0
    assert info["step"] == steps and info["time_limit"]
    frame = env.render(width=96, height=64)
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8 and frame.max() > 0


def test_bad_actions_and_tasks_are_refused():
    env = trajcat.sim.make("lift", fs=20.0)
    with pytest.raises(trajcat.Error, match="before reset"):
        env.step(np.zeros(7))
    env.reset(seed=0)
    with pytest.raises(trajcat.Error, match=r"action\[2\]"):
        env.step(np.array([0, 0, np.nan, 0, 0, 0, 0]))
    with pytest.raises(trajcat.Error, match="7 numbers"):
        env.step(np.zeros(3))
    with pytest.raises(trajcat.Error):
        trajcat.sim.make("no-such-task")
    with pytest.raises(trajcat.Error):
        trajcat.sim.make("lift", fs=0.0)


def test_policy_acts_in_the_simulator(policy):
    p = trajcat.Policy.load(policy, seed=1)
    assert p.representation == "raw" and p.action_dim == 7 and p.window_s == 1.0
    env = trajcat.sim.make("lift", fs=10.0)
    obs, _ = env.reset(seed=2)
    chunk = p.act(obs, 10.0)
    assert chunk.shape == (10, 7) and np.isfinite(chunk).all()
    p.reseed(4)
    a = p.act(obs, 10.0)
    p.reseed(4)
    np.testing.assert_allclose(p.act_at(obs, 10.0, [0.0, 0.5]), a[[0, 5]], atol=1e-5)
    for action in chunk[:5]:
        obs, *_ = env.step(action)
    bad = dict(obs)
    bad["eef_pos"] = np.array([0.0, np.nan, 0.0])
    with pytest.raises(trajcat.Error, match="eef_pos"):
        p.act(bad, 10.0)
    with pytest.raises(trajcat.Error):
        p.act({k: v for k, v in obs.items() if k != "eef_pos"}, 10.0)
    assert p.constrained_decoding is False
    with pytest.raises(trajcat.Error, match="constrained decoding applies to fast and vq"):
        p.constrained_decoding = True
