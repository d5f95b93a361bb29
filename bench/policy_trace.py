"""Closed-loop trace of a policy in a simulated task: after every executed half chunk, the
offset from the end effector to the object and the gripper opening, to see where and how an
episode fails (a grasp closed beside the cube, an offset never corrected).

    /usr/bin/python3 bench/policy_trace.py POLICY.ckpt TASK FS SEED[,SEED...] [--predictions P]
        [--object NAME]

Prints one CSV line per prediction: seed, prediction, the object − end-effector offset (m, the
observation NAME − `eef_pos`; NAME defaults to `cube_pos`, stack's carried cube is
`cube_a_pos`), the gripper opening (m), the first predicted action, and the largest gripper
command of the executed part (controller.h: −1 fully open, +1 closed). An
undecodable token stream is printed as such and the last action is held, as `trajcat eval`
does. Needs the Python module (build/python) and numpy (Debian python3-numpy)."""
import argparse, os, sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..', 'build', 'python'))
import trajcat  # noqa: E402


def trace(policy, env, fs, seed, predictions, obj):
    obs, _ = env.reset(seed=seed)
    execute = max(1, policy.steps_for(fs) // 2)
    held = None
    for k in range(predictions):
        try:
            chunk = policy.act(obs, fs)
            note = ''
        except Exception:  # undecodable: hold the last action (deltas 0), as eval does
            chunk = np.repeat(held, execute, axis=0) if held is not None else None
            note = 'undecodable'
            if chunk is None:
                break
        done = False
        for i in range(execute):
            obs, _, terminated, truncated, _ = env.step(chunk[i])
            done = terminated or truncated
            if done:
                break
        held = chunk[-1:].copy()
        held[:, :-1] = 0
        offset = obs[obj] - obs['eef_pos']
        print(','.join([str(seed), str(k)] + [f'{x:.3f}' for x in offset] +
                       [f"{obs['gripper_opening'][0]:.3f}"] + [f'{x:.2f}' for x in chunk[0]] +
                       [f'{chunk[:execute, -1].max():.2f}', note]))
        if done:
            break


def main():
    p = argparse.ArgumentParser()
    p.add_argument('policy')
    p.add_argument('task')
    p.add_argument('fs', type=float)
    p.add_argument('seeds')
    p.add_argument('--predictions', type=int, default=12)
    p.add_argument('--object', default='cube_pos')
    a = p.parse_args()
    policy = trajcat.Policy.load(a.policy, seed=0)
    env = trajcat.sim.make(a.task, fs=a.fs)
    print('seed,prediction,dx,dy,dz,gripper_opening,' +
          ','.join(f'a0_{i}' for i in range(7)) + ',max_gripper,note')
    for seed in (int(s) for s in a.seeds.split(',')):
        trace(policy, env, a.fs, seed, a.predictions, a.object)


if __name__ == '__main__':
    main()
