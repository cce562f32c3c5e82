"""An iteration's searches on a process pool give the same bytes as in one process."""

import numpy as np
import pytest
from run_comparison import assert_same_runs, search_starts

from pistam.algorithm.datasets import config_dataset
from pistam.algorithm.loop import SearchTask, fit_models, search_all
from pistam.cli import main
from pistam.config import Config
from pistam.env import FEATURE_NAMES


@pytest.mark.parametrize("algorithm", ["pistam", "baseline"])
def test_search_all_is_the_same_for_one_and_two_workers(algorithm):
    config = Config.quick()
    policy, theta = fit_models(config_dataset(config), config, 0)
    task = SearchTask(config, algorithm, theta, policy, 1, True)
    starts = search_starts(config, 20)
    one, two = search_all(task, starts, 1), search_all(task, starts, 2)
    assert len(one) == len(two) == 20
    for a, b in zip(one, two, strict=True):
        assert np.array_equal(a.states, b.states) and np.array_equal(a.actions, b.actions)
        assert np.array_equal(a.values, b.values) and a.expanded_affordance == b.expanded_affordance
        assert a.rollout_steps == b.rollout_steps and len(a.trace) == len(b.trace)


def test_the_models_fitted_inside_a_two_worker_engine_are_the_ones_fitted_in_one_process(monkeypatch):
    """fit_mixtures spreads its classes over the open engine: the same θ and π, bit for bit, and the classes
    really do go to the pool (at least one task per class fitted by BIC)."""
    from pistam.models import mixture
    from pistam.parallel import Engine, engine

    config = Config.quick()
    d0 = config_dataset(config)
    policy, theta = fit_models(d0, config, 0)
    tasks = []
    real_map = Engine.map

    def counting_map(self, function, arguments):
        arguments = list(arguments)
        tasks.append((self.backend, function.__name__, len(arguments)))
        return real_map(self, function, arguments)

    monkeypatch.setattr(Engine, "map", counting_map)
    with engine(2):
        policy_2, theta_2 = fit_models(d0, config, 0)
    assert {(backend, name) for backend, name, _ in tasks} == {("loky", mixture._fit_by_bic.__name__)}
    assert sum(n for *_, n in tasks) >= int((theta.n_samples > 1).sum())
    for field in ("weights", "means", "precisions_cholesky", "n_components"):
        np.testing.assert_array_equal(getattr(theta_2, field), getattr(theta, field))
    x = d0.loc[:, list(FEATURE_NAMES)].to_numpy()
    np.testing.assert_array_equal(policy_2.predict_proba(x), policy.predict_proba(x))


def _run(tmp_path, name, workers):
    out = tmp_path / name
    assert main(["reproduce", "--quick", "--no-figures", "--no-progress", "--no-ladder", "--out", str(out),
                 "--recordings", str(tmp_path / f"rec-{name}"), "--workers", str(workers)]) == 0  # fmt: skip
    return out


def test_a_run_on_two_workers_equals_the_run_in_one_process(tmp_path):
    a, b = _run(tmp_path, "one", 1), _run(tmp_path, "two", 2)
    assert_same_runs(
        a,
        b,
        (tmp_path / "rec-one", tmp_path / "rec-two"),
        tables=("trials", "searches", "iterations"),
        same_bytes=("dataset.parquet", "theta.npz", "policy.npz", "policy.skops", "trials.parquet"),  # no wall clock
        n_files=2 * 3 * 4 + 1,  # 2 algorithms × 3 iterations × dataset, θ, π, trial rows; all trials
    )


# -- bad --workers and --dask: one clear error, nothing written ------------------------------------------------


def _free_port():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


BAD_ENGINE = [
    (["--workers", "0"], "--workers must be a number of processes ≥ 1, got 0"),
    (["--workers", "-2"], "--workers must be a number of processes ≥ 1, got -2"),
    (["--dask", "locals"], "--dask must be \"local\" or a Dask scheduler address tcp://HOST:PORT, got 'locals'"),
    (["--dask", "tcp://scheduler"], '--dask must be "local" or a Dask scheduler address'),
    (["--dask", "http://scheduler:8786"], '--dask must be "local" or a Dask scheduler address'),
    (["--dask", "tcp://scheduler:70000"], '--dask must be "local" or a Dask scheduler address'),
    (["--dask", "tcp://127.0.0.1:8786", "--workers", "2"], "--workers sizes this machine's pool or --dask local"),
]


@pytest.mark.parametrize("command", ["reproduce", "evaluate", "sweep"])
@pytest.mark.parametrize(("options", "message"), BAD_ENGINE, ids=[" ".join(o) for o, _ in BAD_ENGINE])
def test_a_bad_workers_or_dask_value_is_one_clear_error(command, options, message, tmp_path, capsys):
    out = tmp_path / "out"
    extra = ["--quick"] if command != "evaluate" else []
    assert main([command, *extra, "--out", str(out), *options]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"pistam: error: {message}") and err.count("\n") == 1, err
    assert not out.exists()


@pytest.mark.parametrize("command", ["reproduce", "sweep"])
def test_an_unreachable_scheduler_is_one_clear_error(command, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("pistam.parallel.CONNECT_TIMEOUT", 1.0)
    address = f"tcp://127.0.0.1:{_free_port()}"
    out = tmp_path / "out"
    assert main([command, "--quick", "--out", str(out), "--dask", address]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"pistam: error: cannot reach the Dask scheduler at {address}: "), err
    assert err.count("\n") == 1 and not out.exists()


def test_engine_checks_its_arguments_by_name():
    from pistam.parallel import check_dask, check_workers, engine

    assert check_workers(3) == 3 and check_workers(None) >= 1
    assert check_dask(None) is None and check_dask("local") == "local"
    assert check_dask("tcp://10.0.0.5:8786") == "tcp://10.0.0.5:8786"
    for bad in (0, True, 1.5, "2"):
        with pytest.raises(ValueError, match="workers must be a number of processes ≥ 1"):
            check_workers(bad)
    with pytest.raises(ValueError, match="dask must be"):
        check_dask("tcp://host:0")
    with engine(1) as one, engine(1) as again, engine(2) as two:
        assert one is again and one.backend == "sequential" and (two.backend, two.workers) == ("loky", 2)
        assert two.map(divmod, [(7, 2), (9, 4), (5, 5)]) == [(3, 1), (2, 1), (1, 0)]
