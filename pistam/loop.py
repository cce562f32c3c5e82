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
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from pistam import artifacts
from pistam.aggregation import aggregate, check_dataset, deduplicate, pairs_to_frame
from pistam.config import Config
from pistam.datasets import config_dataset
from pistam.env import ACTION_NAMES, FEATURE_NAMES, FEATURE_SCALE, N_ACTIONS, NULL_ACTION, HandoverEnv
from pistam.env.simulator import HandoverSimulator
from pistam.evaluate import evaluate, greedy
from pistam.events import Observer
from pistam.parallel import check_dask, check_workers, engine
from pistam.policy import make_policy
from pistam.sta import Theta, all_legal, fit_theta, legal_actions, log_affordances
from pistam.uct import LegalFn, SearchResult, search, search_rng

ALGORITHMS = ("pistam", "baseline")


@dataclass(frozen=True)
class RunResult:
    """What one algorithm's run leaves behind (the tables are also written to disk when asked)."""

    algorithm: str
    policy: object
    """π_N: a ``GMMPolicy`` or a scikit-learn pipeline (``pistam.policy.make_policy``)."""
    theta: Theta
    dataset: pd.DataFrame
    trials: pd.DataFrame
    """algorithm, iteration, trial, seed, mean_reward, success, steps_taken."""
    searches: pd.DataFrame
    """algorithm, iteration, t, expanded_affordance, expanded_random, expanded_all, expanded, rollout_steps,
    simulations, levels, seconds."""
    iterations: pd.DataFrame
    """algorithm, iteration, dataset_size, rollin_search_seconds, fit_seconds, iteration_seconds,
    eval_seconds, reward_mean, reward_std, success_rate, expanded_* totals."""


def _seed(*words: int) -> int:
    return int(np.random.SeedSequence(list(words)).generate_state(1)[0])


def fit_models(dataset: pd.DataFrame, config: Config, iteration: int) -> tuple[object, Theta]:
    """π_i (the ``config.policy`` classifier) and θ_i (Eq. 3) on the aggregated dataset.

    Both see all of D (Algorithm 1, Eq. 3), unless ``config.policy_data`` or ``config.theta_data`` is
    "searched": then, once searches have labelled states, that model is fitted on those pairs alone, not on D0's.
    θ keeps D0 when D0 is prior knowledge (``config.prior`` other than "random"): the paper puts social rules
    into θ through D0, and only D0's random labels are dropped.
    """
    check_dataset(dataset, FEATURE_NAMES, n_actions=N_ACTIONS)
    x = dataset.loc[:, list(FEATURE_NAMES)].to_numpy()
    y = dataset["action"].to_numpy(dtype=np.int64)
    every = np.ones(len(dataset), dtype=bool)
    searched = every
    if "source" in dataset.columns and (dataset["source"] == "uct").any():
        searched = (dataset["source"] == "uct").to_numpy()
    rows = searched if config.policy_data == "searched" else every
    theta_rows = searched if config.theta_data == "searched" and config.prior == "random" else every
    policy = make_policy(
        config.policy,
        k_max=config.policy_k_max,
        reg_covar=config.policy_reg_covar,
        class_weight=None if config.class_weight == "none" else config.class_weight,
        random_state=_seed(config.seed, iteration, 1),
    ).fit(x[rows], y[rows])
    theta = fit_theta(
        x[theta_rows],
        y[theta_rows],
        action_names=ACTION_NAMES,
        feature_names=FEATURE_NAMES,
        k_max=config.k_max,
        reg_covar=config.reg_covar,
        encoding="" if config.theta_encoding == "raw" else config.theta_encoding,
        joint=config.affordance == "joint",
        seed=_seed(config.seed, iteration, 2),
    )
    return policy, theta


def _search_row(algorithm: str, iteration: int, t: int, result: SearchResult) -> dict:
    return dict(
        algorithm=algorithm,
        iteration=iteration,
        t=t,
        expanded_affordance=result.expanded_affordance,
        expanded_random=result.expanded_random,
        expanded_all=result.expanded_all,
        expanded=result.n_expanded,
        rollout_steps=result.rollout_steps,
        simulations=result.simulations,
        levels=result.n_levels,
        seconds=result.seconds,
    )


def epsilon_at(config: Config, iteration: int) -> float:
    """ε of Eq. 2 in iteration i ≥ 1 (``config.epsilon_schedule``): ε in every iteration ("constant", the
    paper), or ε_i = ε / i ("decay")."""
    if iteration < 1:
        raise ValueError(f"iteration must be ≥ 1 (the searches of Algorithm 1), got {iteration}")
    return config.epsilon if config.epsilon_schedule == "constant" else config.epsilon / iteration


def legal_function(
    algorithm: str, theta: Theta | None, *, epsilon: float, rng: np.random.Generator, top: int = 0
) -> LegalFn:
    """The legal actions UCT may expand at a state: Eq. 2 with ε for π-STAM (at least the ``top`` most afforded
    actions legal by affordance when ``top`` > 0), all 27 for the baseline."""
    if algorithm == "baseline":
        everyone = all_legal(N_ACTIONS)
        return lambda features: everyone
    if algorithm != "pistam":
        raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {algorithm!r}")
    return lambda features: legal_actions(
        log_affordances(theta, features), epsilon=epsilon, rng=rng, n_actions=N_ACTIONS, top=top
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

    def prefer(features: np.ndarray) -> np.ndarray:
        scores = np.zeros(N_ACTIONS)
        scores[classes] = policy.predict_proba(features[None, :])[0]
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
    ``epsilon`` is given.
    """
    rng = search_rng(config.seed, iteration, t)
    epsilon = epsilon_at(config, iteration) if epsilon is None else epsilon
    return search(
        sim,
        legal_function(algorithm, theta, epsilon=epsilon, rng=rng, top=config.afforded_top),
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


def improve(
    env: HandoverEnv,
    dataset: pd.DataFrame,
    policy,
    theta: Theta,
    config: Config,
    algorithm: str,
    iteration: int,
    observer: Observer,
    progress: bool = False,
    should_stop: Callable[[], bool] | None = None,
    workers: int = 1,
    dask: str | None = None,
) -> tuple[pd.DataFrame, list]:
    """Lines 1–3 of Algorithm 1 for one iteration: roll in π̃_{i-1}, search at every s_t, aggregate.

    ``config.rollins`` roll-ins of T steps each, from their own s_0 ~ Δ (the first from the seed Algorithm 1's
    single roll-in has always used); t counts on across them. The roll-in depends only on π_{i-1} (a search
    leaves the env as it found it), so all of it runs first; then the searches, each from its s_t's snapshot
    with its own ``search_rng(seed, i, t)``, in this process, on ``workers`` processes or on Dask ``dask``
    (``pistam.parallel.engine``; the same results); then D is aggregated in t order. Returns the aggregated
    dataset and one statistics row per search.
    ``should_stop`` is asked after every batch of searches; when it says so, ``RunStopped`` is raised.
    With ``config.rollin_expert`` > 0 the roll-in needs each search before its next step, so each roll-in
    searches as it goes (``_guided_rollin``) and the roll-ins run on the workers instead.
    """
    i = iteration
    task = SearchTask(config, algorithm, theta, policy, i, observer.wants_trace)
    if config.rollin_expert > 0:
        with engine(workers, dask) as pool:
            done = pool.map(_guided_rollin, [(task, k) for k in range(config.rollins)])
        steps = [step for rollin in done for step in rollin]
        for t, snapshot, obs, action, reward, _ in steps:
            env.set_state(snapshot)  # the observer sees the env at s_t, as on the path without searches inside
            observer.rollin_step(algorithm=algorithm, iteration=i, t=t, features=obs, action=action, reward=reward)
        rows = []
        dataset = _collect(dataset, rows, env, observer, task, [(t, snap, res) for t, snap, *_, res in steps])
        if should_stop is not None and should_stop():
            raise RunStopped(algorithm, i)
        return dataset, rows
    rollin_rng = np.random.default_rng(np.random.SeedSequence([config.seed, i, 0x5011]))
    starts = []
    for t in range(1, config.rollin_steps * config.rollins + 1):
        if (t - 1) % config.rollin_steps == 0:
            k = (t - 1) // config.rollin_steps
            obs = _rollin_reset(env, config, _rollin_seed(config, i, k))
        action = _sample(policy, obs, rollin_rng)
        obs, reward, terminated, truncated, _ = env.step(action)
        observer.rollin_step(algorithm=algorithm, iteration=i, t=t, features=obs, action=action, reward=reward)
        if terminated or truncated:
            obs = _rollin_reset(env, config, int(rollin_rng.integers(1 << 31)))
        starts.append((t, env.get_state()))
    rows = []
    with (
        engine(workers, dask) as pool,
        tqdm(total=len(starts), desc=f"{algorithm} iteration {i}", leave=False, disable=not progress) as bar,
    ):
        batch = pool.workers * SEARCH_CHUNK
        for lo in range(0, len(starts), batch):
            part = starts[lo : lo + batch]
            results = search_all(task, part, workers, dask)
            searched = [(t, snapshot, r) for (t, snapshot), r in zip(part, results, strict=True)]
            dataset = _collect(dataset, rows, env, observer, task, searched)
            bar.update(len(part))
            if should_stop is not None and should_stop():
                raise RunStopped(algorithm, i)
    return dataset, rows


def _sample(policy, obs: np.ndarray, rng: np.random.Generator) -> int:
    """π̃_{i-1}'s action at ``obs``: drawn from the classifier's class posterior."""
    proba = policy.predict_proba(obs[None, :])[0]
    return int(policy.classes_[rng.choice(len(proba), p=proba)])


def _rollin_seed(config: Config, i: int, k: int) -> int:
    """The Δ seed of roll-in k of iteration i (the first is the one Algorithm 1's single roll-in has used)."""
    return _seed(config.seed, i, 0) if k == 0 else _seed(config.seed, i, 0, k)


def _rollin_reset(env: HandoverEnv, config: Config, seed: int) -> np.ndarray:
    """A roll-in's s_0: Δ's start of ``seed``, its lateral offset redrawn in ±``config.rollin_lateral`` (from
    the same seed) when that is set."""
    if config.rollin_lateral is None:
        return env.reset(seed=seed)[0]
    lateral = np.random.default_rng(np.random.SeedSequence([seed, 0x1A7])).uniform(-1.0, 1.0) * config.rollin_lateral
    return env.reset(seed=seed, options={"lateral": float(lateral)})[0]


def _collect(dataset, rows: list, env, observer: Observer, task: SearchTask, searched: list) -> pd.DataFrame:
    """Aggregate the labels of each ``(t, snapshot, result)`` into D in order; the observer gets each search
    with the env at s_t (as the search saw it) and ``rows`` a statistics row per search."""
    algorithm, i = task.algorithm, task.iteration
    for t, snapshot, result in searched:
        env.set_state(snapshot)
        observer.search_done(algorithm=algorithm, iteration=i, t=t, result=result)
        rows.append(_search_row(algorithm, i, t, result))
        new = pairs_to_frame(
            result.states,
            result.actions,
            FEATURE_NAMES,
            source="uct",
            iteration=i,
            t=t,
            h=np.arange(1, len(result.actions) + 1),
        )
        dataset = aggregate(dataset, new, feature_names=FEATURE_NAMES, scale=FEATURE_SCALE, rho=task.config.rho)
    return dataset


def _guided_rollin(task: SearchTask, k: int) -> list[tuple]:
    """Roll-in k of iteration i with the search inside it (``rollin_expert`` = β > 0): the step from s_{t-1}
    takes the search's a*_1 at s_{t-1} with probability β, else π̃_{i-1}'s sample (DAgger's mixture policy
    π̃ = β π* + (1 − β) π̂). Its own Generator, so the roll-ins run in any order on any worker.
    Returns ``(t, snapshot, s_t, action, reward, search result)`` per step."""
    config, i, policy = task.config, task.iteration, task.policy
    env = _search_env(config)
    sim = HandoverSimulator(env)
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, i, 0x5011, k]))
    obs = _rollin_reset(env, config, _rollin_seed(config, i, k))
    steps, result = [], None
    for t in range(k * config.rollin_steps + 1, (k + 1) * config.rollin_steps + 1):
        action = _sample(policy, obs, rng)
        if result is not None and len(result.actions) and rng.random() < config.rollin_expert:
            action = int(result.actions[0])
        obs, reward, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            obs = _rollin_reset(env, config, int(rng.integers(1 << 31)))
        snapshot = env.get_state()
        result = search_state(
            sim, config, task.algorithm, task.theta, iteration=i, t=t, policy=policy, record_trace=task.record_trace
        )
        env.set_state(snapshot)
        steps.append((t, snapshot, obs, action, reward, result))
    return steps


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
    for t, action in enumerate(np.random.default_rng(walk_seed).integers(N_ACTIONS, size=n), start=1):
        env.step(int(action))
        starts.append((t, env.get_state()))
    return starts


_ENVS: dict[tuple, HandoverEnv] = {}


def _search_env(config: Config) -> HandoverEnv:
    """This process's env for searches (built once per world setting, reused by every task)."""
    key = (config.max_steps, config.present_reach)
    if key not in _ENVS:
        _ENVS[key] = config.make_env()
    return _ENVS[key]


def _search_chunk(task: SearchTask, starts: list) -> list[SearchResult]:
    env = _search_env(task.config)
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


class RunStopped(Exception):
    """A run was asked to stop (``should_stop``) during iteration ``iteration``, which is not complete."""

    def __init__(self, algorithm: str, iteration: int) -> None:
        super().__init__(f"{algorithm} stopped during iteration {iteration}; resume to continue it")
        self.algorithm, self.iteration = algorithm, iteration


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
    every result is the same for any number and either backend.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {algorithm!r}")
    check_workers(workers)
    check_dask(dask)
    if not 0 <= completed <= config.iterations + 1 or (completed and out_dir is None):
        raise ValueError(f"completed must be in [0, {config.iterations + 1}] and needs out_dir, got {completed}")
    observer = observer or Observer()
    env = config.make_env()
    if d0 is None:
        d0 = config_dataset(config, env)
    folder = None if out_dir is None else Path(out_dir) / algorithm
    seeds = [config.trial_seed + k for k in range(config.trials)]  # the evaluation trials'
    parallel = (workers, dask)
    observer.run_started(algorithm=algorithm, config=config, env=env)

    trials, searches, iterations = [], [], []
    dataset = deduplicate(d0, feature_names=FEATURE_NAMES, scale=FEATURE_SCALE, rho=config.rho)  # D ← D0
    policy, theta = None, None
    if completed:
        dataset, policy, theta, done = artifacts.read_iterations(folder, completed)
        trials, searches, iterations = (done[name].to_dict("records") for name in ("trials", "searches", "summary"))
    i = completed
    try:
        with engine(workers, dask):  # one pool or cluster for the whole run
            for i in range(completed, config.iterations + 1):
                if should_stop is not None and should_stop():
                    raise RunStopped(algorithm, i)
                policy, theta, dataset, rows = _iteration(
                    env, dataset, policy, theta, config, algorithm, i, observer, progress, should_stop, seeds, parallel
                )
                if folder is not None:
                    artifacts.write_iteration(
                        folder / f"iteration_{i:02d}",
                        dataset=dataset,
                        theta=theta,
                        policy=policy,
                        tables={
                            "trials": pd.DataFrame(rows["trials"]),
                            "searches": pd.DataFrame(rows["searches"], columns=SEARCH_COLUMNS),
                            "summary": pd.DataFrame([rows["summary"]]),
                        },
                    )
                trials += rows["trials"]
                searches += rows["searches"]
                iterations.append(rows["summary"])
                observer.iteration_done(algorithm=algorithm, iteration=i, summary=rows["summary"])
                if saved is not None:
                    saved(i)
    except RunStopped:
        observer.run_stopped(algorithm=algorithm, completed=i)
        env.close()
        raise
    observer.run_done(algorithm=algorithm)
    env.close()
    return RunResult(
        algorithm=algorithm,
        policy=policy,
        theta=theta,
        dataset=dataset,
        trials=pd.DataFrame(trials),
        searches=pd.DataFrame(searches, columns=SEARCH_COLUMNS),
        iterations=pd.DataFrame(iterations),
    )


def _iteration(env, dataset, policy, theta, config, algorithm, i, observer, progress, should_stop, seeds, parallel):
    """One iteration i of Algorithm 1 (i = 0: the fit on D0): π_i, θ_i, D, and its table rows; ``parallel`` is
    ``(workers, dask)`` for the searches."""
    observer.iteration_started(algorithm=algorithm, iteration=i)
    started = time.perf_counter()
    iteration_searches = []
    if i > 0:
        dataset, iteration_searches = improve(
            env, dataset, policy, theta, config, algorithm, i, observer, progress, should_stop, *parallel
        )
    searched = time.perf_counter()
    policy, theta = fit_models(dataset, config, i)
    fitted = time.perf_counter()
    observer.model_fitted(algorithm=algorithm, iteration=i, theta=theta, policy=policy, dataset=dataset, env=env)
    results = evaluate(
        env,
        greedy(policy),
        seeds=seeds,
        steps=config.trial_steps,
        observer=observer,
        algorithm=algorithm,
        iteration=i,
    )
    evaluated = time.perf_counter()
    rewards = np.array([r.mean_reward for r in results])
    trials = [
        dict(
            algorithm=algorithm,
            iteration=i,
            trial=k,
            seed=r.seed,
            mean_reward=r.mean_reward,
            success=r.success,
            steps_taken=r.steps_taken,
        )
        for k, r in enumerate(results)
    ]
    summary = dict(
        algorithm=algorithm,
        iteration=i,
        dataset_size=len(dataset),
        rollin_search_seconds=searched - started,
        fit_seconds=fitted - searched,
        iteration_seconds=fitted - started,
        eval_seconds=evaluated - fitted,
        reward_mean=float(rewards.mean()),
        reward_std=float(rewards.std()),
        success_rate=float(np.mean([r.success for r in results])),
        **{
            f"expanded_{k}": int(sum(s[f"expanded_{k}"] for s in iteration_searches))
            for k in ("affordance", "random", "all")
        },
        expanded=int(sum(s["expanded"] for s in iteration_searches)),
        rollout_steps=int(sum(s["rollout_steps"] for s in iteration_searches)),
    )
    return policy, theta, dataset, dict(trials=trials, searches=iteration_searches, summary=summary)


SEARCH_COLUMNS = [
    "algorithm",
    "iteration",
    "t",
    "expanded_affordance",
    "expanded_random",
    "expanded_all",
    "expanded",
    "rollout_steps",
    "simulations",
    "levels",
    "seconds",
]

WALL_CLOCK_COLUMNS = ("seconds", "rollin_search_seconds", "fit_seconds", "iteration_seconds", "eval_seconds")
"""The columns of the search and iteration tables that hold wall-clock seconds: every other column is the same
for the same seed, whatever the number of workers and whether the run was resumed."""
