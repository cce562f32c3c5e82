"""The handover world's left–right symmetry: the reflection y → −y as a map of states and of actions.

The scene is built mirror-symmetric about the vertical plane through the ball's home and the robot's start
heading (the ball and the human's hand sit at y = 0; the robot's left and right arms, hands and joint limits are
each other's mirror images; the partner presents the ball on whichever side of the robot it is). So stepping
the mirrored action from the mirrored state gives the mirrored next state, exactly when the human's hand does
not drift (``tests/test_mirror.py``), and in distribution when it does (its drift is symmetric noise).

    mirror_states(x)        # (n, 36) → (n, 36): the left hand's features become the right's, lateral signs flip
    MIRROR_ACTION[a]        # LA-L ↔ RA-R, LH-C ↔ RH-C, H-L ↔ H-R, B-RL ↔ B-RR, …; B-F, H-U, B-N map to themselves

In the state vector (``pistam.env.features``) the reflection swaps every ``lhand_*`` feature with its
``rhand_*`` one and negates the lateral coordinates and the angles about the vertical and forward axes (y,
yaw, roll, bearing, the image's u). It is exact for every state but one kind: a ball behind a camera reads
the sentinel (u, v) = (2, 2) in both worlds, and a ball out of view at the image's upper-right corner reads the
same (2, 2) and is mirrored to (−2, 2). The two cannot be told apart from the features; the corner is by far
the more frequent (the bottom camera, looking down, sees the raised ball there), so u is negated in both.
"""

from __future__ import annotations

import numpy as np

from pistam.env.actions import ACTION_NAMES
from pistam.env.features import FEATURE_INDEX, FEATURE_NAMES

__all__ = ["MIRROR_ACTION", "MIRROR_FEATURE", "MIRROR_SIGN", "mirror_actions", "mirror_states"]

_NEGATED = ("_y", "_yaw", "_roll", "_bearing", "_u")
"""Feature name endings whose value changes sign under the reflection (pitch, x, z, distances and bits do not)."""


def _swap_side(name: str) -> str:
    return {"l": "r", "r": "l"}[name[0]] + name[1:] if name.startswith(("lhand", "rhand")) else name


MIRROR_FEATURE = np.array([FEATURE_INDEX[_swap_side(name)] for name in FEATURE_NAMES], dtype=np.int64)
"""Feature j of a mirrored state is ``MIRROR_SIGN[j] × x[MIRROR_FEATURE[j]]``."""
MIRROR_SIGN = np.array([-1.0 if name.endswith(_NEGATED) else 1.0 for name in FEATURE_NAMES])


_OTHER_SIDE = {"L": "R", "R": "L", "RL": "RR", "RR": "RL"}
"""Sideways moves and turns, each to the other side's (forward, up, open, close, … keep their name)."""


def _mirror_action_name(name: str) -> str:
    part, move = name.split("-")
    if part in ("LA", "RA", "LH", "RH"):  # the other limb
        part = _OTHER_SIDE[part[0]] + part[1]
    return f"{part}-{_OTHER_SIDE.get(move, move)}"


MIRROR_ACTION = np.array([ACTION_NAMES.index(_mirror_action_name(name)) for name in ACTION_NAMES], dtype=np.int64)
"""The mirror image of action a is ``MIRROR_ACTION[a]`` (an involution)."""


def mirror_states(states) -> np.ndarray:
    """The mirror images of ``states (n, D)`` (or one ``(D,)`` state), as a new array of the same shape."""
    x = np.asarray(states, dtype=np.float64)
    if x.shape[-1:] != (len(FEATURE_NAMES),) or x.ndim not in (1, 2):
        raise ValueError(f"states must have shape (n, {len(FEATURE_NAMES)}) or ({len(FEATURE_NAMES)},), got {x.shape}")
    return x[..., MIRROR_FEATURE] * MIRROR_SIGN


def mirror_actions(actions) -> np.ndarray:
    """The mirror images of integer ``actions``, int64."""
    a = np.asarray(actions, dtype=np.int64)
    if a.size and (a.min() < 0 or a.max() >= len(ACTION_NAMES)):
        raise ValueError(f"actions must lie in [0, {len(ACTION_NAMES)}), got [{a.min()}, {a.max()}]")
    return MIRROR_ACTION[a]
