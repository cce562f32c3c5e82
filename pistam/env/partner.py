"""The human partner of the handover world: where the hand rests, the attention process (eye contact) and how
the ball is presented (paper Sec. V; ``HandoverEnv`` steps both once per action)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HUMAN_HAND_HOME = np.array([0.035, 0.0, 0.54])
"""Where the human's hand holding the ball rests (world, m), before drift and presentation."""
ATTENTION_TURN = 1.2
"""Human head yaw (rad) while looking away."""
DRIFT_LIMIT = 0.03
"""The hand's drift stays within ±DRIFT_LIMIT (m) per axis."""


@dataclass(frozen=True)
class AttentionProcess:
    """Eye contact as a two-state Markov chain, one transition per env step."""

    p_look_away: float = 0.05
    """Probability per step that a human looking at the robot looks away."""
    p_look_back: float = 0.15
    """Probability per step that a human looking away looks back at the robot."""

    @property
    def stationary(self) -> float:
        """Long-run fraction of steps with eye contact."""
        return self.p_look_back / (self.p_look_away + self.p_look_back)


@dataclass(frozen=True)
class Presentation:
    """The human presents the ball: approach, present, wait (the phases of handover studies).

    While the human looks at the robot and the robot's base is within ``distance`` (m, horizontal) of the
    ball's home, the presentation level p rises by ``rate`` per step towards 1; otherwise it falls by
    ``rate`` towards 0. The hand holding the ball moves ``p · reach`` (m) from its home horizontally towards
    the robot's nearer hand — the point ``side`` (m) to that side of the base centre, the side the ball is
    on as the presentation starts (kept until it ends) — but never closer than ``gap`` (m) to that point.
    The ball stays at its height, above both cameras.
    ``reach = 0`` is a partner who holds the ball still (apart from the drift).
    """

    distance: float = 0.35
    reach: float = 0.10
    gap: float = 0.12
    side: float = 0.06
    rate: float = 0.25

    def __post_init__(self) -> None:
        for name in ("distance", "reach", "gap", "side", "rate"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0):
                raise ValueError(f"Presentation.{name} must be a finite number >= 0, got {value!r}")
        if self.rate > 1:
            raise ValueError(f"Presentation.rate must be in [0, 1], got {self.rate!r}")
