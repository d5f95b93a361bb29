"""trajcat.train_tokenizer: the CLI's training with a progress callback, stopping and resume,
and Ctrl-C leaving a valid checkpoint."""
import json
import signal

import pytest

import trajcat


def test_progress_stop_and_resume(g1, tmp_path):
    out = str(tmp_path / "cat.ckpt")
    seen = []

    def progress(step, record):
        seen.append((step, record["loss"]))
        return step < 6  # stop after step 6

    r = trajcat.train_tokenizer([g1], out, progress=progress, episodes="0-3", preset="tiny",
                                steps=12, batch=8, threads=1)
    assert r["step"] == 6 and [s for s, _ in seen] == [1, 2, 3, 4, 5, 6]
    assert trajcat.CatTokenizer.load(out).num_latents == 4  # written at the stop, verified
    r = trajcat.train_tokenizer([g1], out, episodes="0-3", preset="tiny", steps=12, batch=8,
                                threads=1, resume=True)
    assert r["step"] == 12
    lines = [json.loads(l) for l in open(r["metrics_path"])]
    assert [l["step"] for l in lines] == list(range(1, 13))


def test_ctrl_c_stops_cleanly(g1, tmp_path):
    out = str(tmp_path / "cat.ckpt")

    def progress(step, record):
        if step == 3:
            signal.raise_signal(signal.SIGINT)  # as if the user pressed Ctrl-C

    # Python keeps SIGINT ignored when it starts with it ignored (a background job of a
    # non-interactive shell, as CI may start it): give it the interactive handler here.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            trajcat.train_tokenizer([g1], out, progress=progress, episodes="0-3", preset="tiny",
                                    steps=50, batch=8, threads=1)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert trajcat.CatTokenizer.load(out).num_latents == 4  # the checkpoint is valid


def test_bad_options_are_refused(g1, tmp_path):
    with pytest.raises(trajcat.Error, match="unknown option 'stepz'"):
        trajcat.train_tokenizer([g1], str(tmp_path / "x.ckpt"), stepz=3)
    with pytest.raises(trajcat.Error):
        trajcat.train_tokenizer([g1], str(tmp_path / "x.ckpt"), steps=0)
    with pytest.raises(trajcat.Error, match="--balance 'tasks'"):
        trajcat.train_tokenizer([g1], str(tmp_path / "x.ckpt"), balance="tasks", steps=2)


def test_balance_and_delta_units_reach_the_checkpoint(g1, tmp_path):
    out = str(tmp_path / "cat.ckpt")
    trajcat.train_tokenizer([g1, g1], out, episodes="0-3", preset="tiny", steps=2, batch=8,
                            threads=1, balance="files", delta_units="step")
    with pytest.raises(trajcat.Error, match="balance"):  # another run: resume is refused
        trajcat.train_tokenizer([g1, g1], out, episodes="0-3", preset="tiny", steps=4, batch=8,
                                threads=1, delta_units="step", resume=True)
