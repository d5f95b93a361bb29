"""trajcat.CatTokenizer equals the CLI's encode, decodes at any rate and times, batched."""
import json

import numpy as np
import pytest

import trajcat
from conftest import run


def test_encode_equals_the_cli(tokenizer, g1, work):
    out = str(work / "latents.json")
    run("encode", "--ckpt", tokenizer, "--data", g1, "--episodes", "0", "--out", out)
    chunks = json.load(open(out))["chunks"]
    cat = trajcat.CatTokenizer.load(tokenizer)
    e = trajcat.load_dataset(g1, episodes="0")[0]
    n = cat.steps_for(e.fs)
    for c in chunks[:3]:
        z = cat.encode(e.actions[c["start"]:c["start"] + n], e.fs)
        np.testing.assert_allclose(z, np.array(c["latents"], dtype=np.float32), atol=2e-5)


def test_decode_equals_the_cli(tokenizer, g1, work):
    latents = str(work / "latents-dec.json")
    csv = str(work / "decoded-60hz.csv")
    run("encode", "--ckpt", tokenizer, "--data", g1, "--episodes", "0", "--out", latents)
    run("decode", "--ckpt", tokenizer, "--latents", latents, "--fs", "60", "--out", csv)
    rows = np.loadtxt(csv, delimiter=",", skiprows=1, dtype=np.float64)
    chunks = json.load(open(latents))["chunks"]
    cat = trajcat.CatTokenizer.load(tokenizer)
    for i, c in enumerate(chunks[:3]):
        mine = cat.decode(np.array(c["latents"], dtype=np.float32), 60.0, 60)
        cli = rows[rows[:, 1] == c["start"]][:, 3:]
        np.testing.assert_allclose(mine, cli, atol=1e-5, rtol=1e-5)


def test_shapes_batches_and_any_rate(tokenizer, g1):
    cat = trajcat.CatTokenizer.load(tokenizer)
    e = trajcat.load_dataset(g1, episodes="0")[0]
    chunk = e.actions[:30]
    z = cat.encode(chunk, 30.0)
    assert z.shape == (cat.num_latents, cat.latent_dim) == (4, cat.latent_dim)
    batch = np.stack([e.actions[:30], e.actions[30:60]])
    zb = cat.encode(batch, 30.0)
    assert zb.shape == (2, 4, cat.latent_dim)
    np.testing.assert_allclose(zb[0], z, atol=1e-5)
    assert cat.decode(z, 60.0, 60).shape == (60, 26)
    assert cat.decode(zb, 30.0, 30).shape == (2, 30, 26)
    grid = cat.decode(z, 30.0, 30)
    at = cat.decode_at(z, np.arange(30) / 30.0, 30.0)
    np.testing.assert_allclose(at, grid, atol=1e-4)  # decode_at on the grid is decode


def test_bad_input_is_refused(tokenizer, work):
    cat = trajcat.CatTokenizer.load(tokenizer)
    with pytest.raises(trajcat.Error, match="NaN or Inf"):
        cat.encode(np.full((30, 26), np.nan, dtype=np.float32), 30.0)
    with pytest.raises(trajcat.Error):
        cat.encode(np.zeros((30, 5), dtype=np.float32), 30.0)
    with pytest.raises(trajcat.Error):
        cat.encode(np.zeros((30, 26), dtype=np.float32), -1.0)
    with pytest.raises(trajcat.Error, match="not finite"):
        cat.decode_at(np.zeros((4, cat.latent_dim), dtype=np.float32), [0.0, float("inf")], 30.0)
    broken = work / "broken.ckpt"
    data = bytearray(open(tokenizer, "rb").read())
    data[len(data) // 2] ^= 0xFF
    broken.write_bytes(bytes(data))
    with pytest.raises(trajcat.Error):
        trajcat.CatTokenizer.load(str(broken))


def test_torch_tensors_in_and_out(tokenizer, g1):
    torch = pytest.importorskip("torch")
    cat = trajcat.CatTokenizer.load(tokenizer)
    e = trajcat.load_dataset(g1, episodes="0")[0]
    batch = np.stack([e.actions[:30], e.actions[30:60]])
    z = cat.encode(torch.from_numpy(batch), 30.0)
    assert isinstance(z, torch.Tensor) and z.shape == (2, 4, cat.latent_dim)
    np.testing.assert_allclose(z.numpy(), cat.encode(batch, 30.0), atol=1e-6)
    a = cat.decode(z, 30.0, 30)
    assert isinstance(a, torch.Tensor) and a.dtype == torch.float32 and a.shape == (2, 30, 26)
    # A torch training loop: latents of a batch as targets, gradients stay on the torch side.
    head = torch.nn.Linear(26, cat.latent_dim)
    loss = ((head(torch.from_numpy(batch)).mean(1, keepdim=True) - z[:, :1]) ** 2).mean()
    loss.backward()
    assert head.weight.grad is not None
    with pytest.raises(trajcat.Error, match="NaN or Inf"):
        cat.encode(torch.full((30, 26), float("nan")), 30.0)


def test_refinement_lowers_the_reconstruction_error(tokenizer, g1):
    cat = trajcat.CatTokenizer.load(tokenizer)
    assert cat.refinement == {"steps": 0, "lr": 0.05}
    train = trajcat.load_dataset(g1, episodes="0-4")
    e = train[0]
    n = cat.steps_for(e.fs)
    batch = np.stack([e.actions[s:s + n] for s in (0, n, 2 * n)])
    # Refinement lowers the error in the tokenizer's normalized units (per dimension, the
    # training actions' q01..q99 mapped to [-1, 1]), not in raw joint units: weight alike.
    actions = np.concatenate([t.actions for t in train])
    half_range = (np.quantile(actions, 0.99, axis=0) - np.quantile(actions, 0.01, axis=0)) / 2

    def error(z):
        return float(np.mean(((cat.decode(z, e.fs, n) - batch) / half_range) ** 2))

    plain = cat.encode(batch, e.fs)
    cat.set_refinement(30, lr=0.05)
    assert cat.refinement == {"steps": 30, "lr": 0.05}
    refined = cat.encode(batch, e.fs)
    assert refined.shape == plain.shape
    # The 20-step tokenizer's encoder is a poor guess: 30 steps on the latents must help.
    assert error(refined) < 0.95 * error(plain)
    cat.set_refinement(0)
    np.testing.assert_allclose(cat.encode(batch, e.fs), plain, atol=1e-6)
    with pytest.raises(trajcat.Error):
        cat.set_refinement(-1)
    with pytest.raises(trajcat.Error):
        cat.set_refinement(10, lr=0.0)
    assert cat.refinement["steps"] == 0  # a refused setting leaves it unchanged


def test_codec_inference_options(tokenizer):
    codec = trajcat.codecs.load(tokenizer)
    codec.set_inference_options(refine_steps=5, refine_lr=0.02)
    assert codec.options["refine_steps"] == 5 and codec.options["refine_lr"] == 0.02
    with pytest.raises(trajcat.Error):
        codec.set_inference_options(num_latents=8)
    with pytest.raises(trajcat.Error):
        trajcat.codecs.create("dct", coefficients=4).set_inference_options(refine_steps=5)
