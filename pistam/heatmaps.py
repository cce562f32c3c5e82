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
