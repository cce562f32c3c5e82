"""The 27 actions of the handover task (paper Sec. V-A) and their fixed step sizes.

Names follow the paper's eye-contact figure: the kinematic chain's letters, a dash, the movement's letter(s).
Chains: ``H`` head, ``B`` body, ``LA``/``RA`` left/right arm, ``LH``/``RH`` left/right hand. Directions:
``L`` left, ``R`` right, ``U`` up, ``D`` down, ``F`` forward, ``B`` backward, ``RL``/``RR`` rotate left/right,
``O`` open, ``C`` close, and ``B-N`` is the null action (stay still).

Step sizes (one action, in the robot's own base frame: x forward, y left, z up):

- body moves: 5 cm, so that one step is one cell of the 5 cm affordance heat-maps;
- body rotations: 10 degrees of yaw;
- head moves: 10 degrees of yaw (left is positive, as on NAO) or pitch (up is negative pitch, as on NAO);
- arm moves: 2 cm of the hand's grasp point, solved by damped least squares on the arm's four joints;
- hand open/close: sets the hand's closure to 0 or 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BODY_STEP = 0.05
"""Metres the base moves for one body action."""
ROTATION_STEP = np.deg2rad(10.0)
"""Radians the base turns for one body rotation."""
HEAD_STEP = np.deg2rad(10.0)
"""Radians the head turns for one head action."""
HAND_STEP = 0.02
"""Metres the hand's grasp point moves for one arm action."""


@dataclass(frozen=True)
class Action:
    """One discrete action: ``name`` in the paper's notation, a readable ``label``, what it moves."""

    name: str
    label: str
    chain: str
    """One of ``"head"``, ``"body"``, ``"left_arm"``, ``"right_arm"``, ``"left_hand"``, ``"right_hand"``."""
    delta: tuple[float, ...]
    """Head: (yaw, pitch) rad. Body: (forward, left, yaw) in m, m, rad. Arm: (x, y, z) m. Hand: (closure,)."""


def _arm(side: str, letter: str) -> tuple[Action, ...]:
    moves = {
        "F": ("forward", (HAND_STEP, 0.0, 0.0)),
        "B": ("backward", (-HAND_STEP, 0.0, 0.0)),
        "L": ("left", (0.0, HAND_STEP, 0.0)),
        "R": ("right", (0.0, -HAND_STEP, 0.0)),
        "U": ("up", (0.0, 0.0, HAND_STEP)),
        "D": ("down", (0.0, 0.0, -HAND_STEP)),
    }
    return tuple(
        Action(f"{letter}A-{k}", f"{side}_arm_{word}", f"{side}_arm", delta) for k, (word, delta) in moves.items()
    )


ACTIONS: tuple[Action, ...] = (
    Action("H-L", "head_left", "head", (HEAD_STEP, 0.0)),
    Action("H-R", "head_right", "head", (-HEAD_STEP, 0.0)),
    Action("H-U", "head_up", "head", (0.0, -HEAD_STEP)),
    Action("H-D", "head_down", "head", (0.0, HEAD_STEP)),
    Action("B-F", "body_forward", "body", (BODY_STEP, 0.0, 0.0)),
    Action("B-B", "body_backward", "body", (-BODY_STEP, 0.0, 0.0)),
    Action("B-L", "body_left", "body", (0.0, BODY_STEP, 0.0)),
    Action("B-R", "body_right", "body", (0.0, -BODY_STEP, 0.0)),
    Action("B-RL", "body_rotate_left", "body", (0.0, 0.0, ROTATION_STEP)),
    Action("B-RR", "body_rotate_right", "body", (0.0, 0.0, -ROTATION_STEP)),
    *_arm("left", "L"),
    *_arm("right", "R"),
    Action("LH-O", "left_hand_open", "left_hand", (0.0,)),
    Action("LH-C", "left_hand_close", "left_hand", (1.0,)),
    Action("RH-O", "right_hand_open", "right_hand", (0.0,)),
    Action("RH-C", "right_hand_close", "right_hand", (1.0,)),
    Action("B-N", "null", "null", ()),
)

ACTION_NAMES: tuple[str, ...] = tuple(a.name for a in ACTIONS)
ACTION_LABELS: tuple[str, ...] = tuple(a.label for a in ACTIONS)
N_ACTIONS = len(ACTIONS)
NULL_ACTION = ACTION_NAMES.index("B-N")
HEAD_ACTIONS: tuple[int, ...] = tuple(i for i, a in enumerate(ACTIONS) if a.chain == "head")


def action_index(name: str) -> int:
    """Index of an action given its paper name (``"B-F"``) or label (``"body_forward"``)."""
    if name in ACTION_NAMES:
        return ACTION_NAMES.index(name)
    if name in ACTION_LABELS:
        return ACTION_LABELS.index(name)
    raise ValueError(f"unknown action {name!r}; known names: {', '.join(ACTION_NAMES)}")
