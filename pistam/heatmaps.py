"""Affordance heat-maps of the handover world: f_a over robot base positions, 5 cm cells (paper Fig. 6).

The reference state is the centre of Δ — the robot 52.5 cm in front of the ball, facing it, head and arms
at rest — with the base moved to each cell kinematically, so every feature that depends on the base
(ball position and bearing, grasp distances, the ball in the camera images) is that of a robot standing
there; the rest of the state (joint angles, hand states, attention) is held.
"""

from __future__ import annotations

import numpy as np

from pistam.env import HandoverEnv
from pistam.sta import HEATMAP_CELL, HEATMAP_EXTENT, HeatMap, Theta, affordance_grids

REFERENCE_START = {"distance": 0.525, "lateral": 0.0, "heading": 0.0}
"""The heat-maps' reference: the centre of the start distribution Δ."""


def reference_robot_states(xy: np.ndarray, *, attention: bool = True, env: HandoverEnv | None = None) -> np.ndarray:
    """(m, D) states of the reference robot with its base at ``xy`` (m, (m, 2), relative to the ball).

    Uses (and resets) ``env`` if given, else a private environment.
    """
    own = env is None
    env = env or HandoverEnv()
    env.reset(seed=0, options={**REFERENCE_START, "attention": attention})
    try:
        return env.features_with_base_at(xy)
    finally:
        if own:
            env.close()


def affordance_heatmaps(
    theta: Theta,
    *,
    attention: bool = True,
    env: HandoverEnv | None = None,
    extent=HEATMAP_EXTENT,
    cell: float = HEATMAP_CELL,
) -> list[HeatMap]:
    """One 5 cm heat-map per action for ``theta`` (index = action)."""
    return affordance_grids(
        theta, lambda xy: reference_robot_states(xy, attention=attention, env=env), extent=extent, cell=cell
    )


REACH_DISTANCE = 0.20
"""Base–ball distance (m) within which the presented ball is in arm's reach (the world's tests: 20–25 cm from
the ball's home, about 10–20 cm from where the partner presents it)."""
FAR_DISTANCE = 0.30
"""Base–ball distance (m) from which the robot should still walk forward (paper Sec. V-B)."""


STATEMENTS = (
    ("body_forward_far", "B-F", True),
    ("body_forward_near", "B-F", False),
    ("head_right_left", "H-R", True),
    ("head_up_close", "H-U", True),
)
"""The paper's heat-map statements (``paper_statements``): name, action, whether it should be afforded."""


def statement_regions(gx: np.ndarray, gy: np.ndarray) -> dict[str, np.ndarray]:
    """The cells of each statement (``paper_statements``) on a grid of base positions ``gx, gy`` (m, from the
    ball), as boolean masks by statement name."""
    distance, front = np.hypot(gx, gy), gx < 0
    return {
        "body_forward_far": front & (-gx >= FAR_DISTANCE) & (np.abs(gy) <= 0.10),
        "body_forward_near": front & (distance <= REACH_DISTANCE),
        "head_right_left": (gy >= 0.10) & (gx <= -0.15),
        "head_up_close": front & (distance <= REACH_DISTANCE + 0.05),
    }


def paper_statements(maps: list[HeatMap], action_names) -> list[dict]:
    """The three heat-map statements of paper Sec. V-B, as fractions of 5 cm cells where each holds.

    With log λ = max_a log f_a − log 2 per cell (Eq. 2), "afforded" means log f_a ≥ log λ:

    1. ``body_forward_far``: B-F is afforded where the base is ≥ ``FAR_DISTANCE`` in front of the ball
       (|y| ≤ 10 cm), and ``body_forward_near``: not afforded within ``REACH_DISTANCE`` in front of it;
    2. ``head_right_left``: H-R is afforded where the robot stands on the left of the ball (y ≥ 10 cm),
       in front of it (x ≤ −15 cm);
    3. ``head_up_close``: H-U is afforded within ``REACH_DISTANCE`` + 5 cm in front of the ball.

    Returns one dict per statement: statement, action, cells, holds (cells where it holds), fraction.
    """
    log_f = np.stack([m.log_values for m in maps])  # (A, ny, nx)
    afforded = log_f >= log_f.max(axis=0) - np.log(2.0)
    regions = statement_regions(*np.meshgrid(maps[0].x, maps[0].y))
    index = {name: k for k, name in enumerate(action_names)}
    rows = []
    for name, action, wanted in STATEMENTS:
        region = regions[name]
        holds = afforded[index[action]][region] == wanted
        rows.append(
            dict(
                statement=name,
                action=action,
                cells=int(region.sum()),
                holds=int(holds.sum()),
                fraction=float(holds.mean()),
            )
        )
    return rows
