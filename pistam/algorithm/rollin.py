"""The roll-ins of Algorithm 1 (line 1): π̃_{i-1} from s_0 ~ Δ for T steps, the states UCT then searches.

π̃_{i-1} samples its action from the classifier's class posterior (``sample``). ``config.rollins`` roll-ins of
T steps each start from their own s_0 ~ Δ (``rollin_reset``; the first from the seed Algorithm 1's single
roll-in has always used) and t counts on across them. With ``rollin_expert`` β > 0 each step from s_{t-1}
takes the search's a*_1 at s_{t-1} with probability β (``guided_rollin``; DAgger's mixture policy
π̃ = β π* + (1 − β) π̂), so that roll-in searches as it goes; ``Config.rollin_noise`` and ``rollin_world``
perturb such a roll-in (``rollin_perturbation``). Every draw comes from ``pistam.seeds`` and, for a perturbed
roll-in, from ``PerturbedEnv``'s generators seeded by each episode's Δ seed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pistam.algorithm.searches import SearchTask, search_env, search_state
from pistam.config import Config
from pistam.env import HandoverEnv
from pistam.env.perturbations import FACTORS, GROUPS, LEVELS, Perturbation, PerturbedEnv
from pistam.env.simulator import HandoverSimulator
from pistam.models.boosting import compiled
from pistam.seeds import lateral_rng, rollin_rng, start_seed

NEAR_MIN = 0.10
"""Nearest start distance (m) of a near roll-in (``Config.rollins_near``)."""

if TYPE_CHECKING:
    from pistam.algorithm.watch import Watch


def sample(policy, obs: np.ndarray, rng: np.random.Generator) -> int:
    """π̃_{i-1}'s action at ``obs``: drawn from the classifier's class posterior (``pistam.models.boosting.compiled``:
    a gradient-boosting π's own probabilities, to the bit, sooner)."""
    proba = compiled(policy).predict_proba(obs[None, :])[0]
    return int(policy.classes_[rng.choice(len(proba), p=proba)])


def is_wide(config: Config, k: int) -> bool:
    """Whether roll-in k (0-based) of an iteration starts within ±``config.rollin_lateral``: with it set, the
    last ``config.rollins_wide`` roll-ins do (all of them when that is None)."""
    if config.rollin_lateral is None:
        return False
    return config.rollins_wide is None or k >= config.rollins - config.rollins_wide


def is_near(config: Config, k: int) -> bool:
    """Whether wide roll-in k starts near the ball (``Config.rollins_near``: the last ones)."""
    return config.rollins_near > 0 and is_wide(config, k) and k >= config.rollins - config.rollins_near


def rollin_length(config: Config, k: int) -> int:
    """Steps of roll-in k: ``config.wide_steps`` for a wide roll-in (``is_wide``) when set, else T."""
    if config.wide_steps is not None and is_wide(config, k):
        return config.wide_steps
    return config.rollin_steps


def rollin_times(config: Config, k: int) -> range:
    """The t of roll-in k's steps, k·T + 1 … k·T + its length: every roll-in numbers its steps from k·T, so a
    short wide roll-in (``wide_steps``) leaves a gap in t and the roll-ins after it keep their t."""
    first = k * config.rollin_steps + 1
    return range(first, first + rollin_length(config, k))


def n_rollin_steps(config: Config) -> int:
    """Roll-in steps (and searches) of one iteration, over all its roll-ins."""
    return sum(rollin_length(config, k) for k in range(config.rollins))


def wide_steps_mask(config: Config, t: np.ndarray, *, near: bool = True) -> np.ndarray:
    """``(n,)`` bool: which roll-in steps ``t`` (of any iteration ≥ 1) belong to a wide roll-in (with ``near``
    False, to a wide roll-in that does not start near the ball, ``is_near``)."""
    k = (np.asarray(t, dtype=np.int64) - 1) // config.rollin_steps
    return np.array([is_wide(config, int(j)) and (near or not is_near(config, int(j))) for j in k], dtype=bool)


def rollin_reset(env: HandoverEnv, config: Config, seed: int, k: int) -> np.ndarray:
    """Roll-in k's s_0: Δ's start of ``seed``, its lateral offset redrawn in ±``config.rollin_lateral`` (from
    the same seed) when the roll-in is wide (``is_wide``), or its distance redrawn in [``NEAR_MIN``,
    ``config.near_distance``] when it is near (``is_near``)."""
    if not is_wide(config, k):
        return env.reset(seed=seed)[0]
    if is_near(config, k):
        distance = lateral_rng(seed).uniform(NEAR_MIN, config.near_distance)
        return env.reset(seed=seed, options={"distance": float(distance)})[0]
    lateral = lateral_rng(seed).uniform(-1.0, 1.0) * config.rollin_lateral
    return env.reset(seed=seed, options={"lateral": float(lateral)})[0]


def rollin(env: HandoverEnv, policy, config: Config, watch: Watch) -> list[tuple[int, object]]:
    """``(t, snapshot of s_t)`` for each roll-in step t (``rollin_times``) along the roll-ins of π̃_{i-1} in iteration
    ``watch.iteration``; the observer gets each step with the env at s_t. An episode that ends restarts from Δ
    (a seed drawn from the roll-in stream)."""
    i = watch.iteration
    rng = rollin_rng(config.seed, i)
    starts = []
    for k in range(config.rollins):
        obs = rollin_reset(env, config, start_seed(config.seed, i, k), k)
        for t in rollin_times(config, k):
            action = sample(policy, obs, rng)
            obs, reward, terminated, truncated, _ = env.step(action)
            watch.rollin_step(t=t, features=obs, action=action, reward=reward)
            if terminated or truncated:
                obs = rollin_reset(env, config, int(rng.integers(1 << 31)), k)
            starts.append((t, env.get_state()))
    return starts


def guided_rollin(task: SearchTask, k: int) -> list[tuple]:
    """Roll-in k of iteration i with the search inside it (``rollin_expert`` = β > 0): the step from s_{t-1}
    takes the search's a*_1 at s_{t-1} with probability β, else π̃_{i-1}'s sample (DAgger's mixture policy
    π̃ = β π* + (1 − β) π̂). Its own Generator, so the roll-ins run in any order on any worker.
    Returns ``(t, snapshot, s_t, action, reward, search result)`` per step."""
    config, i, policy = task.config, task.iteration, task.policy
    perturbation = rollin_perturbation(config, k)
    env = PerturbedEnv(config.make_env(), perturbation) if perturbation.active else search_env(config)
    sim = HandoverSimulator(env.unwrapped)  # the searches see the true state of this roll-in's world
    rng = rollin_rng(config.seed, i, k)
    obs = rollin_reset(env, config, start_seed(config.seed, i, k), k)
    steps, result = [], None
    for t in rollin_times(config, k):
        action = sample(policy, obs, rng)
        if result is not None and len(result.actions) and rng.random() < config.rollin_expert:
            action = int(result.actions[0])
        obs, reward, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            obs = rollin_reset(env, config, int(rng.integers(1 << 31)), k)
        snapshot = env.unwrapped.get_state()
        result = search_state(
            sim, config, task.algorithm, task.theta, iteration=i, t=t, policy=policy, record_trace=task.record_trace
        )
        env.unwrapped.set_state(snapshot)
        steps.append((t, snapshot, obs, action, reward, result))
    if perturbation.active:
        env.close()
    return steps


SENSING = (*GROUPS["sensing"], "action_repeat")
"""The factors ``Config.rollin_noise`` = "realistic" turns on in the roll-ins: what π̃ sees, and late commands."""
WORLD = tuple(f for f in FACTORS if f not in SENSING)
"""The factors ``Config.rollin_world`` = "randomised" draws per roll-in episode: dynamics, partner, start
("partner": ``GROUPS["partner"]`` alone)."""


ROLLIN_WORLD_FACTORS = {
    "nominal": (),
    "randomised": WORLD,
    "partner": GROUPS["partner"],
    "ball_height": ("ball_height",),
}
"""The factors each ``Config.rollin_world`` draws per roll-in episode."""


def in_rollin_world(config: Config, k: int) -> bool:
    """Whether roll-in k runs in ``config.rollin_world`` (its share ``rollin_world_share``) rather than nominally."""
    share = config.rollin_world_share
    return int((k + 1) * share) > int(k * share)


def rollin_perturbation(config: Config, k: int) -> Perturbation:
    """The perturbation of guided roll-in k's world and of π̃'s view of it: the realistic level (``LEVELS``) of
    ``SENSING`` with ``config.rollin_noise`` and of ``ROLLIN_WORLD_FACTORS[config.rollin_world]`` (times
    ``config.rollin_world_scale``) when roll-in k is one of the world's share (``in_rollin_world``)."""
    world = ROLLIN_WORLD_FACTORS[config.rollin_world] if in_rollin_world(config, k) else ()
    sensing = SENSING if config.rollin_noise == "realistic" else ()
    levels = {f: LEVELS[f].realistic for f in sensing}
    levels.update({f: LEVELS[f].realistic * config.rollin_world_scale for f in world})
    return Perturbation(**levels)
