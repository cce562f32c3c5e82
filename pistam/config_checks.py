"""The numeric bounds of ``pistam.config.Config``'s fields and their check (the string fields' choices are in
``pistam.config``). Data and one function: this module imports nothing of pistam."""

from __future__ import annotations

import math
from collections.abc import Iterator

INT_BOUNDS: dict[str, tuple[int, int]] = {
    "seed": (0, 2**63 - 1),
    "trial_seed": (0, 2**63 - 1),
    "iterations": (1, 100),
    "rollin_steps": (1, 10_000),
    "rollins": (1, 1_000),
    "horizon": (1, 20),
    "simulations_per_legal": (1, 1_000),
    "d0_per_action": (1, 10_000),
    "d0_walk": (0, 1_000),
    "trials": (1, 10_000),
    "trial_steps": (1, 10_000),
    "k_max": (1, 50),
    "policy_k_max": (1, 50),
    "max_steps": (1, 100_000),
    "afforded_top": (0, 27),
    "physics_substeps": (1, 1_000),
    "rollins_near": (0, 1_000),
    "augment_noise": (0, 20),
    "augment_latency": (0, 19),
}
"""Integer fields and their inclusive bounds. The upper bounds keep a run feasible on one machine (a k_max of
10⁶ asks for hundreds of GiB; 10⁹ roll-in steps for thousands of hours)."""

FLOAT_BOUNDS: dict[str, tuple[float, float]] = {
    "rollin_expert": (0.0, 1.0),
    "epsilon": (0.0, 1.0),
    "exploration": (0.0, 100.0),
    "label_tolerance": (0.0, 1.0),
    "final_exploration": (0.0, 100.0),
    "rho": (0.0, 1_000.0),
    "reg_covar": (0.0, 100.0),
    "theta_shrinkage": (0.0, 10_000.0),
    "policy_reg_covar": (0.0, 100.0),
    "present_reach": (0.0, 0.3),
    "rollin_lateral": (0.0, 0.5),
    "near_distance": (0.10, 0.60),
    "epsilon_inactive": (0.0, 1.0),
    "physics_timestep": (1e-4, 0.01),
}
"""Float fields (bools and strings refused) and their inclusive bounds; ``final_exploration``,
``rollin_lateral`` and ``epsilon_inactive`` may be None."""

OPTIONAL = ("final_exploration", "rollin_lateral", "epsilon_inactive")
"""The float fields that may be None."""


def numeric_errors(config: object) -> Iterator[tuple[str, str]]:
    """(field, rule) for every numeric field of ``config`` outside ``INT_BOUNDS`` / ``FLOAT_BOUNDS``."""
    for name, (low, high) in INT_BOUNDS.items():
        value = getattr(config, name)
        if not (isinstance(value, int) and not isinstance(value, bool) and low <= value <= high):
            yield name, f"an int in [{low}, {high}]"
    for name, (low, high) in FLOAT_BOUNDS.items():
        value = getattr(config, name)
        if name in OPTIONAL and value is None:
            continue
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if not (ok and low <= value <= high):
            yield name, f"a finite number in [{low}, {high}]"
