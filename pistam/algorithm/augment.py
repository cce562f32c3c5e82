"""π's training pairs augmented for the reality gap (``Config.augment_noise``, ``Config.augment_latency``).

- ``latency_pairs``: along each search's best path the dataset holds (s_h, a*_h), h = 1…H, of one (iteration, t).
  Under k steps of latency the policy sees s_h when the robot is already at s_{h+k}, so the pair
  (s_h, a*_{h+k}) is what it should learn there. Pairs whose partner row was dropped by aggregation are skipped.
- ``noisy_copies``: copies of the pairs with the realistic Gaussian sensor noise of
  ``pistam.env.perturbations.LEVELS`` added, as ``PerturbedEnv`` adds it to an observation: positions, angles and
  the ball's estimates everywhere, (u, v) of a camera only where it sees the ball; bits are left alone.

θ (Eq. 3) is never augmented: the search asks it about true states.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pistam.env.features import OUT_OF_VIEW
from pistam.env.handover import OBS_BOUND
from pistam.env.perturbations import CAMERA_FEATURES, LEVELS, NOISE_FEATURES

SEARCH_KEY = ("iteration", "t")
"""The columns that name one search's pairs in D."""


def latency_pairs(dataset: pd.DataFrame, rows: np.ndarray, steps: int, features: list[str]):
    """``(x, y)``: (s_h, a*_{h+steps}) for every row of ``dataset[rows]`` whose search also kept h + ``steps``."""
    if steps < 1:
        raise ValueError(f"steps must be ≥ 1, got {steps}")
    missing = [c for c in (*SEARCH_KEY, "h") if c not in dataset.columns]
    if missing:
        raise ValueError(f"latency pairs need D's columns {missing} (the searched pairs' iteration, t and h)")
    chosen = dataset.loc[rows, [*SEARCH_KEY, "h", *features, "action"]]
    later = chosen.loc[:, [*SEARCH_KEY, "h", "action"]].assign(h=chosen["h"] - steps)
    paired = chosen.drop(columns="action").merge(later, on=[*SEARCH_KEY, "h"], how="inner", sort=False)
    return paired.loc[:, features].to_numpy(dtype=float), paired["action"].to_numpy(dtype=np.int64)


def noisy_copies(x: np.ndarray, copies: int, rng: np.random.Generator) -> np.ndarray:
    """``copies`` × len(x) rows: each copy of ``x`` with its own draw of the realistic sensor noise."""
    x = np.asarray(x, dtype=float)
    if copies < 0:
        raise ValueError(f"copies must be ≥ 0, got {copies}")
    out = np.tile(x, (copies, 1))
    for name, idx in NOISE_FEATURES.items():
        out[:, idx] += LEVELS[name].realistic * rng.standard_normal((len(out), len(idx)))
    sigma = LEVELS["image_noise"].realistic
    for camera in CAMERA_FEATURES:
        seen = out[:, camera[2]] > 0.5
        image = out[np.ix_(seen, camera[:2])] + sigma * rng.standard_normal((int(seen.sum()), 2))
        out[np.ix_(seen, camera[:2])] = np.clip(image, -OUT_OF_VIEW, OUT_OF_VIEW)
    return np.clip(out, -OBS_BOUND, OBS_BOUND)


def augmented(x: np.ndarray, y: np.ndarray, dataset: pd.DataFrame, searched: np.ndarray, features: list[str], *,
              latency: int, noise: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """π's pairs ``(x, y)``, then (``latency`` > 0) the latency pairs of the ``searched`` rows of ``dataset``, then
    ``noise`` noisy copies of all; ``(x, y)`` themselves when both are 0."""
    if latency and searched.any():  # D0 alone (π_0) has no searches
        lx, ly = latency_pairs(dataset, searched, latency, features)
        x, y = np.concatenate([x, lx]), np.concatenate([y, ly])
    if noise:
        x, y = np.concatenate([x, noisy_copies(x, noise, rng)]), np.concatenate([y, np.tile(y, noise)])
    return x, y
