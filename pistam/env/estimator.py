"""A sensor filter: the robot fuses what it sees with what its own commands predict.

``Estimator`` wraps a controller. Every noisy feature j gets a scalar Kalman filter whose process model is the
robot's odometry (``pistam.env.odometry``): between two observations the state moves by the expected change of
the command executed between them (``Odometry.deltas``) with variance ``Odometry.residual`` (how far real changes
fall from that expectation), and each observation measures it with the sensor's variance R_j, the square of the
perturbation's noise level for that feature (``sensor_variance``: what a robot knows from its sensors' data):

    predict   x⁻ = x + Δ[a],      P⁻ = P + Q_j
    correct   K = P⁻ / (P⁻ + R_j),   x = x⁻ + K (z − x⁻),   P = (1 − K) P⁻

The first observation starts the estimate (P = R_j). A feature whose R_j is 0 is passed through untouched, so in a
world without sensor noise the controller sees its observation, bit for bit. With an observation latency of k
steps, observation t is of the state k steps ago: the command between it and the one before was sent k + 1 steps
ago, and between the first k + 1 observations (the start, repeated) nothing moves. Estimates stay within
±``OBS_BOUND``. The ball's image coordinates, the bits and the attention are never filtered.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import numpy as np

from pistam.env.actions import N_ACTIONS
from pistam.env.features import N_FEATURES
from pistam.env.handover import OBS_BOUND
from pistam.env.odometry import Odometry, checked_latency
from pistam.env.perturbations import NOISE_FEATURES, Perturbation

FILTERED: dict[str, tuple[str, ...]] = {"ball": ("ball_noise",), "all": tuple(NOISE_FEATURES)}
"""The noise factors whose features each ``Config.sensor_filter`` filters: "ball" the ball's estimates alone
(its position, distance and grasp distances, read from the ball's apparent size), "all" every noisy feature."""


def sensor_variance(perturbation: Perturbation, factors: tuple[str, ...] = FILTERED["all"]) -> np.ndarray:
    """(N_FEATURES,): each feature's noise variance under ``perturbation`` from the noise factors ``factors`` (0
    where none of them reaches it)."""
    variance = np.zeros(N_FEATURES)
    for name in factors:
        idx = NOISE_FEATURES[name]
        variance[idx] = float(getattr(perturbation, name)) ** 2
    return variance


class Estimator:
    """``act`` acting on the filtered state (module docstring). One estimator serves one trial."""

    def __init__(
        self, act: Callable[[np.ndarray], int], odometry: Odometry, noise: np.ndarray, latency: int = 0
    ) -> None:
        latency = checked_latency(latency)
        if odometry.deltas.shape != (N_ACTIONS, N_FEATURES) or odometry.residual.shape != (N_FEATURES,):
            raise ValueError(f"odometry must hold ({N_ACTIONS}, {N_FEATURES}) deltas and ({N_FEATURES},) residuals, "
                             f"got {odometry.deltas.shape} and {odometry.residual.shape}")  # fmt: skip
        noise = np.asarray(noise, dtype=float)
        if noise.shape != (N_FEATURES,) or not (np.isfinite(noise).all() and (noise >= 0).all()):
            raise ValueError(f"noise must be ({N_FEATURES},) variances ≥ 0, got {noise!r}")
        self.act, self.odometry, self.noise = act, odometry, noise
        self.filtered = noise > 0
        self.sent: deque[int] = deque(maxlen=latency + 1)
        """The commands sent, the last latency + 1; the oldest moved the world between the last two observations."""
        self.estimate: np.ndarray | None = None
        self.variance: np.ndarray | None = None

    def update(self, obs: np.ndarray) -> np.ndarray:
        """The estimate after observation ``obs``: its noisy features filtered, every other one ``obs``'s own."""
        f, estimate = self.filtered, obs.copy()
        if self.estimate is None:
            self.variance = self.noise.copy()  # the first observation starts the estimate: P = R
        else:
            prior, prior_variance = self.estimate[f], self.variance[f]
            if len(self.sent) == self.sent.maxlen:  # the world moved between the last two observations
                prior = prior + self.odometry.deltas[self.sent[0], f]
                prior_variance = prior_variance + self.odometry.residual[f]
            gain = prior_variance / (prior_variance + self.noise[f])
            estimate[f] = np.clip(prior + gain * (obs[f] - prior), -OBS_BOUND, OBS_BOUND)
            self.variance[f] = (1.0 - gain) * prior_variance
        self.estimate = estimate
        return estimate.copy()

    def __call__(self, obs: np.ndarray) -> int:
        action = int(self.act(self.update(obs)))
        self.sent.append(action)
        return action
