"""The state as the policy sees it: continuous features without wrap-around or sentinels, and the bits apart.

The 36 raw features (``pistam.env.features``) are what the paper lists, but four kinds of them are hard on a
Gaussian classifier: binary features (hands closed, attention, the cameras' ``visible`` bits) modelled as
Gaussians with a tiny variance turn every density into a near-delta; the image coordinates of a ball out of
view are clipped or a sentinel; the hand orientations and the base's world position repeat what the other
features say. ``encode`` keeps what decides an action, as continuous quantities:

| encoded feature | from |
|---|---|
| ``ball_x, ball_y, ball_z, ball_dist, ball_bearing`` | the ball in the base frame |
| ``{l,r}_dx, {l,r}_dy, {l,r}_dz, {l,r}hand_ball_dist`` | ball minus grasp point, each hand (base frame) |
| ``head_yaw, head_pitch`` | the head joints |
| ``gaze_azimuth, gaze_elevation`` | the ball's direction from the top camera relative to the head (rad) |

The gaze angles carry what (u, v) of both cameras encode, but are defined everywhere, in view or not.

and the bits ``lhand_closed, rhand_closed, attention`` as 0/1 (``BITS``), which ``GMMPolicy`` models with a
Bernoulli factor per class instead of a Gaussian.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import validate_data

from pistam.env.features import FEATURE_INDEX, N_FEATURES

CONTINUOUS = (
    "ball_x",
    "ball_y",
    "ball_z",
    "ball_dist",
    "ball_bearing",
    "l_dx",
    "l_dy",
    "l_dz",
    "lhand_ball_dist",
    "r_dx",
    "r_dy",
    "r_dz",
    "rhand_ball_dist",
    "head_yaw",
    "head_pitch",
    "gaze_azimuth",
    "gaze_elevation",
)
BITS = ("lhand_closed", "rhand_closed", "attention")
ENCODED_NAMES: tuple[str, ...] = (*CONTINUOUS, *BITS)
"""Column names of ``encode``'s output: the continuous features, then the bits."""
BIT_COLUMNS = tuple(range(len(CONTINUOUS), len(ENCODED_NAMES)))
"""Indices of the bits in ``encode``'s output."""


def encode(x: np.ndarray) -> np.ndarray:
    """``(n, 36)`` raw states → ``(n, 20)`` encoded states (``ENCODED_NAMES``)."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != N_FEATURES:
        raise ValueError(f"encode needs raw states of shape (n, {N_FEATURES}), got {x.shape}")
    col = {name: x[:, i] for name, i in FEATURE_INDEX.items()}
    out = np.empty((len(x), len(ENCODED_NAMES)))
    out[:, 0] = col["ball_x"]
    out[:, 1] = col["ball_y"]
    out[:, 2] = col["ball_z"]
    out[:, 3] = col["ball_dist"]
    out[:, 4] = col["ball_bearing"]
    for k, side in enumerate(("l", "r")):
        out[:, 5 + 4 * k] = col["ball_x"] - col[f"{side}hand_x"]
        out[:, 6 + 4 * k] = col["ball_y"] - col[f"{side}hand_y"]
        out[:, 7 + 4 * k] = col["ball_z"] - col[f"{side}hand_z"]
        out[:, 8 + 4 * k] = col[f"{side}hand_ball_dist"]
    out[:, 13] = col["head_yaw"]
    out[:, 14] = col["head_pitch"]
    dx, dy, dz = col["ball_x"] - col["head_x"], col["ball_y"] - col["head_y"], col["ball_z"] - col["head_z"]
    out[:, 15] = np.angle(np.exp(1j * (np.arctan2(dy, dx) - col["head_yaw"])))  # wrapped to (-π, π]
    out[:, 16] = np.arctan2(dz, np.hypot(dx, dy)) + col["head_pitch"]  # pitch down is positive
    out[:, 17] = col["lhand_closed"]
    out[:, 18] = col["rhand_closed"]
    out[:, 19] = col["attention"]
    return out


class HandoverEncoding(TransformerMixin, BaseEstimator):
    """``encode`` as a scikit-learn transformer (stateless), the first step of the classifier pipelines."""

    def fit(self, X, y=None):
        validate_data(self, X, dtype=np.float64)
        return self

    def transform(self, X):
        return encode(X)

    def get_feature_names_out(self, input_features=None):
        return np.asarray(ENCODED_NAMES, dtype=object)


def split(x: np.ndarray, encoding: str = "handover") -> tuple[np.ndarray, np.ndarray]:
    """Raw states ``(n, 36)`` → (continuous ``(n, 17)`` floats, bits ``(n, 3)`` 0/1 ints) of ``encode``.

    With ``encoding`` "raw" (``pistam.config_checks.ENCODINGS``) the states are returned as they are, with no bits."""
    if encoding == "raw":
        return x, np.zeros((len(x), 0), dtype=np.int64)
    z = encode(x)
    columns = np.asarray(BIT_COLUMNS)
    return np.delete(z, columns, axis=1), (z[:, columns] > 0.5).astype(np.int64)


def bernoulli_log_p(bits: np.ndarray, labels: np.ndarray, n_classes: int, *, smoothing: float) -> np.ndarray:
    """``(C, B, 2)`` log probability of each bit being 0 / 1 per class, with additive ``smoothing``.

    ``bits (n, B)`` 0/1 ints, ``labels (n,)`` ints in ``[0, C)``: ``p(b_j = 1 | c) = (ones + α) / (n_c + 2α)``.
    """
    ones = np.zeros((n_classes, bits.shape[1]))
    np.add.at(ones, labels, bits)
    counts = np.bincount(labels, minlength=n_classes)[:, None]
    p_one = (ones + smoothing) / (counts + 2.0 * smoothing)
    return np.log(np.stack([1.0 - p_one, p_one], axis=-1))


def bernoulli_log_likelihood(log_p: np.ndarray, bits: np.ndarray) -> np.ndarray:
    """``(n, C)`` summed log Bernoulli factors of ``bits (n, B)`` under ``log_p (C, B, 2)``."""
    out = np.zeros((len(bits), log_p.shape[0]))
    for j in range(bits.shape[1]):
        out += log_p[:, j, :].T[bits[:, j]]
    return out
