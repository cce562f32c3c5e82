"""The tables one algorithm's run keeps (trials, searches, iterations) and each iteration's files: what
``run`` writes beside every iteration and what ``--resume`` reads back."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from pistam import artifacts
from pistam.models.policy import POLICY_FILES, load, policy_file, save, saved_policy
from pistam.models.sta import Theta

if TYPE_CHECKING:
    from pistam.algorithm.evaluate import Trial
    from pistam.uct.trace import SearchResult

SEARCH_STATISTICS = {
    "expanded_affordance": "expanded_affordance",
    "expanded_random": "expanded_random",
    "expanded_all": "expanded_all",
    "expanded": "n_expanded",
    "rollout_steps": "rollout_steps",
    "simulations": "simulations",
    "levels": "n_levels",
    "seconds": "seconds",
}
"""The searches table's statistics columns and the ``SearchResult`` attribute each is read from."""
SEARCH_COLUMNS = ["algorithm", "iteration", "t", *SEARCH_STATISTICS]

WALL_CLOCK_COLUMNS = ("seconds", "rollin_search_seconds", "fit_seconds", "iteration_seconds", "eval_seconds")
"""The columns of the search and iteration tables that hold wall-clock seconds: every other column is the same
for the same seed, whatever the number of workers and whether the run was resumed."""

REASONS = ("affordance", "random", "all")


def search_row(algorithm: str, iteration: int, t: int, result: SearchResult) -> dict:
    """The searches table's row of the search at roll-in step ``t`` of ``iteration`` (``SEARCH_COLUMNS``)."""
    return dict(
        algorithm=algorithm,
        iteration=iteration,
        t=t,
        **{column: getattr(result, name) for column, name in SEARCH_STATISTICS.items()},
    )


def trial_rows(algorithm: str, iteration: int, trials: list) -> list[dict]:
    """The trials table's rows of π_i's evaluation trials (``pistam.algorithm.evaluate.Trial``)."""
    return [
        dict(
            algorithm=algorithm,
            iteration=iteration,
            trial=k,
            seed=r.seed,
            mean_reward=r.mean_reward,
            success=r.success,
            steps_taken=r.steps_taken,
        )
        for k, r in enumerate(trials)
    ]


def summary_row(algorithm: str, done: Iteration, searches: list[dict]) -> dict:
    """The iterations table's row of iteration ``done``: D's size, seconds, π_i's rewards and the totals of its
    searches' rows."""
    rewards = np.array([r.mean_reward for r in done.trials])
    searched, fitted, evaluated = done.seconds
    return dict(
        algorithm=algorithm,
        iteration=done.iteration,
        dataset_size=len(done.dataset),
        rollin_search_seconds=searched,
        fit_seconds=fitted,
        iteration_seconds=searched + fitted,
        eval_seconds=evaluated,
        reward_mean=float(rewards.mean()),
        reward_std=float(rewards.std()),
        success_rate=float(np.mean([r.success for r in done.trials])),
        **{f"expanded_{k}": int(sum(s[f"expanded_{k}"] for s in searches)) for k in REASONS},
        expanded=int(sum(s["expanded"] for s in searches)),
        rollout_steps=int(sum(s["rollout_steps"] for s in searches)),
    )


@dataclass(frozen=True, eq=False)
class Iteration:
    """What iteration i of Algorithm 1 leaves: π_i, θ_i, the aggregated D, each search ``(t, result)`` of the
    iteration, the evaluation ``trials`` of π_i, and the wall-clock ``seconds`` of its roll-in and searches,
    its fit and its evaluation."""

    iteration: int
    policy: object
    theta: Theta
    dataset: pd.DataFrame
    searches: list[tuple[int, SearchResult]]
    trials: list[Trial]
    seconds: tuple[float, float, float]


@dataclass(frozen=True)
class RunResult:
    """What one algorithm's run leaves behind (the tables are also written to disk when asked)."""

    algorithm: str
    policy: object
    """π_N: a ``GMMPolicy`` or a scikit-learn pipeline (``pistam.models.policy.make_policy``)."""
    theta: Theta
    dataset: pd.DataFrame
    trials: pd.DataFrame
    """algorithm, iteration, trial, seed, mean_reward, success, steps_taken."""
    searches: pd.DataFrame
    """``SEARCH_COLUMNS``: algorithm, iteration, t, expanded_affordance, expanded_random, expanded_all, expanded,
    rollout_steps, simulations, levels, seconds."""
    iterations: pd.DataFrame
    """algorithm, iteration, dataset_size, rollin_search_seconds, fit_seconds, iteration_seconds,
    eval_seconds, reward_mean, reward_std, success_rate, expanded_* totals."""


@dataclass
class RunTables:
    """The rows of one algorithm's three tables, iteration by iteration."""

    algorithm: str
    trials: list[dict] = field(default_factory=list)
    searches: list[dict] = field(default_factory=list)
    iterations: list[dict] = field(default_factory=list)

    @classmethod
    def read(cls, algorithm: str, done: dict[str, pd.DataFrame]) -> RunTables:
        """The rows of the iterations written so far (``read_iterations``'s tables)."""
        return cls(algorithm, *(done[name].to_dict("records") for name in ("trials", "searches", "summary")))

    def add(self, done: Iteration) -> dict[str, pd.DataFrame]:
        """Add iteration ``done``'s rows; returns its own tables (as written beside its dataset and models)."""
        searches = [search_row(self.algorithm, done.iteration, t, r) for t, r in done.searches]
        trials = trial_rows(self.algorithm, done.iteration, done.trials)
        summary = summary_row(self.algorithm, done, searches)
        self.trials += trials
        self.searches += searches
        self.iterations.append(summary)
        return {
            "trials": pd.DataFrame(trials),
            "searches": pd.DataFrame(searches, columns=SEARCH_COLUMNS),
            "summary": pd.DataFrame([summary]),
        }

    def result(self, dataset: pd.DataFrame, policy, theta) -> RunResult:
        """The run's result with π_N, θ_N and D."""
        return RunResult(
            algorithm=self.algorithm,
            policy=policy,
            theta=theta,
            dataset=dataset,
            trials=pd.DataFrame(self.trials),
            searches=pd.DataFrame(self.searches, columns=SEARCH_COLUMNS),
            iterations=pd.DataFrame(self.iterations),
        )


def write_iteration(folder: Path, *, dataset: pd.DataFrame, theta, policy, tables: dict | None = None) -> None:
    """One iteration's dataset (parquet), θ (npz), policy (npz for the GMM, skops otherwise) and its rows of
    the run's tables (``tables``: name → frame, each ``NAME.parquet``) under ``folder``."""
    artifacts.write_parquet(dataset, folder / "dataset.parquet")
    theta.save(folder / "theta.npz")
    save(policy, folder / policy_file(policy))
    for name, frame in (tables or {}).items():
        artifacts.write_parquet(frame, folder / f"{name}.parquet")


ITERATION_TABLES = ("trials", "searches", "summary")


def read_iterations(folder: Path, completed: int):
    """What ``write_iteration`` wrote for iterations 0…completed−1 of one algorithm under ``folder``: the last
    one's dataset, policy and θ, and every iteration's table rows concatenated (name → frame)."""
    last = folder / f"iteration_{completed - 1:02d}"
    policy = saved_policy(last)
    if policy is None:
        raise ValueError(f"{last} holds no saved policy ({' or '.join(POLICY_FILES)}); the run cannot resume")
    tables = {}
    for name in ITERATION_TABLES:
        frames = [pd.read_parquet(folder / f"iteration_{i:02d}" / f"{name}.parquet") for i in range(completed)]
        frames = [f for f in frames if len(f)]
        tables[name] = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return pd.read_parquet(last / "dataset.parquet"), load(policy), Theta.load(last / "theta.npz"), tables
