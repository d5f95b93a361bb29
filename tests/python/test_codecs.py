"""trajcat.codecs: every registered codec fits, encodes, decodes, saves and loads."""
import numpy as np
import pytest

import trajcat

FIT = {"vq": dict(steps=20, batch=8), "cat": dict(steps=10, batch=8)}
OPTIONS = {"cat": dict(preset="tiny")}


@pytest.fixture(scope="module")
def dataset(g1):
    return trajcat.load_dataset(g1, episodes="0-3", observations=False)


@pytest.mark.parametrize("name", trajcat.codecs.names())
def test_every_codec_round_trips(name, dataset, tmp_path):
    codec = trajcat.codecs.create(name, **OPTIONS.get(name, {}))
    assert codec.name == name and not codec.fitted
    codec.fit(dataset, **FIT.get(name, {}))
    assert codec.fitted
    chunk = dataset[0].actions[:30]
    code = codec.encode(chunk, 30.0)
    back = codec.decode(code, fs=30.0, n=30)
    assert back.shape == (30, 26) and back.dtype == np.float32
    assert np.isfinite(back).all()
    path = str(tmp_path / f"{name}.codec")
    codec.save(path)
    again = trajcat.codecs.load(path)
    assert again.name == name
    np.testing.assert_allclose(again.decode(code, fs=30.0, n=30), back, atol=1e-6)
    np.testing.assert_array_equal(again.encode(chunk, 30.0), code)


def test_dct_reconstructs_smooth_motion(dataset):
    codec = trajcat.codecs.create("dct", coefficients=8)
    codec.fit(dataset)
    chunk = dataset[1].actions[:30]
    back = codec.decode(codec.encode(chunk, 30.0), fs=30.0, n=30)
    assert np.abs(back - chunk).max() < 0.5 * np.abs(chunk).max() + 1e-3


def test_bad_input_is_refused(dataset):
    codec = trajcat.codecs.create("dct", coefficients=4)
    codec.fit(dataset)
    with pytest.raises(trajcat.Error, match="2-D"):
        codec.encode(np.zeros(26, dtype=np.float32), 30.0)
    nan = np.zeros((30, 26), dtype=np.float32)
    nan[3, 4] = np.nan
    with pytest.raises(trajcat.Error, match="row 3 column 4"):
        codec.encode(nan, 30.0)
    with pytest.raises(trajcat.Error):
        codec.encode(np.zeros((30, 5), dtype=np.float32), 30.0)  # another action dimension
    with pytest.raises(trajcat.Error):
        trajcat.codecs.create("nope")
    with pytest.raises(trajcat.Error):
        trajcat.codecs.create("dct", no_such_option=1)
    # A non-contiguous float64 array is converted, not misread.
    wide = np.asfortranarray(dataset[0].actions[:30].astype(np.float64))
    np.testing.assert_allclose(codec.encode(wide, 30.0), codec.encode(dataset[0].actions[:30], 30.0),
                               atol=1e-6)


def test_benchmark_figure_equals_bench_codecs(g1, tmp_path):
    """The DCT's held-out NMSE computed in Python (docs/codecs.md, "Benchmark") is the figure
    `trajcat bench-codecs` reports for the same split."""
    import csv

    from conftest import run
    out = tmp_path / "bench"
    run("bench-codecs", "--data", g1, "--train-episodes", "0-9", "--test-episodes", "10-12",
        "--fs", "30", "--codecs", "dct", "--out", str(out))
    rows = {r["knob"]: r for r in csv.DictReader(open(out / "results.csv"))}
    cli = float(rows["coefficients=4"]["nmse"])
    train = trajcat.load_dataset(g1, episodes="0-9", observations=False)
    test = trajcat.load_dataset(g1, episodes="10-12", observations=False)
    scale = trajcat.Normalizer.fit(train)  # the benchmark's own units
    codec = trajcat.codecs.create("dct", coefficients=4)
    codec.fit(train)
    n, errors = 30, []
    for e in test:
        for start in range(0, e.num_frames - n + 1, n // 2):  # full windows at stride N/2
            x = e.actions[start:start + n]
            x_hat = codec.decode(codec.encode(x, 30.0), fs=30.0, n=n)
            errors.append((scale.normalize(x_hat) - scale.normalize(x)) ** 2)
    assert len(errors) == int(rows["coefficients=4"]["chunks"])
    assert abs(np.mean(np.concatenate(errors)) - cli) < 1e-6 * cli
