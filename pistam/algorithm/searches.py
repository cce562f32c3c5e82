"""The searches of an iteration (Algorithm 1, line 2): UCT at a roll-in state with the config's settings,
and every state of an iteration's roll-ins searched in order, in this process or on workers.

Each search draws from ``pistam.seeds.search_rng(seed, i, t)`` alone, shared by UCT and by the ε-legalisation
of Eq. 2, so its result depends only on (seed, i, t) and its state: the searches run in any order and on any
number of workers with the same results.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from pistam.algorithm.evaluate import greedy
from pistam.config import Config
from pistam.config_checks import ALGORITHMS
from pistam.env import FEATURE_SCALE, N_ACTIONS, NULL_ACTION, HandoverEnv
from pistam.env.simulator import HandoverSimulator
from pistam.models.boosting import compiled
from pistam.models.sta import Theta, all_legal, legal_actions, log_affordances
from pistam.parallel import engine
from pistam.seeds import search_rng, walk_rng
from pistam.uct.search import LegalFn, SearchResult, search


def epsilon_at(config: Config, iteration: int) -> float:
    """ε of Eq. 2 in iteration i ≥ 1 (``config.epsilon_schedule``): ε in every iteration ("constant", the
    paper), ε_i = ε / i ("decay"), or the same with ε_1 = 1 when θ_0 was fitted on random pairs ("all-first")."""
    if iteration < 1:
        raise ValueError(f"iteration must be ≥ 1 (the searches of Algorithm 1), got {iteration}")
    if config.epsilon_schedule == "constant":
        return config.epsilon
    if config.epsilon_schedule == "all-first" and iteration == 1 and config.prior == "random":
        return 1.0
    return config.epsilon / iteration


def legal_function(
    algorithm: str,
    theta: Theta | None,
    *,
    epsilon: float,
    rng: np.random.Generator,
    top: int = 0,
    epsilon_inactive: float | None = None,
) -> LegalFn:
    """The legal actions UCT may expand at a state: Eq. 2 with ε for π-STAM (at least the ``top`` most afforded
    actions legal by affordance when ``top`` > 0; ``epsilon_inactive`` for the actions θ has no mixture for,
    when given), all 27 for the baseline, and for π-STAM with ε = 1, whose every action is legal anyway: then
    no coin is drawn for ε and the expansions count as "all", so the search is the baseline's."""
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {algorithm!r}")
    if algorithm == "baseline" or epsilon >= 1.0:
        everyone = all_legal(N_ACTIONS)
        return lambda features: everyone
    return lambda features: legal_actions(
        log_affordances(theta, features),
        epsilon=epsilon,
        rng=rng,
        n_actions=N_ACTIONS,
        top=top,
        epsilon_inactive=epsilon_inactive,
    )


def rollout_function(config: Config, policy=None):
    """UCT's rollout policy for ``config.rollout``: None (uniformly random legal, the paper), the null
    action, or π_{i-1} greedily (falls back to the null action while there is no policy)."""
    if config.rollout == "random":
        return None
    if config.rollout == "policy" and policy is not None:
        return greedy(policy)
    return lambda features: NULL_ACTION


def preference_function(policy):
    """(A,) probabilities of π_{i-1} at a state, every action (0 for labels π has not seen)."""
    classes = np.asarray(policy.classes_, dtype=np.int64)
    model = compiled(policy)

    def prefer(features: np.ndarray) -> np.ndarray:
        scores = np.zeros(N_ACTIONS)
        scores[classes] = model.predict_proba(features[None, :])[0]
        return scores

    return prefer


def search_state(
    sim: HandoverSimulator,
    config: Config,
    algorithm: str,
    theta: Theta | None,
    *,
    iteration: int,
    t: int,
    policy=None,
    record_trace: bool = False,
    epsilon: float | None = None,
) -> SearchResult:
    """UCT at the simulator's state with the config's settings; randomness from ``search_rng(seed, i, t)``.

    One Generator serves the search and the ε-legalisation of Eq. 2, so the result depends only on
    (seed, iteration, t) and the state: the T searches of an iteration could run in any order.
    ``policy`` (π_{i-1}) guides the rollouts when ``config.rollout == "policy"``, and breaks near-ties of the
    final choice when ``config.label_tolerance`` > 0. ε is ``epsilon_at(config, iteration)`` unless
    ``epsilon`` is given; with ε = 1 π-STAM's search is the baseline's (``legal_function``).
    """
    rng = search_rng(config.seed, iteration, t)
    epsilon = epsilon_at(config, iteration) if epsilon is None else epsilon
    return search(
        sim,
        legal_function(
            algorithm,
            theta,
            epsilon=epsilon,
            rng=rng,
            top=config.afforded_top,
            epsilon_inactive=config.epsilon_inactive,
        ),
        rng,
        horizon=config.horizon,
        exploration=config.exploration,
        simulations_per_legal=config.simulations_per_legal,
        scale=FEATURE_SCALE,
        rho=config.rho,
        final_exploration=config.final_exploration,
        rollout=rollout_function(config, policy),
        backup=config.backup,
        value=config.value,
        record_trace=record_trace,
        prefer=None if policy is None or config.label_tolerance == 0 else preference_function(policy),
        tolerance=config.label_tolerance,
    )


SEARCH_CHUNK = 15
"""Searches per task sent to a worker (a batch is ``workers`` tasks; the stop request is checked between
batches)."""


@dataclass(frozen=True)
class SearchTask:
    """What every search of one iteration shares: the settings, θ_{i-1}, π_{i-1}, i, and whether to trace."""

    config: Config
    algorithm: str
    theta: Theta | None
    policy: object
    iteration: int
    record_trace: bool


def walk_starts(env: HandoverEnv, n: int, *, seed: int, walk_seed: int = 0) -> list[tuple[int, object]]:
    """``(t, snapshot)`` for t = 1…n along a walk of uniformly random actions from the Δ start of ``seed``:
    states to hand to ``search_all`` outside a roll-in (benchmarks, tests)."""
    env.reset(seed=seed)
    starts = []
    for t, action in enumerate(walk_rng(walk_seed).integers(N_ACTIONS, size=n), start=1):
        env.step(int(action))
        starts.append((t, env.get_state()))
    return starts


_ENVS: dict[tuple, HandoverEnv] = {}


def search_env(config: Config) -> HandoverEnv:
    """This process's env for searches (built once per world setting, reused by every task)."""
    if config.world not in _ENVS:
        _ENVS[config.world] = config.make_env()
    return _ENVS[config.world]


def _search_chunk(task: SearchTask, starts: list) -> list[SearchResult]:
    env = search_env(task.config)
    sim = HandoverSimulator(env)
    results = []
    for t, snapshot in starts:
        env.set_state(snapshot)
        results.append(
            search_state(
                sim,
                task.config,
                task.algorithm,
                task.theta,
                iteration=task.iteration,
                t=t,
                policy=task.policy,
                record_trace=task.record_trace,
            )
        )
    return results


def search_batches(task: SearchTask, starts: list, pool, workers: int = 1, dask: str | None = None) -> Iterator[list]:
    """``search_all`` over ``starts`` in batches of ``pool.workers × SEARCH_CHUNK`` (so that a stop request can be
    honoured between them), lazily: each batch is searched when asked for, as ``(t, snapshot, result)``."""
    size = pool.workers * SEARCH_CHUNK
    for lo in range(0, len(starts), size):
        part = starts[lo : lo + size]
        results = search_all(task, part, workers, dask)
        yield [(t, snapshot, r) for (t, snapshot), r in zip(part, results, strict=True)]


def search_all(task: SearchTask, starts: list, workers: int = 1, dask: str | None = None) -> list[SearchResult]:
    """UCT at every ``(t, snapshot)`` of ``starts``, in order, in chunks of ``SEARCH_CHUNK``: in this process,
    on ``workers`` loky processes when > 1, or on Dask ``dask`` ("local" or tcp://HOST:PORT;
    ``pistam.parallel.engine``).

    Each search depends only on its snapshot and (seed, i, t), so the results are the same for any number of
    workers and either backend (``tests/test_parallel.py``, ``tests/test_dask.py``).
    """
    chunks = [starts[k : k + SEARCH_CHUNK] for k in range(0, len(starts), SEARCH_CHUNK)]
    with engine(workers, dask) as pool:
        done = pool.map(_search_chunk, [(task, chunk) for chunk in chunks])
    return [r for chunk in done for r in chunk]
