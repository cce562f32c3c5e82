"""The reality-gap suite: the final π of each algorithm and the ladder's references under the world's perturbations.

Every controller (``pistam.evaluation.ladder``'s references, built by its ``_controller``, and the last saved π_i
of each algorithm of a run, greedily) runs the same ``trials`` trials, from Δ seeds ``config.trial_seed + k``,
under each condition:

- ``clean``: no perturbation (the ladder's trials, extended to ``trials``);
- every factor of ``pistam.env.perturbations.FACTORS`` alone, at its realistic and at its harsh level;
- ``all``: every chosen factor at its realistic level together.

A trial's perturbation draws come from its own seed (``PerturbedEnv``), so the table is the same for any number
of workers. UCT as the controller plans from the simulator's true state in the perturbed world (its dynamics,
partner and start): the sensing factors do not reach it, and it does not know of ``action_repeat``. With
``Config.latency_compensation = "odometry"`` every controller meets a world with latency through a
``pistam.env.odometry.Compensator`` (``compensated``); without latency it is the controller itself. With
``Config.sensor_filter`` "ball" or "all" every controller meets a world with sensor noise on the features it
filters through a ``pistam.env.estimator.Estimator``; without such noise it is the controller itself.

``reality_gap`` returns one row per trial: controller, algorithm, iteration, factor, level, value (the factor's
setting; NaN for clean and all), trial, seed, reward (mean reward per step, as in ``run_trial``), success, steps.
``summary`` reduces it to one row per controller and condition, with the interquartile mean of the rewards and
its 95 % bootstrap interval over the trials (``pistam.evaluation.statistics``).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from pistam.algorithm.evaluate import run_trial
from pistam.config import Config
from pistam.env.estimator import FILTERED, Estimator, sensor_variance
from pistam.env.odometry import Compensator, Odometry, measure_odometry
from pistam.env.perturbations import FACTORS, LEVEL_NAMES, LEVELS, Perturbation, PerturbedEnv
from pistam.evaluation.ladder import _controller, saved_policies
from pistam.evaluation.statistics import stratified_bootstrap_ci
from pistam.parallel import engine
from pistam.seeds import odometry_rng

REFERENCES = ("stand_still", "scripted", "uct")
"""The references the suite runs by default (the ladder's ``random`` and ``uct_theta`` are left out)."""
TRIALS = 20
"""Trials per controller and condition."""
BOOTSTRAP_SEED = 31
"""Seed of the summary's bootstrap intervals (the same table gives the same intervals)."""
COLUMNS = ("controller", "algorithm", "iteration", "factor", "level", "value", "trial", "seed", "reward", "success",
           "steps")  # fmt: skip
SUMMARY_COLUMNS = ("controller", "factor", "level", "value", "reward_mean", "reward_iqm", "reward_low",
                   "reward_high", "handovers", "trials")  # fmt: skip


def conditions(
    factors: tuple[str, ...] = FACTORS, levels: tuple[str, ...] = LEVEL_NAMES
) -> list[tuple[str, str, Perturbation]]:
    """(factor, level, perturbation) of the suite: clean, each factor alone at each level, all at realistic."""
    unknown = [f for f in factors if f not in FACTORS]
    if unknown:
        raise ValueError(f"unknown perturbation factors {unknown}; known: {', '.join(FACTORS)}")
    bad = [level for level in levels if level not in LEVEL_NAMES]
    if bad:
        raise ValueError(f"unknown levels {bad}; choose from {LEVEL_NAMES}")
    found = [("clean", "clean", Perturbation())]
    found += [(f, level, Perturbation.at(level, (f,))) for f in factors for level in levels]
    if factors:
        found.append(("all", "realistic", Perturbation.at("realistic", tuple(factors))))
    return found


_ODOMETRY: dict[tuple[int, float, float, int], Odometry] = {}
"""``measure_odometry`` per world (``Config.world``), measured once per process and read-only (as
``heatmaps.config_world_gains``' cache): every compensator and estimator of the process shares it."""


def _odometry(config: Config) -> Odometry:
    """The odometry of the config's world (``_ODOMETRY``): the latency compensation's table and the sensor
    filter's process model."""
    if config.world not in _ODOMETRY:
        env = config.make_env()
        try:
            odometry = measure_odometry(env, odometry_rng())
        finally:
            env.close()
        for table in odometry:
            table.setflags(write=False)
        _ODOMETRY[config.world] = odometry
    return _ODOMETRY[config.world]


def compensated(
    config: Config, perturbation: Perturbation, act: Callable[[np.ndarray], int]
) -> Callable[[np.ndarray], int]:
    """``act`` as it runs under ``perturbation``: wrapped in a ``Compensator`` when the config compensates
    latency (``Config.latency_compensation``) and the world has some, that in an ``Estimator`` when the config
    filters the sensors (``Config.sensor_filter``) and the world's noise reaches the filtered features; else ``act``
    itself."""
    if config.latency_compensation != "none" and perturbation.latency:
        act = Compensator(act, _odometry(config).deltas, int(perturbation.latency))
    noise = sensor_variance(perturbation, FILTERED.get(config.sensor_filter, ()))
    if noise.any():
        act = Estimator(act, _odometry(config), noise, int(perturbation.latency))
    return act


def perturbed_trials(config: Config, perturbation: Perturbation, act_for, trials: int, first_seed: int) -> list:
    """(reward, success, steps) of ``trials`` trials under one perturbation, trial k from Δ seed ``first_seed`` + k
    with the controller ``act_for(env, k)`` (``env`` the unwrapped ``HandoverEnv``), compensated for latency
    where the config says so (``compensated``)."""
    env = PerturbedEnv(config.make_env(), perturbation)
    try:
        rows = []
        for k in range(trials):
            act = compensated(config, perturbation, act_for(env.unwrapped, k))
            trial = run_trial(env, act, seed=first_seed + k, steps=config.trial_steps)
            rows.append((trial.mean_reward, trial.success, trial.steps_taken))
        return rows
    finally:
        env.close()


def condition_value(factor: str, perturbation: Perturbation) -> float:
    """A condition's setting of its factor (NaN for clean and all)."""
    return float(getattr(perturbation, factor)) if factor in FACTORS else float("nan")


def _trials(name: str, config: Config, perturbation: Perturbation, policy_path: Path | None, trials: int) -> list:
    """(reward, success, steps) of ``trials`` trials of one controller under one perturbation."""

    def act_for(env, k):
        return _controller(name, config, env, k, theta=None, policy_path=policy_path)

    return perturbed_trials(config, perturbation, act_for, trials, config.trial_seed)


def controllers(run_dir: str | Path | None, references: tuple[str, ...] = REFERENCES) -> list[tuple]:
    """(controller, algorithm, iteration, policy file) of the references and each algorithm's last π_i."""
    unknown = [r for r in references if r not in ("random", "stand_still", "scripted", "uct")]
    if unknown:
        raise ValueError(f"unknown references {unknown}; choose from random, stand_still, scripted, uct")
    jobs = [(name, "", -1, None) for name in references]
    last: dict[str, tuple[int, Path]] = {}
    for algorithm, iteration, path in saved_policies(run_dir) if run_dir is not None else []:
        last[algorithm] = (iteration, path)
    jobs += [(f"{a} π_{i}", a, i, path) for a, (i, path) in sorted(last.items())]
    return jobs


def reality_gap(
    config: Config,
    run_dir: str | Path | None = None,
    *,
    references: tuple[str, ...] = REFERENCES,
    factors: tuple[str, ...] = FACTORS,
    levels: tuple[str, ...] = LEVEL_NAMES,
    suite: list[tuple[str, str, Perturbation]] | None = None,
    trials: int = TRIALS,
    workers: int | None = None,
    dask: str | None = None,
) -> pd.DataFrame:
    """One row per trial of every controller under every condition (module docstring): ``suite``'s (factor,
    level, perturbation), by default ``conditions(factors, levels)``; ``workers`` processes or the Dask cluster
    ``dask`` run one task per controller and condition (``pistam.parallel.engine``)."""
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials must be an int ≥ 1, got {trials!r}")
    jobs = controllers(run_dir, references)
    suite = conditions(factors, levels) if suite is None else suite
    tasks = [(job, condition) for job in jobs for condition in suite]
    with engine(workers, dask) as pool:
        results = pool.map(_trials, [(job[0] if job[3] is None else "pi", config, c[2], job[3], trials)
                                     for job, c in tasks])  # fmt: skip
    rows = []
    for (job, (factor, level, perturbation)), outcome in zip(tasks, results, strict=True):
        value = condition_value(factor, perturbation)
        for k, (reward, success, steps) in enumerate(outcome):
            rows.append((job[0], job[1], job[2], factor, level, value, k, config.trial_seed + k,
                         float(reward), bool(success), int(steps)))  # fmt: skip
    return pd.DataFrame(rows, columns=list(COLUMNS))


def summary(table: pd.DataFrame, *, rng: np.random.Generator | None = None) -> pd.DataFrame:
    """One row per controller and condition: mean and interquartile mean of the rewards, the IQM's 95 %
    bootstrap interval over the trials, handovers and trials; conditions in the suite's order."""
    rng = np.random.default_rng(BOOTSTRAP_SEED) if rng is None else rng
    rows = []
    order = {name: k for k, name in enumerate(("clean", *FACTORS, "all"))}
    keys = ["controller", "factor", "level"]
    for (controller, factor, level), group in table.groupby(keys, sort=False):
        rewards = group["reward"].to_numpy()
        estimate = stratified_bootstrap_ci(rewards, rng=rng)
        rows.append((controller, factor, level, float(group["value"].iloc[0]), float(rewards.mean()), estimate.value,
                     estimate.low, estimate.high, int(group["success"].sum()), len(group)))  # fmt: skip
    out = pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
    out["_order"] = out["factor"].map(order) * 10 + out["level"].map({"clean": 0, "realistic": 1, "harsh": 2})
    return out.sort_values(["_order"], kind="stable").drop(columns="_order").reset_index(drop=True)


def format_summary(summary_table: pd.DataFrame) -> str:
    """The summary as a printable table: one row per condition, one column per controller, each cell the mean
    reward per step and the handovers (``0.712 18/20``)."""
    cells = summary_table.assign(
        cell=[
            f"{r:.3f} {h}/{n}"
            for r, h, n in zip(
                summary_table["reward_mean"], summary_table["handovers"], summary_table["trials"], strict=True
            )
        ],
        setting=[
            "" if np.isnan(v) else f"{v:.4g} {LEVELS[f].unit}" if f in LEVELS else ""
            for f, v in zip(summary_table["factor"], summary_table["value"], strict=True)
        ],
    )
    controllers_in_order = list(dict.fromkeys(summary_table["controller"]))
    wide = cells.pivot_table(index=["factor", "level", "setting"], columns="controller", values="cell",
                             aggfunc="first", sort=False)  # fmt: skip
    return wide[controllers_in_order].reset_index().to_string(index=False)
