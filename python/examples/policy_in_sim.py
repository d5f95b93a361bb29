#!/usr/bin/env python3
"""Run a trained policy in the simulator from Python, Gymnasium-style, with receding horizon:
predict a 1 s chunk, execute its first half, predict again.

    build/trajcat sim collect --task lift --fs 16.7 --episodes 50 --out lift.hdf5
    build/trajcat train-policy --data lift.hdf5 --repr raw --preset small --steps 2500 --out lift-raw.ckpt
    PYTHONPATH=build/python /usr/bin/python3 python/examples/policy_in_sim.py --policy lift-raw.ckpt
"""
import argparse

import trajcat


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--policy", default="lift-raw.ckpt")
    p.add_argument("--task", default="lift")
    p.add_argument("--fs", type=float, default=16.7)
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--seed", type=int, default=10000)
    a = p.parse_args()

    policy = trajcat.Policy.load(a.policy)
    env = trajcat.sim.make(a.task, fs=a.fs)
    execute = max(1, policy.steps_for(a.fs) // 2)
    successes = 0
    for i in range(a.episodes):
        obs, info = env.reset(seed=a.seed + i)
        policy.reseed(a.seed + i)
        done = False
        while not done:
            for action in policy.act(obs, a.fs)[:execute]:
                obs, reward, terminated, truncated, info = env.step(action)
                done = terminated or truncated
                if done:
                    break
        successes += int(terminated)
        print(f"episode {i}: {'success' if terminated else 'failure'} after {info['time_s']:.2f} s")
    print(f"{successes}/{a.episodes} successes")
    frame = env.render(width=320, height=240)
    print(f"last frame {frame.shape}")


if __name__ == "__main__":
    main()
