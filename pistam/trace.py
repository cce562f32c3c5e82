"""What one UCT search returns: D_new, its statistics, and (on request) a trace of every step.

The trace is what a recording shows: every node with its legal-action mask, every expansion with why its
action was legal, every rollout path, and each level's values, counts and chosen action a*_h.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from pistam.uct import LegalSetLike


@dataclass(frozen=True)
class NodeRecord:
    """A tree node at creation: id, depth below the level root, features (D,), legal set.

    ``legal`` is None for leaves (``done`` or at the depth limit): never expanded, so
    ``legal_fn`` is not asked about them.
    """

    node: int
    depth: int
    features: np.ndarray
    legal: LegalSetLike | None


@dataclass(frozen=True)
class Expansion:
    """One expansion step: ``action``, legal at ``parent`` for ``reason``, led to ``node``
    at ``depth`` (``transposed``: the ρ-same node already existed). ``features`` (D,),
    ``reward`` and ``done`` are the simulated child's own."""

    node: int
    parent: int
    action: int
    reason: int
    depth: int
    features: np.ndarray
    reward: float
    done: bool
    transposed: bool


@dataclass(frozen=True)
class Rollout:
    """The random legal rollout after the expansion of ``node``: ``features`` (k, D) from
    the expanded state on, ``actions`` (k − 1,), ``masks`` (k − 1, A) the legal mask each
    action was drawn from, ``reward`` the final reward backed up."""

    node: int
    features: np.ndarray
    actions: np.ndarray
    masks: np.ndarray
    reward: float


@dataclass(frozen=True)
class LevelTrace:
    """What level h did (``record_trace=True`` only).

    ``depth_limit`` L_h = H − h + 1; ``root_features`` (D,) s_{t+h−1}; ``nodes`` every
    node created, root (id 0) first; ``expansions`` and ``rollouts`` in order, one
    rollout per expansion (a single row when the expanded state is ``done`` or at the
    limit); ``root_values`` (A,) V(T(s, a)), NaN where not legal; ``root_counts`` (A,)
    n(s, a); ``chosen_action`` a*_h; ``next_features`` (D,) s_{t+h}; ``next_done``.
    """

    level: int
    depth_limit: int
    root_features: np.ndarray
    root_legal: LegalSetLike
    nodes: tuple[NodeRecord, ...]
    expansions: tuple[Expansion, ...]
    rollouts: tuple[Rollout, ...]
    root_values: np.ndarray
    root_counts: np.ndarray
    chosen_action: int
    next_features: np.ndarray
    next_done: bool


@dataclass(frozen=True)
class SearchResult:
    """D_new of one search and its statistics.

    Attributes:
        states: (h, D) s_{t}, …, s_{t+h−1}; h = n_levels ≤ H (fewer when done).
        actions: (h,) int64 a*_1 … a*_h.
        values: (h,) V(T(s_{t+h−1}, a*_h)) at each level root.
        expanded_affordance: expansion steps whose action was legal by affordance.
        expanded_random: expansion steps whose action was legal by ε.
        expanded_all: expansion steps whose action was legal because all are (baseline).
        rollout_steps: simulator steps spent in rollouts.
        simulations: simulations run (first expansions of root actions included).
        legal_calls: calls to ``legal_fn``.
        seconds: wall time of the search (time.perf_counter).
        n_levels: number of levels run (= len(actions)).
        done: whether a real step ended the episode.
        trace: one LevelTrace per level when ``record_trace``, else empty.
    """

    states: np.ndarray
    actions: np.ndarray
    values: np.ndarray
    expanded_affordance: int
    expanded_random: int
    expanded_all: int
    rollout_steps: int
    simulations: int
    legal_calls: int
    seconds: float
    n_levels: int
    done: bool
    trace: tuple[LevelTrace, ...] = field(default=())

    @property
    def expanded(self) -> dict[str, int]:
        """Expansion steps by reason name."""
        return {
            "affordance": self.expanded_affordance,
            "random": self.expanded_random,
            "all": self.expanded_all,
        }

    @property
    def n_expanded(self) -> int:
        """All expansion steps."""
        return self.expanded_affordance + self.expanded_random + self.expanded_all
