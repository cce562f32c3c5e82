"""What ``pistam.config.Config``'s fields may hold: the string fields' choices, the numeric fields' bounds, and
their checks. Data and two functions: this module imports nothing of pistam."""

from __future__ import annotations

import math
from collections.abc import Iterator

PRIORS = ("random", "eye_contact", "demonstrations")
ROLLOUTS = ("random", "null", "policy")
BACKUPS = ("final", "mean")
"""What UCT backs up (``Config.backup``)."""
VALUES = ("average", "best")
"""The V of Eq. 1 (``Config.value``)."""
ENCODINGS = ("raw", "handover")
"""How θ and the GMM policy see the state: "raw" (every raw feature, no encoding) or "handover"
(``pistam.models.encoding``)."""
GMM_ENCODINGS = {"gmm": "handover", "gmm-raw": "raw"}
"""The encoding of each GMM policy name."""
POLICIES = (*GMM_ENCODINGS, "random_forest", "hist_gradient_boosting")
ALGORITHMS = ("pistam", "baseline")
CLASS_WEIGHTS = ("none", "balanced")
"""How π weighs the labels (``Config.class_weight``)."""
DATA_CHOICES = ("all", "searched")
POLICY_DATA_CHOICES = (*DATA_CHOICES, "delta", "delta_near")
AFFORDANCES = ("likelihood", "joint")
EPSILON_SCHEDULES = ("constant", "decay", "all-first")
MIRRORS = ("none", "theta", "policy", "both")
ROLLIN_NOISES = ("none", "realistic")
ROLLIN_WORLDS = ("nominal", "randomised", "partner", "ball_height")
LATENCY_COMPENSATIONS = ("none", "odometry")
SENSOR_FILTERS = ("none", "ball", "all")
CHOICES: dict[str, tuple[str, ...]] = {
    "prior": PRIORS,
    "policy_data": POLICY_DATA_CHOICES,
    "theta_data": DATA_CHOICES,
    "rollout": ROLLOUTS,
    "backup": BACKUPS,
    "value": VALUES,
    "theta_encoding": ENCODINGS,
    "policy": POLICIES,
    "class_weight": CLASS_WEIGHTS,
    "affordance": AFFORDANCES,
    "epsilon_schedule": EPSILON_SCHEDULES,
    "mirror": MIRRORS,
    "rollin_noise": ROLLIN_NOISES,
    "rollin_world": ROLLIN_WORLDS,
    "latency_compensation": LATENCY_COMPENSATIONS,
    "sensor_filter": SENSOR_FILTERS,
}
"""String fields and their allowed values."""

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
    "policy_estimators": (1, 10_000),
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
    "rollin_world_share": (0.0, 1.0),
    "rollin_world_scale": (0.0, 2.0),
    "epsilon": (0.0, 1.0),
    "exploration": (0.0, 100.0),
    "label_tolerance": (0.0, 1.0),
    "final_exploration": (0.0, 100.0),
    "rho": (0.0, 1_000.0),
    "reg_covar": (0.0, 100.0),
    "theta_shrinkage": (0.0, 10_000.0),
    "policy_reg_covar": (0.0, 100.0),
    "policy_l2": (0.0, 1_000.0),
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


def string_errors(config: object) -> Iterator[tuple[str, str]]:
    """(field, rule) for every string field of ``config`` not among its ``CHOICES``."""
    for name, choices in CHOICES.items():
        value = getattr(config, name)
        if not (isinstance(value, str) and value in choices):
            yield name, f"one of {choices}"
