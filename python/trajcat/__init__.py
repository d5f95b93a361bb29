"""trajcat from Python: datasets, codecs, the CAT tokenizer, policies and the simulator over
the C++ library (the module trajcat._core), and the policy-server client (trajcat.serve).

    import trajcat
    ds = trajcat.load_dataset("../shared/data/lerobot-g1-pick-bottle", episodes="0-9")
    cat = trajcat.CatTokenizer.load("cat.ckpt")
    z = cat.encode(ds[0].actions[:30], fs=30.0)        # [K, D_z]
    a60 = cat.decode(z, fs=60.0, n=60)                 # the same second at 60 Hz

The package is importable from the build tree: put build/python on sys.path (docs/python.md).
Errors of the library are trajcat.Error (a ValueError) with the library's message.
"""
try:
    from trajcat._core import (CatTokenizer, Dataset, Episode, Error, Normalizer, Policy,
                               codecs, load_dataset, resample, sim, train_tokenizer)
except ImportError as _missing:  # built without pybind11: trajcat.serve still works
    _why = _missing

    def __getattr__(name):
        raise ImportError(f"trajcat.{name} needs the compiled module trajcat._core "
                          f"(build with pybind11-dev installed): {_why}")
else:
    __all__ = ["CatTokenizer", "Dataset", "Episode", "Error", "Normalizer", "Policy", "codecs",
               "load_dataset", "resample", "sim", "train_tokenizer"]
