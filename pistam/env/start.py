"""Δ, the start distribution of the handover task (paper Sec. V-B), and the reset options that fix a start."""

from __future__ import annotations

from typing import Any

import numpy as np

START_DISTANCE = (0.45, 0.60)
"""Δ: the robot starts this far (m) in front of the ball (paper Sec. V-B)."""
START_LATERAL = 0.05
"""Δ: lateral offset (m) drawn in ±START_LATERAL."""
START_HEADING = np.deg2rad(10.0)
"""Δ: heading offset (rad) drawn in ±START_HEADING."""
RESET_RANGES = {"distance": (0.05, 1.5), "lateral": (-0.5, 0.5), "heading": (-np.pi, np.pi)}
"""Allowed values (m, m, rad) of the reset options that fix a start; outside them the world is not modelled."""


def _option(options: dict, name: str, default: float, bounds: tuple[float, float]) -> float:
    """A numeric reset option (or ``default``), refused unless finite and within ``bounds``."""
    value = options.get(name, default)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"reset option {name} must be a number, got {value!r}")
    if not bounds[0] <= float(value) <= bounds[1]:  # NaN fails this too
        raise ValueError(f"reset option {name} must be finite and in [{bounds[0]:g}, {bounds[1]:g}], got {value!r}")
    return float(value)


def draw_start(
    rng: np.random.Generator, options: dict[str, Any] | None, stationary: float
) -> tuple[float, float, float, bool]:
    """``(distance, lateral, heading, attention)`` of a start from Δ, each fixed by ``options`` where given.

    Four values are drawn from ``rng`` on every call, whatever ``options`` fix (distance, lateral offset, heading
    offset, then attention with probability ``stationary``), so the env's random stream advances identically.
    """
    options = dict(options or {})
    unknown = set(options) - {"distance", "lateral", "heading", "attention"}
    if unknown:
        raise ValueError(f"unknown reset options {sorted(unknown)}; use distance, lateral, heading, attention")
    draws = (
        rng.uniform(*START_DISTANCE),
        rng.uniform(-START_LATERAL, START_LATERAL),
        rng.uniform(-START_HEADING, START_HEADING),
        rng.random(),
    )
    distance = _option(options, "distance", draws[0], RESET_RANGES["distance"])
    lateral = _option(options, "lateral", draws[1], RESET_RANGES["lateral"])
    heading = _option(options, "heading", draws[2], RESET_RANGES["heading"])
    attention = options.get("attention", draws[3] < stationary)
    if not isinstance(attention, (bool, np.bool_)):
        raise ValueError(f"reset option attention must be True or False, got {attention!r}")
    return distance, lateral, heading, bool(attention)
