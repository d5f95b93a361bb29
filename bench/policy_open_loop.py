"""Open-loop check of a policy on its demonstrations: does it predict the demonstrated chunk
from the demonstrated state? Separates "the head did not learn" from "what it learned does
not survive closed loop" (a representation whose error integrates into position, a
distribution shift).

    /usr/bin/python3 bench/policy_open_loop.py POLICY.ckpt DEMOS.hdf5 FS [--execute E]
        [--constrained-decoding] [--json OUT]

For every 4th episode and a few start steps t (every 3 E steps until the demonstration
ends), the policy acts on the recorded observation at t (a fast / vq policy greedily, or
with --constrained-decoding only well-formed streams); its first E actions are compared
with the recorded actions t .. t + E - 1 (E defaults to half a 1 s chunk, what closed-loop
evaluation executes). Reports the MSE of those actions, the recorded actions' mean square,
and per arm dimension the correlation between predicted and recorded displacement (the sum
of the E delta actions) and the RMS of its error, in action units. Needs the Python module
(build/python, scripts/setup.sh builds it) and numpy (Debian python3-numpy)."""
import argparse, json, os, sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..', 'build', 'python'))
import trajcat  # noqa: E402
from json_report import write_json  # noqa: E402


def samples(policy, dataset, fs, execute):
    predicted, recorded, undecodable = [], [], 0
    for e in range(0, len(dataset), 4):
        episode = dataset[e]
        for t in range(0, len(episode.actions) - execute + 1, 3 * execute):
            obs = {k: v[t] for k, v in episode.observations.items()}
            try:
                chunk = policy.act(obs, fs)
            except Exception:  # an undecodable token stream: counted, not compared
                undecodable += 1
                continue
            predicted.append(chunk[:execute])
            recorded.append(episode.actions[t:t + execute])
    return np.array(predicted), np.array(recorded), undecodable


def main():
    p = argparse.ArgumentParser()
    p.add_argument('policy')
    p.add_argument('demos')
    p.add_argument('fs', type=float)
    p.add_argument('--execute', type=int, default=0)
    p.add_argument('--constrained-decoding', action='store_true')
    p.add_argument('--json')
    a = p.parse_args()
    policy = trajcat.Policy.load(a.policy, seed=0)
    if a.constrained_decoding:
        policy.constrained_decoding = True
    dataset = trajcat.load_dataset(a.demos)
    execute = a.execute or max(1, policy.steps_for(a.fs) // 2)
    pred, rec, undecodable = samples(policy, dataset, a.fs, execute)
    report = {'policy': a.policy, 'demos': a.demos, 'fs': a.fs, 'execute': execute,
              'constrained_decoding': a.constrained_decoding,
              'samples': int(len(pred)), 'undecodable': undecodable,
              'action_mse': float(np.mean((pred - rec) ** 2)),
              'recorded_mean_square': float(np.mean(rec ** 2)), 'displacement': []}
    for d in range(min(3, rec.shape[2])):
        p_sum, r_sum = pred[:, :, d].sum(1), rec[:, :, d].sum(1)
        report['displacement'].append({
            'dim': d, 'correlation': float(np.corrcoef(p_sum, r_sum)[0, 1]),
            'error_rms': float(np.sqrt(np.mean((p_sum - r_sum) ** 2))),
            'recorded_rms': float(np.sqrt(np.mean(r_sum ** 2)))})
    print(json.dumps(report, indent=1))
    if a.json:
        write_json(a.json, report)


if __name__ == '__main__':
    main()
