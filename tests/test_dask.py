"""Searches, runs and the ladder on a Dask ``LocalCluster`` give the same bytes as in one process."""

import numpy as np
import pandas as pd
import pytest
from run_comparison import assert_same_runs, search_starts

from pistam.algorithm.datasets import config_dataset
from pistam.algorithm.loop import SearchTask, fit_models, search_all
from pistam.algorithm.searches import SEARCH_CHUNK
from pistam.cli import main
from pistam.config import Config
from pistam.parallel import engine


@pytest.fixture(scope="module")
def cluster():
    """One 2-worker LocalCluster for the module: every ``engine(2, "local")`` below reuses it."""
    with engine(2, "local") as pool:
        assert pool.backend == "dask" and pool.workers == 2
        assert sum(pool.client.ncores().values()) == 2
        yield pool


def test_search_all_on_a_local_cluster_equals_one_process(cluster):
    config = Config.quick()
    policy, theta = fit_models(config_dataset(config), config, 0)
    task = SearchTask(config, "pistam", theta, policy, 1, True)
    starts = search_starts(config, 2 * SEARCH_CHUNK + 3)  # three chunks
    one, dask = search_all(task, starts, 1), search_all(task, starts, 2, "local")
    assert len(one) == len(dask) == len(starts)
    for a, b in zip(one, dask, strict=True):
        assert np.array_equal(a.states, b.states) and np.array_equal(a.actions, b.actions)
        assert np.array_equal(a.values, b.values) and a.expanded_random == b.expanded_random
        assert a.rollout_steps == b.rollout_steps and len(a.trace) == len(b.trace)


def _run(tmp_path, name, *options):
    out = tmp_path / name
    argv = ["reproduce", "--quick", "--no-figures", "--no-progress", "--no-ladder", "--out", str(out),
            "--recordings", str(tmp_path / f"rec-{name}"), *options]  # fmt: skip
    assert main(argv) == 0
    ladder = ["evaluate", "--run", str(out), "--references", "random,stand_still,scripted", *options]
    assert main(ladder) == 0
    return out


def test_a_run_and_its_ladder_on_a_local_cluster_equal_the_run_in_one_process(cluster, tmp_path, monkeypatch):
    monkeypatch.setattr(
        "pistam.algorithm.searches.SEARCH_CHUNK", 1
    )  # one search per task: the quick run's 3 go to the cluster
    a, b = _run(tmp_path, "one", "--workers", "1"), _run(tmp_path, "dask", "--dask", "local", "--workers", "2")
    assert len(pd.read_parquet(a / "searches.parquet")) == 2 * 2 * 3  # 2 algorithms × 2 iterations × T = 3
    assert len(pd.read_parquet(a / "ladder.parquet")) == 3 + 2 * 3  # 3 references, 2 algorithms × 3 π_i
    assert_same_runs(
        a,
        b,
        (tmp_path / "rec-one", tmp_path / "rec-dask"),
        tables=("trials", "searches", "iterations", "ladder"),
        same_bytes=("dataset.parquet", "theta.npz", "policy.npz", "policy.skops", "trials.parquet", "ladder.parquet"),
        n_files=2 * 3 * 4 + 2,  # 2 algorithms × 3 iterations × dataset, θ, π, trial rows; trials, ladder
    )
