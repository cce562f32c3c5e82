"""The reward R(s) of the handover task (paper Sec. V-A): its weights and its terms from the state vector."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pistam.env.features import FEATURE_INDEX
from pistam.env.scalar import clip

GRASP_RADIUS = 0.035
"""A closed hand holds the ball only if its grasp point is within this distance (m) of the ball's centre."""
_CAMERAS = tuple(tuple(FEATURE_INDEX[f"{c}_{k}"] for k in ("visible", "u", "v")) for c in ("top", "bottom"))
_HANDS = tuple((FEATURE_INDEX[f"{s}hand_closed"], FEATURE_INDEX[f"{s}hand_ball_dist"]) for s in "lr")
_SQRT2 = math.sqrt(2)


@dataclass(frozen=True)
class RewardWeights:
    """The terms of R(s) (paper Sec. V-A); see ``HandoverEnv``'s docstring for the formula."""

    distance: float = 0.7
    """Weight of the distance term exp(−d / distance_scale)."""
    centring: float = 0.3
    """Weight of the ball's centring in the better camera."""
    distance_scale: float = 0.25
    """Length scale (m) of the distance term."""
    early_factor: float = 0.5
    """R is multiplied by this while a hand is closed away from the ball."""

    def __post_init__(self) -> None:
        for name in ("distance", "centring", "distance_scale", "early_factor"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0):
                raise ValueError(f"RewardWeights.{name} must be a finite number >= 0, got {value!r}")
        if self.distance + self.centring > 1 + 1e-12 or self.early_factor > 1 or self.distance_scale == 0:
            raise ValueError(
                "RewardWeights need distance + centring <= 1, early_factor <= 1 and distance_scale > 0 "
                f"so that R stays in [0, 1]; got {self}"
            )


def reward_terms(features: np.ndarray, weights: RewardWeights, *, success: bool) -> dict[str, float]:
    """R(s) and its terms: ``reward``, ``reward_distance`` (exp(−d/scale)), ``reward_centring`` (max_k c_k),
    ``early_close`` (1.0 while a hand is closed away from the ball); R = 1 once the handover is a ``success``.

    The formula is in ``HandoverEnv``'s docstring."""
    f, w = features, weights
    dist = min(f[_HANDS[0][1]], f[_HANDS[1][1]])
    centring = max(f[visible] * (1.0 - np.hypot(f[u], f[v]) / _SQRT2) for visible, u, v in _CAMERAS)
    early = any(f[closed] > 0.5 and f[hand_dist] >= GRASP_RADIUS for closed, hand_dist in _HANDS)
    near = float(np.exp(-dist / w.distance_scale))
    centring = max(float(centring), 0.0)
    value = (w.distance * near + w.centring * centring) * (w.early_factor if early else 1.0)
    value = 1.0 if success else clip(value, 0.0, 1.0)
    return {"reward": value, "reward_distance": near, "reward_centring": centring, "early_close": float(early)}
