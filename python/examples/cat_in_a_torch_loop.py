#!/usr/bin/env python3
"""Train a CAT tokenizer on a LeRobot dataset from Python, then use it inside a plain PyTorch
training loop: a small network learns to predict the CAT latents of the next second of
actions from the current robot state, and its predictions are decoded back to actions at
another control rate.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/cat_in_a_torch_loop.py \
        --data ../shared/data/lerobot-g1-pick-bottle --out g1-cat.ckpt --steps 300
"""
import argparse

import numpy as np
import torch

import trajcat


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--data", default="../shared/data/lerobot-g1-pick-bottle")
    p.add_argument("--out", default="g1-cat.ckpt")
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--loop-steps", type=int, default=200)
    a = p.parse_args()

    # 1. The tokenizer, trained as `trajcat train-tokenizer` would (progress every 100 steps).
    def progress(step, record):
        if step % 100 == 0:
            print(f"tokenizer step {step}: reconstruction {record['rec']:.4f}")

    trajcat.train_tokenizer([a.data], a.out, episodes="0-89", val_episodes="90-99",
                            steps=a.steps, batch=32, progress=progress)
    cat = trajcat.CatTokenizer.load(a.out)

    # 2. Training pairs: the robot state at the start of each 1 s window → that window's actions.
    ds = trajcat.load_dataset(a.data, episodes="0-89")
    states, chunks = [], []
    for e in ds:
        n = cat.steps_for(e.fs)
        state = e.observations["observation.state"]
        for start in range(0, e.num_frames - n, n // 2):
            states.append(state[start])
            chunks.append(e.actions[start:start + n])
    states = torch.from_numpy(np.stack(states))
    chunks = torch.from_numpy(np.stack(chunks))
    targets = cat.encode(chunks, 30.0)                 # torch in, torch out: [W, K, D_z]
    print(f"{len(states)} windows; latents {tuple(targets.shape)}")

    # 3. A plain PyTorch loop on the latents.
    net = torch.nn.Sequential(torch.nn.Linear(states.shape[1], 256), torch.nn.GELU(),
                              torch.nn.Linear(256, targets[0].numel()))
    opt = torch.optim.AdamW(net.parameters(), lr=1e-3)
    mean, std = states.mean(0), states.std(0) + 1e-6
    for step in range(a.loop_steps):
        i = torch.randint(0, len(states), (64,))
        loss = ((net((states[i] - mean) / std) - targets[i].flatten(1)) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        if (step + 1) % 50 == 0:
            print(f"policy step {step + 1}: latent loss {loss.item():.4f}")

    # 4. Predicted latents → actions at 50 Hz (the data is 30 Hz): CAT decodes at any rate.
    with torch.no_grad():
        z = net((states[:4] - mean) / std).reshape(4, cat.num_latents, cat.latent_dim)
    actions = cat.decode(z, 50.0, 50)
    print(f"decoded at 50 Hz: {tuple(actions.shape)}")


if __name__ == "__main__":
    main()
