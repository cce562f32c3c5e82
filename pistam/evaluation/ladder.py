"""The reference ladder: where a learned policy stands between doing nothing and solving the task.

Every controller is run on the same trial seeds and length as the policies of a run (``Config.trials``,
``trial_seed``, ``trial_steps``) and scored as ``pistam.algorithm.evaluate.run_trial`` scores them:

| controller | what it does |
|---|---|
| ``random`` | a uniformly random action every step (seeded per trial) |
| ``stand_still`` | the null action ``B-N`` every step |
| ``scripted`` | ``pistam.env.scripted``: approach, centre the head, reach, close while looked at |
| ``uct`` | UCT (the run's settings, every action legal) at every step; the controller takes a*_1 |
| ``uct_theta`` | the same with π-STAM's legal actions from the run's last θ (Eq. 2 with the last iteration's ε) |
| ``pi`` | π_i of the run, greedily, loaded from its saved file (``algorithm``, ``iteration`` say which) |

``ladder`` returns one row per controller: controller, algorithm, iteration, reward_mean, reward_std,
handovers, trials, steps_to_handover (mean steps of the completed trials; NaN without any).
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from pistam.algorithm.evaluate import Trial, greedy, run_trial
from pistam.config import Config
from pistam.env import N_ACTIONS, NULL_ACTION
from pistam.env.scripted import scripted_action
from pistam.env.simulator import HandoverSimulator
from pistam.models.policy import load, saved_policy
from pistam.models.sta import Theta
from pistam.parallel import engine
from pistam.seeds import ladder_rng

REFERENCES = ("random", "stand_still", "scripted", "uct", "uct_theta")
COLUMNS = (
    "controller",
    "algorithm",
    "iteration",
    "reward_mean",
    "reward_std",
    "handovers",
    "trials",
    "steps_to_handover",
)
UCT_ITERATION = 1_000
"""UCT-as-controller searches draw from ``search_rng(seed, UCT_ITERATION + trial, step)``: apart from the
loop's searches (iterations 1…N)."""


def _controller(name: str, config: Config, env, trial: int, *, theta: Theta | None, policy_path: Path | None):
    """The act(features) → action function of one controller for one trial."""
    if name == "random":
        rng = ladder_rng(config.seed, config.trial_seed + trial)
        return lambda features: int(rng.integers(N_ACTIONS))
    if name == "stand_still":
        return lambda features: NULL_ACTION
    if name == "scripted":
        return scripted_action
    if name in ("uct", "uct_theta"):
        from pistam.algorithm.loop import epsilon_at, search_state

        algorithm = "baseline" if name == "uct" else "pistam"
        if algorithm == "pistam" and theta is None:
            raise ValueError("the uct_theta controller needs a θ (a run folder with theta.npz)")
        sim, step = HandoverSimulator(env), iter(range(1, 1 << 30))
        policy = None if policy_path is None else _load_policy(policy_path)
        epsilon = epsilon_at(config, config.iterations)  # the last iteration's (config.epsilon unless "decay")

        def act(features: np.ndarray) -> int:
            result = search_state(
                sim,
                config,
                algorithm,
                theta,
                policy=policy,
                iteration=UCT_ITERATION + trial,
                t=next(step),
                epsilon=epsilon,
            )
            return int(result.actions[0])

        return act
    if name == "pi":
        return greedy(_load_policy(policy_path))
    raise ValueError(f"unknown controller {name!r}; one of {(*REFERENCES, 'pi')}")


def _stamp(path: Path) -> tuple[Path, int, int]:
    """The file and its modification time and size, so a file rewritten in place is read again."""
    info = os.stat(path)
    return path, info.st_mtime_ns, info.st_size


@lru_cache(maxsize=16)
def _load_policy_at(stamp: tuple[Path, int, int]):
    return load(stamp[0])


@lru_cache(maxsize=16)
def _load_theta_at(stamp: tuple[Path, int, int]) -> Theta:
    return Theta.load(stamp[0])


def _load_policy(path: Path):
    """A saved π, read once per process and file version (a controller's trials share it; ``predict``
    changes nothing)."""
    return _load_policy_at(_stamp(path))


def _load_theta(path: Path) -> Theta:
    """A saved θ, read once per process and file version (θ is frozen)."""
    return _load_theta_at(_stamp(path))


def _trial(name: str, config: Config, trial: int, theta_path: Path | None, policy_path: Path | None) -> Trial:
    env = config.make_env()
    try:
        theta = _load_theta(theta_path) if theta_path is not None else None
        act = _controller(name, config, env, trial, theta=theta, policy_path=policy_path)
        return run_trial(env, act, seed=config.trial_seed + trial, steps=config.trial_steps)
    finally:
        env.close()


def saved_policies(run_dir: str | Path) -> list[tuple[str, int, Path]]:
    """(algorithm, iteration, policy file) of every π_i saved under a run folder, in order."""
    found = []
    for folder in sorted(Path(run_dir).glob("*/iteration_*")):
        policy = saved_policy(folder)
        if policy is not None:
            found.append((folder.parent.name, int(folder.name.split("_")[1]), policy))
    return found


def _row(controller: str, algorithm: str, iteration: int, trials: list[Trial]) -> dict:
    rewards = np.array([t.mean_reward for t in trials])
    done = [t.steps_taken for t in trials if t.success]
    return dict(
        controller=controller,
        algorithm=algorithm,
        iteration=iteration,
        reward_mean=float(rewards.mean()),
        reward_std=float(rewards.std()),
        handovers=len(done),
        trials=len(trials),
        steps_to_handover=float(np.mean(done)) if done else float("nan"),
    )


def ladder(
    config: Config,
    run_dir: str | Path | None = None,
    *,
    references: tuple[str, ...] = REFERENCES,
    workers: int | None = None,
    dask: str | None = None,
) -> pd.DataFrame:
    """The reference controllers and every saved π_i of ``run_dir``, on ``config``'s trials.

    ``uct_theta`` uses θ and π of the last iteration of the run's "pistam" algorithm (skipped without a run
    folder that has one). ``workers`` processes run the trials (default: all cores), or the Dask cluster
    ``dask`` ("local" or tcp://HOST:PORT; ``pistam.parallel.engine``); every trial has its own seeds, so the
    table is the same for any number of workers and either backend.
    """
    unknown = [r for r in references if r not in REFERENCES]
    if unknown:
        raise ValueError(f"unknown references {unknown}; choose from {REFERENCES}")
    policies = saved_policies(run_dir) if run_dir is not None else []
    last = {}
    for algorithm, iteration, path in policies:
        last[algorithm] = (iteration, path)
    jobs = []  # (controller, algorithm, iteration, theta_path, policy_path)
    for name in references:
        if name == "uct_theta":
            if "pistam" not in last:
                continue
            iteration, path = last["pistam"]
            jobs.append((name, "pistam", iteration, path.parent / "theta.npz", path))
        else:
            jobs.append((name, "", -1, None, None))
    jobs += [("pi", algorithm, iteration, None, path) for algorithm, iteration, path in policies]
    tasks = [(job, k) for job in jobs for k in range(config.trials)]
    with engine(workers, dask) as pool:
        results = pool.map(_trial, [(job[0], config, k, job[3], job[4]) for job, k in tasks])
    rows = []
    for j, job in enumerate(jobs):
        trials = results[j * config.trials : (j + 1) * config.trials]
        rows.append(_row(job[0], job[1], job[2], trials))
    return pd.DataFrame(rows, columns=list(COLUMNS))


def format_ladder(table: pd.DataFrame) -> str:
    """The ladder as a printable table, best reward first."""
    shown = table.assign(
        iteration=table["iteration"].map(lambda i: "" if i < 0 else str(i)),
        handovers=[f"{h}/{n}" for h, n in zip(table["handovers"], table["trials"], strict=True)],
    ).drop(columns="trials")
    return shown.sort_values("reward_mean", ascending=False).to_string(index=False, float_format="%.3f")
