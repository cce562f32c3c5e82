"""``HandoverSnapshot``: the complete state of a handover simulation, and the check made before restoring one."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import numpy as np

PHYSICS_BOUND = 1e6
"""|value| above which a snapshot's physics state is refused (positions are metres, velocities m/s)."""


@dataclass(frozen=True)
class HandoverSnapshot:
    """Everything needed to continue a simulation exactly: see ``HandoverEnv.get_state``."""

    physics: np.ndarray
    rng_state: dict = field(repr=False)
    attention: bool
    drift: np.ndarray
    steps: int
    success: bool
    presented: float = 0.0
    present_side: float = 1.0


@cache
def _probe(bit_generator: type):
    """A scratch generator of ``bit_generator``'s type, seeded 0 (no OS entropy): ``check_snapshot`` loads a
    snapshot's random state into it to validate it, and nothing else reads it."""
    return bit_generator(0)


def check_snapshot(snapshot, state_size: int, bit_generator: type) -> None:
    """Raise ValueError naming the first bad part of ``snapshot``, before anything is restored.

    ``state_size`` is the model's ``mj_stateSize`` of the saved signature, ``bit_generator`` the type of the
    env's random bit generator (whose state ``snapshot.rng_state`` must be)."""

    def bad(part: str, why: str) -> ValueError:
        return ValueError(f"set_state: snapshot.{part} {why}; pass a HandoverSnapshot from get_state()")

    if not isinstance(snapshot, HandoverSnapshot):
        raise ValueError(f"set_state needs a HandoverSnapshot from get_state(), got {type(snapshot).__name__}")
    physics = np.asarray(snapshot.physics)
    if physics.shape != (state_size,) or not np.issubdtype(physics.dtype, np.floating):
        raise bad("physics", f"must be a float array of shape ({state_size},), got {physics.shape}")
    if not np.abs(physics).max(initial=0.0) <= PHYSICS_BOUND:  # NaN and inf fail this too
        raise bad("physics", f"must be finite and within ±{PHYSICS_BOUND:g}")
    drift = np.asarray(snapshot.drift)
    if drift.shape != (3,) or not np.all(np.isfinite(drift)):
        raise bad("drift", f"must be 3 finite numbers, got shape {drift.shape}")
    for part in ("attention", "success"):
        if not isinstance(getattr(snapshot, part), (bool, np.bool_)):
            raise bad(part, f"must be True or False, got {getattr(snapshot, part)!r}")
    steps = snapshot.steps
    if isinstance(steps, (bool, np.bool_)) or not isinstance(steps, (int, np.integer)) or steps < 0:
        raise bad("steps", f"must be an int >= 0, got {steps!r}")
    presented = snapshot.presented
    if not isinstance(presented, (int, float, np.floating)) or not 0.0 <= presented <= 1.0:
        raise bad("presented", f"must be a number in [0, 1], got {presented!r}")
    if snapshot.present_side not in (-1.0, 1.0):
        raise bad("present_side", f"must be -1.0 or 1.0, got {snapshot.present_side!r}")
    probe = _probe(bit_generator)
    try:
        probe.state = snapshot.rng_state
    except (TypeError, ValueError, KeyError) as error:
        raise bad("rng_state", f"is not a {type(probe).__name__} state ({error!r})") from None
