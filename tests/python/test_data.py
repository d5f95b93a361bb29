"""trajcat.load_dataset: what the CLI reads, as numpy views; errors as trajcat.Error."""
import gc

import numpy as np
import pytest

import trajcat
from conftest import run


def test_loaded_dataset_equals_convert_output(g1, work):
    out = str(work / "g1-0-2.hdf5")
    run("convert", g1, out, "--episodes", "0-2")
    a = trajcat.load_dataset(g1, episodes="0-2")
    b = trajcat.load_dataset(out)
    assert len(a) == len(b) == 3
    for ea, eb in zip(a, b):
        assert ea.fs == eb.fs == 30.0
        np.testing.assert_array_equal(ea.actions, eb.actions)
        assert ea.actions.dtype == np.float32 and ea.actions.shape == (ea.num_frames, 26)
        assert set(ea.observations) == set(eb.observations)
        for name in ea.observations:
            np.testing.assert_array_equal(ea.observations[name], eb.observations[name])


def test_actions_are_views_that_keep_their_dataset_alive(g1):
    ds = trajcat.load_dataset(g1, episodes="0")
    actions = ds[0].actions
    first = actions[0].copy()
    assert not actions.flags["OWNDATA"]  # a view of the C++ episode, no copy
    del ds
    gc.collect()
    np.testing.assert_array_equal(actions[0], first)  # still valid: the view holds the data


def test_resample_and_kinds(g1):
    ds = trajcat.load_dataset(g1, episodes="0", action_kinds=["absolute"] * 26)
    e = ds[0]
    assert e.action_kinds == ["absolute"] * 26
    r = trajcat.resample(e, 60.0)
    assert r.fs == 60.0
    assert abs(r.duration_s - e.duration_s) < 0.05
    np.testing.assert_allclose(r.actions[0], e.actions[0], atol=1e-6)


def test_errors_are_trajcat_errors_with_the_message(g1, work):
    with pytest.raises(trajcat.Error, match="does not exist"):
        trajcat.load_dataset(str(work / "missing.hdf5"))
    assert issubclass(trajcat.Error, ValueError)
    with pytest.raises(trajcat.Error, match="action_kinds: 2 kinds for 26"):
        trajcat.load_dataset(g1, episodes="0", action_kinds=["absolute", "delta"])
    with pytest.raises(trajcat.Error):
        trajcat.load_dataset(g1, episodes="3-1")
    corrupt = work / "corrupt.hdf5"
    corrupt.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\xff" * 200)
    with pytest.raises(trajcat.Error):
        trajcat.load_dataset(str(corrupt))
    with pytest.raises(IndexError):
        trajcat.load_dataset(g1, episodes="0")[5]


def test_normalizer_round_trip_and_no_clipping(g1, tmp_path):
    ds = trajcat.load_dataset(g1, episodes="0-4", observations=False)
    n = trajcat.Normalizer.fit(ds)
    a = ds[0].actions
    z = n.normalize(a)
    assert z.shape == a.shape and np.abs(z).max() > 0.5
    np.testing.assert_allclose(n.denormalize(z), a, atol=1e-4)
    far = a[:1] * 10  # beyond the fitted range: passes through, not clipped
    np.testing.assert_allclose(n.denormalize(n.normalize(far)), far, rtol=1e-4, atol=1e-3)
    path = str(tmp_path / "norm.json")
    n.save(path)
    np.testing.assert_allclose(trajcat.Normalizer.load(path).normalize(a), z, atol=1e-6)
    with pytest.raises(trajcat.Error, match="columns"):
        n.normalize(np.zeros((3, 5), dtype=np.float32))
    with pytest.raises(trajcat.Error, match="numeric"):
        n.normalize("not an array")


def test_camera_images_are_uint8_views(work):
    out = str(work / "lift-cameras.hdf5")
    run("sim", "collect", "--task", "lift", "--fs", "10", "--episodes", "1",
        "--cameras", "agentview,eye_in_hand", "--image-size", "24", "--out", out)
    ds = trajcat.load_dataset(out)
    images = ds[0].images
    assert set(images) == {"agentview_image", "eye_in_hand_image"}
    frames = images["agentview_image"]
    assert frames.dtype == np.uint8 and frames.shape == (ds[0].num_frames, 24, 24, 3)
    assert not frames.flags["OWNDATA"]
    assert 5 < frames.mean() < 250  # a rendered scene, neither black nor white
    assert "agentview_image" not in ds[0].observations
