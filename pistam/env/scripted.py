"""A hand-written handover controller: approach, centre the head, reach, close the hand while looked at.

Not part of π-STAM; it shows that the task can be completed with the 27 actions and serves the tests and the
first notebook as a reference behaviour.
"""

from __future__ import annotations

import numpy as np

from pistam.env.actions import action_index
from pistam.env.features import FEATURE_INDEX

REACH_DISTANCE = 0.16
"""Stop walking when the ball is this close (m, along the robot's heading)."""
SHOULDER_OFFSET = 0.07
"""Line the reaching shoulder up so the ball is this far (m) to its side of the base."""


def scripted_action(features: np.ndarray, *, wait_for_eye_contact: bool = True) -> int:
    """The controller's action at a state (an index into the 27 actions)."""
    f = {name: features[i] for name, i in FEATURE_INDEX.items()}
    side = "l" if f["ball_y"] >= 0 else "r"
    if abs(f["ball_bearing"]) > np.deg2rad(25) and f["ball_dist"] > 0.25:
        return action_index("B-RL" if f["ball_bearing"] > 0 else "B-RR")
    if f["ball_x"] > REACH_DISTANCE + 0.025:
        return action_index("B-F")
    lateral = f["ball_y"] - (SHOULDER_OFFSET if side == "l" else -SHOULDER_OFFSET)
    if abs(lateral) > 0.035:
        return action_index("B-L" if lateral > 0 else "B-R")
    return reach_action(features, wait_for_eye_contact=wait_for_eye_contact)


def reach_action(features: np.ndarray, *, wait_for_eye_contact: bool = True) -> int:
    """The controller's second half, from where the robot stands: centre the head, move the nearer hand to
    the ball one axis at a time, close it while looked at."""
    f = {name: features[i] for name, i in FEATURE_INDEX.items()}
    side = "l" if f["ball_y"] >= 0 else "r"
    arm = "LA" if side == "l" else "RA"
    if f["top_visible"] < 0.5 or abs(f["top_v"]) > 0.35 or abs(f["top_u"]) > 0.35:
        if f["top_v"] > 0.35:
            return action_index("H-U")
        if f["top_v"] < -0.35:
            return action_index("H-D")
        if abs(f["top_u"]) > 0.35:
            return action_index("H-L" if f["top_u"] < 0 else "H-R")
    error = np.array(
        [f["ball_x"] - f[f"{side}hand_x"], f["ball_y"] - f[f"{side}hand_y"], f["ball_z"] - f[f"{side}hand_z"]]
    )
    if f[f"{side}hand_ball_dist"] > 0.02:
        axis = int(np.argmax(np.abs(error)))
        direction = (("F", "B"), ("L", "R"), ("U", "D"))[axis][0 if error[axis] > 0 else 1]
        return action_index(f"{arm}-{direction}")
    if wait_for_eye_contact and f["attention"] < 0.5:
        return action_index("B-N")
    return action_index(f"{side.upper()}H-C")
