"""What the paper says of every run setting, in one table: the paper's value (or that it is silent), the study
page that measures the setting, and why the default departs from the paper where it does.

``pistam.config`` builds ``Config.paper()`` and ``deviations()`` from ``SETTINGS``, and each field's docstring
states the same paper value and study page (``tests/test_presets.py`` holds them to this table). The study pages
are ``docs/studies/<slug>.md``. This module imports nothing of pistam: it is data.
"""

from __future__ import annotations

from typing import NamedTuple


class _Silent:
    """The paper gives no value for the setting."""

    def __repr__(self) -> str:
        return "SILENT"


SILENT = _Silent()
"""``Setting.paper`` of a field the paper gives no value for: ``Config.paper()`` keeps the default there."""


class Setting(NamedTuple):
    """One config field as the paper has it."""

    paper: object = SILENT
    """The paper's value (``SILENT``: the paper gives none)."""
    study: str = ""
    """The slug of the study page that measures the field (``docs/studies/<slug>.md``; "" for none)."""
    why: str = ""
    """Why the default departs from ``paper``, in a few words ("" where it does not)."""


SETTINGS: dict[str, Setting] = {
    "seed": Setting(),
    "iterations": Setting(3),
    "rollin_steps": Setting(study="rollins"),
    "rollins": Setting(1, "rollins", "one roll-in labels too few states near the ball"),
    "horizon": Setting(4, "search-budget"),
    "epsilon": Setting(0.3, "epsilon-schedule"),
    "epsilon_schedule": Setting("constant", "epsilon-schedule", "θ_0 of random labels prunes blindly at i = 1"),
    "epsilon_inactive": Setting(None, "epsilon-inactive"),
    "afforded_top": Setting(0, "afforded-top", "Eq. 2 alone leaves about one action legal"),
    "exploration": Setting(study="search-budget"),
    "final_exploration": Setting(None, "search-budget", "Eq. 1's bonus picks the edge to explore, not the best"),
    "simulations_per_legal": Setting(study="search-budget"),
    "rollout": Setting("random", "rollout", "random rollouts drown the value differences of siblings"),
    "label_tolerance": Setting(0.0, "search-budget"),
    "rho": Setting(),
    "d0_per_action": Setting(),
    "d0_walk": Setting(),
    "prior": Setting("random", "unseen_seeds", "no roll-in state of iteration 1 can close: θ_1 has no close"),
    "backup": Setting("final", "search-budget", "final rewards tie every order of a window's actions"),
    "value": Setting("average", "search-budget", "the simulator is deterministic: the best window is exact"),
    "policy": Setting("gmm-raw", "policy-classifier", "trees follow the search's thresholds; Gaussians blur them"),
    "class_weight": Setting("none", "policy-classifier"),
    "policy_data": Setting("all", "policy-data", "D0's random labels sit where every trial starts"),
    "policy_prior": Setting(study="reality_gap_training"),
    "theta_data": Setting("all", "theta-data", "D0's random labels make every action afforded at Δ"),
    "mirror": Setting("none", "mirror", "one hand's closes teach the other hand's"),
    "affordance": Setting("likelihood", "afforded-top"),
    "rollin_expert": Setting(0.0, "rollin-expert", "roll-ins of a weak π_{i-1} seldom reach the ball"),
    "rollin_lateral": Setting(None, "rollins-wide", "starts from Δ never reach the left of the ball"),
    "rollins_wide": Setting(0, "rollins-wide", "wide starts label the heat-maps beside the ball"),
    "wide_steps": Setting(None, "rollins-wide", "a wide start's first steps hold its labels"),
    "rollins_near": Setting(0, "rollins-near", "near starts label head-up close to the ball"),
    "near_distance": Setting(study="rollins-near"),
    "rollin_noise": Setting("none", "reality_gap_training"),
    "rollin_world": Setting("nominal", "reality_gap_training", "all factors together cost more than each alone"),
    "rollin_world_share": Setting(study="reality_gap_training"),
    "rollin_world_scale": Setting(study="reality_gap_training"),
    "augment_noise": Setting(0, "reality_gap_training"),
    "augment_latency": Setting(0, "reality_gap_training"),
    "latency_compensation": Setting("none", "latency-compensation", "one step late, every controller loses handovers"),
    "sensor_filter": Setting("none", "sensor-filter", "noisy ball estimates cost reward under all factors"),
    "trials": Setting(10),
    "trial_steps": Setting(),
    "trial_seed": Setting(),
    "theta_encoding": Setting("raw", "policy-classifier", "raw bits make near-delta densities"),
    "k_max": Setting(),
    "policy_k_max": Setting(study="policy-classifier"),
    "reg_covar": Setting(),
    "theta_shrinkage": Setting(0.0, "theta-shrinkage", "rare actions get near-delta mixtures"),
    "policy_reg_covar": Setting(study="policy-classifier"),
    "policy_estimators": Setting(study="policy-classifier"),
    "policy_l2": Setting(study="reality_gap_training"),
    "max_steps": Setting(),
    "physics_timestep": Setting(study="physics"),
    "physics_substeps": Setting(study="physics"),
    "present_reach": Setting(0.0, "present-reach", "a still ball is reachable from a narrow band only"),
    "algorithms": Setting(("pistam", "baseline")),
    "record": Setting(),
    "extra": Setting(),
}
"""Every ``Config`` field, in declaration order, as the paper has it (Sec. III–V, Algorithm 1)."""


def paper_text(value: object) -> str:
    """How a field's docstring writes the paper's value: ``silent``, a string in double quotes, or the value."""
    if value is SILENT:
        return "silent"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, tuple):
        return "(" + ", ".join(paper_text(v) for v in value) + ")"
    return repr(value)


def study_page(slug: str) -> str:
    """The path of a study page in the repository (``docs/studies/<slug>.md``; "" for no slug)."""
    return f"docs/studies/{slug}.md" if slug else ""
