"""An iteration's searches on a process pool give the same bytes as in one process."""

import hashlib
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from pistam.cli import main
from pistam.config import Config
from pistam.datasets import config_dataset
from pistam.loop import WALL_CLOCK_COLUMNS, SearchTask, fit_models, search_all


def _starts(config, n):
    env = config.make_env()
    env.reset(seed=3)
    starts = []
    for t, action in enumerate(np.random.default_rng(0).integers(27, size=n), start=1):
        env.step(int(action))
        starts.append((t, env.get_state()))
    return starts


@pytest.mark.parametrize("algorithm", ["pistam", "baseline"])
def test_search_all_is_the_same_for_one_and_two_workers(algorithm):
    config = Config.quick()
    policy, theta = fit_models(config_dataset(config), config, 0)
    task = SearchTask(config, algorithm, theta, policy, 1, True)
    starts = _starts(config, 20)
    one, two = search_all(task, starts, 1), search_all(task, starts, 2)
    assert len(one) == len(two) == 20
    for a, b in zip(one, two, strict=True):
        assert np.array_equal(a.states, b.states) and np.array_equal(a.actions, b.actions)
        assert np.array_equal(a.values, b.values) and a.expanded_affordance == b.expanded_affordance
        assert a.rollout_steps == b.rollout_steps and len(a.trace) == len(b.trace)


def _run(tmp_path, name, workers):
    out = tmp_path / name
    assert main(["reproduce", "--quick", "--no-figures", "--no-progress", "--no-ladder", "--out", str(out),
                 "--recordings", str(tmp_path / f"rec-{name}"), "--workers", str(workers)]) == 0  # fmt: skip
    return out


def test_a_run_on_two_workers_equals_the_run_in_one_process(tmp_path):
    a, b = _run(tmp_path, "one", 1), _run(tmp_path, "two", 2)
    for name in ("trials", "searches", "iterations"):
        x, y = pd.read_parquet(a / f"{name}.parquet"), pd.read_parquet(b / f"{name}.parquet")
        pd.testing.assert_frame_equal(x.drop(columns=list(WALL_CLOCK_COLUMNS), errors="ignore"),
                                      y.drop(columns=list(WALL_CLOCK_COLUMNS), errors="ignore"))  # fmt: skip
    same_bytes = ("dataset.parquet", "theta.npz", "policy.npz", "trials.parquet")  # no wall-clock columns
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.name in same_bytes)
    assert len(files) == 2 * 3 * 4 + 1  # 2 algorithms × 3 iterations × dataset, θ, π, trial rows; all trials
    for f in files:
        assert hashlib.sha256((a / f).read_bytes()).digest() == hashlib.sha256((b / f).read_bytes()).digest(), f
    for algorithm in ("pistam", "baseline"):
        done = subprocess.run(
            [sys.executable, "-m", "rerun", "rrd", "compare", str(tmp_path / "rec-one" / f"{algorithm}.rrd"),
             str(tmp_path / "rec-two" / f"{algorithm}.rrd")], capture_output=True, text=True,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr[-2000:]
