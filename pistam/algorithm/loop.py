"""Algorithm 1 (π-STAM) and its all-legal baseline: one function, affordances on or off.

    Train π0 and θ0 on D0; D ← D0
    for i = 1..N:
      for each of the ``rollins`` roll-ins:                   (Algorithm 1: one)
        s0 ~ Δ
        for t = 1..T:
            s_t ← step(π̃_{i-1}(s_{t-1}))                      roll-in
            D_new ← UCT(A, s_t), legal actions from θ_{i-1}   (Eq. 1, Eq. 2; baseline: every action legal)
            D ← aggregate(D, D_new, ρ)                        (near-duplicate states replaced)
      train π_i and θ_i on D                                  (Eq. 3; π_i on the searched pairs by default)

π̃_{i-1} samples its action from the classifier's class posterior; evaluation uses the greedy π_i. (The GMM
posteriors over 36 features are nearly one-hot, so in practice the roll-in is close to greedy.) With
``rollin_expert`` β > 0, π̃_{i-1} is the mixture of the data-aggregation work the paper builds on (DAgger, Ross
et al. 2011: π̃ = β π* + (1 − β) π̂): each roll-in step takes the search's a*_1 at the previous state with
probability β, so the roll-ins reach the states where the expert's trajectories go (the ball, the grasp).
The searches of iteration i draw from ``search_rng(seed, i, t)``, shared by UCT and by the ε-legalisation of
Eq. 2; t counts on across an iteration's roll-ins. How UCT rolls out, backs up and values its edges, and which
classifier π is, are ``Config`` fields (``rollout``, ``backup``, ``value``, ``policy``), each with its
paper-literal setting.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from pistam.algorithm.aggregation import aggregate, check_dataset, deduplicate, pairs_to_frame
from pistam.algorithm.augment import augmented
from pistam.algorithm.datasets import config_dataset
from pistam.algorithm.evaluate import evaluate, greedy
from pistam.algorithm.events import Observer
from pistam.algorithm.results import (
    SEARCH_COLUMNS,
    WALL_CLOCK_COLUMNS,
    Iteration,
    RunResult,
    RunTables,
    read_iterations,
    write_iteration,
)
from pistam.algorithm.rollin import guided_rollin, n_rollin_steps, rollin, wide_steps_mask
from pistam.algorithm.searches import (
    ALGORITHMS,
    SearchTask,
    epsilon_at,
    search_all,
    search_batches,
    search_state,
    walk_starts,
)
from pistam.algorithm.watch import Watch
from pistam.config import Config
from pistam.env import ACTION_NAMES, FEATURE_NAMES, FEATURE_SCALE, N_ACTIONS, HandoverEnv
from pistam.env.mirror import mirror_actions, mirror_states
from pistam.models.boosting import compiled
from pistam.models.policy import make_policy
from pistam.models.sta import Theta, fit_theta
from pistam.parallel import check_dask, check_workers, engine
from pistam.seeds import augment_rng, policy_seed, theta_seed
from pistam.uct.search import SearchResult

__all__ = [  # the names Algorithm 1's callers use, wherever they live
    "ALGORITHMS",
    "SEARCH_COLUMNS",
    "WALL_CLOCK_COLUMNS",
    "Iteration",
    "RunResult",
    "RunStopped",
    "SearchTask",
    "aggregate_search",
    "aggregate_searches",
    "algorithm_1",
    "epsilon_at",
    "fit_models",
    "improve",
    "run",
    "search_all",
    "search_state",
    "walk_starts",
]


def algorithm_1(
    env: HandoverEnv, config: Config, watch: Watch, *, start: tuple, first: int = 0, **improving
) -> Iterator[Iteration]:
    """Algorithm 1 from iteration ``first``, ``start`` = (D, π_{first-1}, θ_{first-1}); yields each iteration.

    Iteration 0 fits π0 and θ0 on D0; every later one rolls in π̃_{i-1}, searches at every visited state,
    aggregates the labels into D (``improve``) and refits π_i and θ_i on D (Eq. 3); π_i is then evaluated on
    the trial seeds. ``improving``: ``improve``'s keyword arguments (``progress``, ``should_stop``, ``workers``,
    ``dask``); ``should_stop`` is also asked before every iteration.
    """
    dataset, policy, theta = start
    seeds = [config.trial_seed + k for k in range(config.trials)]
    should_stop = improving.get("should_stop")
    for i in range(first, config.iterations + 1):
        if should_stop is not None and should_stop():
            raise RunStopped(watch.algorithm, i)
        told = watch.at(i)
        told.iteration_started()
        clock, searches = [time.perf_counter()], []
        if i > 0:  # roll in π̃_{i-1}, search at every s_t (Eq. 1, Eq. 2), D ← aggregate(D, D_new, ρ)
            dataset, searches = improve(env, dataset, (policy, theta), config, told, **improving)
        clock.append(time.perf_counter())
        policy, theta = fit_models(dataset, config, i)  # train π_i and θ_i on D (Eq. 3)
        clock.append(time.perf_counter())
        told.model_fitted(theta=theta, policy=policy, dataset=dataset, env=env)
        trials = evaluate(
            env, greedy(policy), seeds=seeds, steps=config.trial_steps, observer=watch.observer,
            algorithm=watch.algorithm, iteration=i,
        )  # fmt: skip
        clock.append(time.perf_counter())
        yield Iteration(i, policy, theta, dataset, searches, trials, tuple(np.diff(clock).tolist()))


def fit_models(dataset: pd.DataFrame, config: Config, iteration: int) -> tuple[object, Theta]:
    """π_i (the ``config.policy`` classifier) and θ_i (Eq. 3) on the aggregated dataset.

    Both see all of D (Algorithm 1, Eq. 3), unless ``config.policy_data`` or ``config.theta_data`` is
    "searched": then, once searches have labelled states, that model is fitted on those pairs alone, not on D0's.
    "delta" drops the wide roll-ins' pairs from π's (``Config.rollin_lateral``; θ keeps them), "delta_near" only
    those of the wide roll-ins that do not start near the ball (``Config.rollins_near``; a dataset
    without a ``t`` column has no roll-in steps to tell them by, and π then keeps every searched pair).
    θ keeps D0 when D0 is prior knowledge (``config.prior`` other than "random"; π too with
    ``config.policy_prior``): the paper puts social rules into θ through D0, and only D0's random labels are
    dropped. θ is shrunk by ``config.theta_shrinkage``,
    except θ_0 of a prior D0 (the paper's θ_0 "learned from a dataset" of prior knowledge: Eq. 3's fit as is).
    With ``config.mirror``, the chosen models see each of their pairs and its mirror image.
    """
    check_dataset(dataset, FEATURE_NAMES, n_actions=N_ACTIONS)
    x = dataset.loc[:, list(FEATURE_NAMES)].to_numpy()
    y = dataset["action"].to_numpy(dtype=np.int64)
    every = np.ones(len(dataset), dtype=bool)
    uct = (dataset["source"] == "uct").to_numpy() if "source" in dataset.columns else ~every
    searched = uct if uct.any() else every
    rows = every if config.policy_data == "all" else searched
    delta = config.policy_data.startswith("delta")
    if delta and config.rollin_lateral is not None and uct.any() and "t" in dataset.columns:
        wide = np.zeros(len(dataset), dtype=bool)
        wide[uct] = wide_steps_mask(config, dataset["t"].to_numpy()[uct], near=config.policy_data == "delta")
        rows = rows & ~wide
    prior_knowledge = config.prior != "random"  # D0 of prior knowledge, not random labels
    if config.policy_prior and prior_knowledge:
        rows = rows | ~uct
    theta_rows = searched if config.theta_data == "searched" and not prior_knowledge else every
    policy_x, policy_y = augmented(x[rows], y[rows], dataset, rows & uct, list(FEATURE_NAMES),
                                   latency=config.augment_latency, noise=config.augment_noise,
                                   rng=augment_rng(config.seed, iteration))  # fmt: skip
    policy_x, policy_y = _with_mirror(policy_x, policy_y, config.mirror in ("policy", "both"))
    theta_x, theta_y = _with_mirror(x[theta_rows], y[theta_rows], config.mirror in ("theta", "both"))
    policy = make_policy(
        config.policy,
        k_max=config.policy_k_max,
        reg_covar=config.policy_reg_covar,
        class_weight=config.class_weight,
        estimators=config.policy_estimators,
        l2=config.policy_l2,
        random_state=policy_seed(config.seed, iteration),
    ).fit(policy_x, policy_y)
    theta = fit_theta(
        theta_x,
        theta_y,
        action_names=ACTION_NAMES,
        feature_names=FEATURE_NAMES,
        k_max=config.k_max,
        reg_covar=config.reg_covar,
        encoding=config.theta_encoding,
        joint=config.affordance == "joint",
        shrinkage=0.0 if iteration == 0 and prior_knowledge else config.theta_shrinkage,
        seed=theta_seed(config.seed, iteration),
    )
    return policy, theta


def _with_mirror(x: np.ndarray, y: np.ndarray, mirrored: bool) -> tuple[np.ndarray, np.ndarray]:
    """The pairs ``(x, y)``, followed by their mirror images when ``mirrored`` (``Config.mirror``)."""
    if not mirrored:
        return x, y
    return np.concatenate([x, mirror_states(x)]), np.concatenate([y, mirror_actions(y)])


def improve(
    env: HandoverEnv,
    dataset: pd.DataFrame,
    models: tuple,
    config: Config,
    watch: Watch,
    *,
    progress: bool = False,
    should_stop: Callable[[], bool] | None = None,
    workers: int = 1,
    dask: str | None = None,
) -> tuple[pd.DataFrame, list[tuple[int, SearchResult]]]:
    """Lines 1–3 of Algorithm 1 for iteration ``watch.iteration``: roll in π̃_{i-1}, search at every s_t,
    aggregate. ``models`` = (π_{i-1}, θ_{i-1}).

    The roll-in (``pistam.algorithm.rollin``) depends only on π_{i-1} (a search leaves the env as it found it), so all
    of it runs first; then the searches, each from its s_t's snapshot with its own ``search_rng(seed, i, t)``,
    in this process, on ``workers`` processes or on Dask ``dask`` (``pistam.parallel.engine``; the same
    results); then D is aggregated in t order. Returns the aggregated dataset and each search ``(t, result)``.
    ``should_stop`` is asked after every batch of searches; when it says so, ``RunStopped`` is raised.
    With ``config.rollin_expert`` > 0 the roll-in needs each search before its next step, so each roll-in
    searches as it goes (``pistam.algorithm.rollin.guided_rollin``) and the roll-ins run on the workers instead.
    """
    policy, theta = models
    policy = compiled(policy)  # a gradient-boosting π travels to the workers as plain arrays (pistam.models.boosting)
    task = SearchTask(config, watch.algorithm, theta, policy, watch.iteration, watch.wants_trace)
    searched = []
    with engine(workers, dask) as pool:
        if config.rollin_expert > 0:
            steps = [s for done in pool.map(guided_rollin, [(task, k) for k in range(config.rollins)]) for s in done]
            for t, snapshot, obs, action, reward, _ in steps:
                env.set_state(snapshot)  # the observer sees the env at s_t, as on the path without searches inside
                watch.rollin_step(t=t, features=obs, action=action, reward=reward)
            batches = [[(t, snapshot, result) for t, snapshot, *_, result in steps]]
        else:
            batches = search_batches(task, rollin(env, policy, config, watch), pool, workers, dask)
        with tqdm(total=n_rollin_steps(config), desc=f"{watch.algorithm} iteration {watch.iteration}",
                  leave=False, disable=not progress) as bar:  # fmt: skip
            for part in batches:
                dataset = _aggregate_searched(dataset, env, watch, part, config.rho)
                searched += [(t, result) for t, _, result in part]
                bar.update(len(part))
                if should_stop is not None and should_stop():
                    raise RunStopped(watch.algorithm, watch.iteration)
    return dataset, searched


def aggregate_search(
    dataset: pd.DataFrame, result: SearchResult, *, iteration: int, t: int, rho: float
) -> pd.DataFrame:
    """D ← aggregate(D, D_new, ρ) for the search at roll-in step ``t`` of ``iteration`` (Algorithm 1, line 3):
    its pairs (s_{t+h−1}, a*_h), h = 1…, replace the states of D within ρ
    (``pistam.algorithm.aggregation.aggregate``)."""
    return aggregate_searches(dataset, [(t, result)], iteration=iteration, rho=rho)


def aggregate_searches(
    dataset: pd.DataFrame, searches: list[tuple[int, SearchResult]], *, iteration: int, rho: float
) -> pd.DataFrame:
    """``aggregate_search`` for each ``(t, result)`` of ``searches`` in turn, in one call.

    The "later wins" rule makes aggregation associative: aggregating D_1, then D_2, … keeps a row iff no later
    row of D_1, D_2, … is within ρ of it, which is aggregating their concatenation once. So the result is the
    same frame as the search-by-search loop, at the cost of one comparison instead of one per search.
    """
    new = [
        pairs_to_frame(
            result.states,
            result.actions,
            FEATURE_NAMES,
            source="uct",
            iteration=iteration,
            t=t,
            h=np.arange(1, len(result.actions) + 1),
        )
        for t, result in searches
    ]
    if not new:
        return dataset
    new = new[0] if len(new) == 1 else pd.concat(new, ignore_index=True)
    return aggregate(dataset, new, feature_names=FEATURE_NAMES, scale=FEATURE_SCALE, rho=rho)


def _aggregate_searched(dataset: pd.DataFrame, env: HandoverEnv, watch: Watch, searched: list, rho: float):
    """Aggregate the labels of each ``(t, snapshot, result)`` into D in order (``aggregate_searches``); the
    observer gets each search with the env at s_t (as the search saw it)."""
    for t, snapshot, result in searched:
        env.set_state(snapshot)
        watch.search_done(t=t, result=result)
    return aggregate_searches(dataset, [(t, result) for t, _, result in searched], iteration=watch.iteration, rho=rho)


class RunStopped(Exception):
    """A run was asked to stop (``should_stop``) during iteration ``iteration``, which is not complete."""

    def __init__(self, algorithm: str, iteration: int) -> None:
        super().__init__(f"{algorithm} stopped during iteration {iteration}; resume to continue it")
        self.algorithm, self.iteration = algorithm, iteration


def _check_run(config: Config, algorithm: str, completed: int, out_dir, workers: int, dask: str | None) -> None:
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {algorithm!r}")
    check_workers(workers)
    check_dask(dask)
    if not 0 <= completed <= config.iterations + 1 or (completed and out_dir is None):
        raise ValueError(f"completed must be in [0, {config.iterations + 1}] and needs out_dir, got {completed}")


def _start(config: Config, algorithm: str, d0: pd.DataFrame, folder: Path | None, completed: int):
    """(D, π, θ) to start from and the tables so far: D ← D0 (near-duplicates removed) and no models, or, when
    ``completed`` > 0, what the first ``completed`` iterations wrote into ``folder``."""
    start = (deduplicate(d0, feature_names=FEATURE_NAMES, scale=FEATURE_SCALE, rho=config.rho), None, None)
    if not completed:
        return start, RunTables(algorithm)
    dataset, policy, theta, done = read_iterations(folder, completed)
    return (dataset, policy, theta), RunTables.read(algorithm, done)


def run(
    config: Config,
    algorithm: str,
    *,
    d0: pd.DataFrame | None = None,
    out_dir: str | Path | None = None,
    observer: Observer | None = None,
    progress: bool = True,
    completed: int = 0,
    saved: Callable[[int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    workers: int = 1,
    dask: str | None = None,
) -> RunResult:
    """Algorithm 1 with ``algorithm="pistam"`` (legal actions from θ, Eq. 2) or ``"baseline"`` (all legal).

    ``d0`` defaults to ``config_dataset(config)`` (pass it to share one D0 between algorithms).
    With ``out_dir`` each iteration's dataset, θ, policy and table rows are written under
    ``out_dir/algorithm/iteration_XX/``, then ``saved(i)`` is called. ``completed`` > 0 continues a run whose
    iterations 0…completed−1 are there: it starts from their files and gives the result of an uninterrupted
    run. ``should_stop`` is asked after every search and before every iteration; if it says so, the observer
    gets ``run_stopped`` and ``RunStopped`` is raised. ``workers`` processes, or the Dask cluster ``dask``
    ("local" or tcp://HOST:PORT), run each iteration's searches (``improve``, ``pistam.parallel.engine``);
    every result is the same for any number and either backend. Whatever ends the run (its end, a stop, an
    error), the env is closed and the observer told (``run_done``, or ``run_stopped`` with the iterations
    complete); the exception, if any, is raised again.
    """
    _check_run(config, algorithm, completed, out_dir, workers, dask)
    watch = Watch(observer or Observer(), algorithm)
    env = config.make_env()
    try:
        d0 = config_dataset(config, env) if d0 is None else d0
        folder = None if out_dir is None else Path(out_dir) / algorithm
        steps = dict(progress=progress, should_stop=should_stop, workers=workers, dask=dask)
        watch.run_started(config=config, env=env)
        i = completed
        try:
            start, tables = _start(config, algorithm, d0, folder, completed)
            last = start
            with engine(workers, dask):  # one pool or cluster for the whole run
                for done in algorithm_1(env, config, watch, start=start, first=completed, **steps):
                    i, rows, last = done.iteration, tables.add(done), (done.dataset, done.policy, done.theta)
                    if folder is not None:
                        write_iteration(folder / f"iteration_{i:02d}", dataset=done.dataset, theta=done.theta,
                                                  policy=done.policy, tables=rows)  # fmt: skip
                    watch.at(i).iteration_done(summary=tables.iterations[-1])
                    if saved is not None:
                        saved(i)
                    i += 1
        except BaseException:  # a stop, an error or an interrupt: the observer keeps the complete iterations
            watch.run_stopped(completed=i)
            raise
        watch.run_done()
    finally:
        env.close()
    return tables.result(*last)
