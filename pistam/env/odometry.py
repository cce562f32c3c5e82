"""Latency compensation: the robot rolls a late observation forward with the commands it sent since.

A camera frame carries its timestamp, so a robot knows how old the state it sees is; it also knows which actions
it commanded since then. ``Compensator`` wraps a controller: with an observation ``age`` steps old, it adds the
expected change of the state under each of the last ``age`` commands (a Smith predictor whose model is the
robot's own odometry) and lets the controller act on that prediction. With age 0 it passes the observation
through unchanged, so in a world without latency the controller is the same, bit for bit.

The expected change of each action is ``measure_deltas``: the per-feature median of s' − s over the transitions
of clean trials of the scripted controller, with a share of random actions so that every action is taken, from
starts drawn by a generator of its own (``pistam.seeds.odometry_rng``). The attention bit has median change 0, so
the prediction keeps its last observed value; the ball's typical motion while the human presents it is part of
every action's median. A camera's image coordinates stay within ±``OUT_OF_VIEW`` and its visible bit is read from
them as ``features.project`` does; a camera that reads the no-image sentinel (the ball behind it, or missed) keeps
it. The hands' bits stay in [0, 1].
"""

from __future__ import annotations

import numbers
from collections import deque
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from pistam.env.actions import N_ACTIONS
from pistam.env.features import FEATURE_INDEX, OUT_OF_VIEW
from pistam.env.handover import OBS_BOUND, HandoverEnv
from pistam.env.scripted import scripted_action

ODOMETRY_TRIALS = 40
"""Clean trials whose transitions ``measure_deltas`` takes the medians over."""
EXPLORE = 0.3
"""Share of ``measure_deltas``' steps that take a uniformly random action instead of the scripted one."""
_CAMERAS = tuple(
    (np.array([FEATURE_INDEX[f"{c}_u"], FEATURE_INDEX[f"{c}_v"]]), FEATURE_INDEX[f"{c}_visible"])
    for c in ("top", "bottom")
)
_HANDS = np.array([FEATURE_INDEX["lhand_closed"], FEATURE_INDEX["rhand_closed"]])


class Odometry(NamedTuple):
    """What the robot expects of its commands, measured by ``measure_odometry``."""

    deltas: np.ndarray
    """(N_ACTIONS, N_FEATURES): the median change of each feature under each action (zeros for one never taken)."""
    residual: np.ndarray
    """(N_FEATURES,): the mean square of s' − s − deltas[a] over the same transitions (``pistam.env.estimator``'s
    process variance)."""


def measure_odometry(
    env: HandoverEnv, rng: np.random.Generator, *, trials: int = ODOMETRY_TRIALS, steps: int = 60
) -> Odometry:
    """The median change of each feature under each action (module docstring) and the mean square of what the
    medians leave unexplained, from ``trials`` starts and random actions drawn from ``rng``."""
    starts = rng.integers(2**31, size=trials)
    before, actions, after = [], [], []
    for seed in starts:
        obs, _ = env.reset(seed=int(seed))
        for _ in range(steps):
            explore = rng.random() < EXPLORE
            action = int(rng.integers(N_ACTIONS)) if explore else scripted_action(obs)
            new, _, terminated, truncated, _ = env.step(action)
            before.append(obs)
            actions.append(action)
            after.append(new)
            obs = new
            if terminated or truncated:
                break
    change, taken = np.asarray(after) - np.asarray(before), np.asarray(actions)
    deltas = np.zeros((N_ACTIONS, change.shape[1]))
    for action in np.unique(taken):
        deltas[action] = np.median(change[taken == action], axis=0)
    return Odometry(deltas, np.mean((change - deltas[taken]) ** 2, axis=0))


def measure_deltas(
    env: HandoverEnv, rng: np.random.Generator, *, trials: int = ODOMETRY_TRIALS, steps: int = 60
) -> np.ndarray:
    """(N_ACTIONS, N_FEATURES): ``measure_odometry``'s deltas alone."""
    return measure_odometry(env, rng, trials=trials, steps=steps).deltas


def checked_latency(latency) -> int:
    """``latency`` as an int, or one clear error when it is not a whole number of steps ≥ 0."""
    if isinstance(latency, bool) or not isinstance(latency, numbers.Integral) or latency < 0:
        raise ValueError(f"latency must be a whole number of steps ≥ 0, got {latency!r}")
    return int(latency)


class Compensator:
    """``act`` acting on the observation rolled forward by the commands sent since it was taken.

    ``latency`` is how many steps late the world delivers each observation (the first ones are the start's,
    so an observation's age is min(steps so far, latency)). One compensator serves one trial: make a new one
    for the next.
    """

    def __init__(self, act: Callable[[np.ndarray], int], deltas: np.ndarray, latency: int) -> None:
        latency = checked_latency(latency)
        if deltas.ndim != 2 or deltas.shape[0] != N_ACTIONS:
            raise ValueError(f"deltas must be (N_ACTIONS = {N_ACTIONS}, features), got shape {deltas.shape}")
        self.act, self.deltas, self.latency = act, deltas, latency
        self.sent: deque[int] = deque(maxlen=self.latency)
        """The last ``latency`` commands, oldest first."""

    def predict(self, obs: np.ndarray) -> np.ndarray:
        """The observation plus the expected change of every command sent since it was taken (module docstring:
        which features are predicted and within which bounds)."""
        if not self.sent:
            return obs
        predicted = np.clip(obs + self.deltas[list(self.sent)].sum(axis=0), -OBS_BOUND, OBS_BOUND)
        predicted[_HANDS] = np.clip(predicted[_HANDS], 0.0, 1.0)
        for uv, visible in _CAMERAS:
            if (obs[uv] == OUT_OF_VIEW).all() and obs[visible] < 0.5:  # behind the camera, or missed: no image
                predicted[uv], predicted[visible] = obs[uv], obs[visible]
                continue
            predicted[uv] = np.clip(predicted[uv], -OUT_OF_VIEW, OUT_OF_VIEW)
            predicted[visible] = float((np.abs(predicted[uv]) <= 1.0).all())  # as features.project has it
        return predicted

    def __call__(self, obs: np.ndarray) -> int:
        action = int(self.act(self.predict(obs)))
        if self.latency:
            self.sent.append(action)
        return action
