"""Shared by the tests that run the same quick ``reproduce`` two ways (workers, backends): equal outputs."""

import hashlib
import subprocess
import sys

import numpy as np
import pandas as pd

from pistam.algorithm.loop import WALL_CLOCK_COLUMNS, walk_starts
from pistam.env import FEATURE_NAMES
from pistam.models.policy import load


def search_starts(config, n):
    """``(t, snapshot)`` states of a random walk for ``search_all``."""
    return walk_starts(config.make_env(), n, seed=3)


def assert_same_policy(a, b):
    """The ``.skops`` policies ``a`` and ``b`` give the same probabilities at every state of their iteration's
    dataset (skops names its arrays by object id, so two dumps of one model differ in bytes)."""
    x = pd.read_parquet(a.parent / "dataset.parquet").loc[:, list(FEATURE_NAMES)].to_numpy()
    assert np.array_equal(load(a).predict_proba(x), load(b).predict_proba(x)), a


def assert_same_runs(a, b, recordings, *, tables, same_bytes, n_files):
    """Run folders ``a`` and ``b`` agree: the ``tables`` but their wall-clock columns, the ``same_bytes`` files
    byte for byte (``n_files`` of them; a ``policy.skops`` by ``assert_same_policy``), and each algorithm's
    recording in the two ``recordings`` folders (``rerun rrd compare``)."""
    for name in tables:
        x, y = pd.read_parquet(a / f"{name}.parquet"), pd.read_parquet(b / f"{name}.parquet")
        pd.testing.assert_frame_equal(x.drop(columns=list(WALL_CLOCK_COLUMNS), errors="ignore"),
                                      y.drop(columns=list(WALL_CLOCK_COLUMNS), errors="ignore"))  # fmt: skip
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.name in same_bytes)
    assert len(files) == n_files
    for f in files:
        if f.suffix == ".skops":
            assert_same_policy(a / f, b / f)
            continue
        assert hashlib.sha256((a / f).read_bytes()).digest() == hashlib.sha256((b / f).read_bytes()).digest(), f
    for algorithm in ("pistam", "baseline"):
        done = subprocess.run(
            [sys.executable, "-m", "rerun", "rrd", "compare", str(recordings[0] / f"{algorithm}.rrd"),
             str(recordings[1] / f"{algorithm}.rrd")], capture_output=True, text=True,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr[-2000:]
