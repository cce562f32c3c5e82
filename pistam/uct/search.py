"""UCT over legal actions in a window of H steps (Sec. IV, step 2; Eq. 1; Algorithm 1, line 2).

From a roll-in state s_t, for each level h = 1 … H a fresh tree is grown at the level
root s_{t+h−1}; its lookahead reaches the end of the window [t, t+H], i.e. depth
L_h = H − h + 1 steps below the level root. Every legal action of the root is first
expanded once (and followed by a rollout to depth L_h), then
``simulations_per_legal × n_legal(root)`` UCT simulations run; a*_h is chosen with
Eq. 1 among the root's legal actions, the real step s_{t+h} = T(s_{t+h−1}, a*_h) is
taken and the pair (s_{t+h−1}, a*_h) is recorded (D_new). ``search``'s tuning arguments
default to the default run's ``Config``; where that departs from the paper (the back-up,
the value, the final choice's C) ``pistam.config.deviations`` lists it.

Details the paper leaves open, chosen here:

- Statistics live on edges: n(s, a) and V(T(s, a)). With ``backup="final"`` and
  ``value="average"`` (the paper's) V is the mean of the final rewards of the simulations
  that took a in s (back-propagation of "the final reward of each simulation to all the
  traversed states"); the final reward is R of the last simulated state (a ``done`` state
  ends the simulation with its reward).
- Nodes are identified with the ρ comparison (`pistam.uct.similarity`): a simulated
  child that is the same state as an existing node at the same depth of the level's
  tree is that node (a transposition), so the counts n(s, a) use ρ. A node keeps
  the snapshot, features, reward and legal set of its first arrival.
- Each node stores a simulator snapshot, so descending the tree restores one
  snapshot instead of re-simulating the path: every ``sim.step`` is either an
  expansion (one new (node, action) edge, counted by the reason the action was
  legal there), a rollout step, or one of the ≤ H real steps. This assumes a
  deterministic simulator given its snapshot (exact save/restore).
- Selection inside the tree: unexpanded legal actions first (uniformly at random),
  then Eq. 1 among legal children; ties uniformly at random. Every random choice
  uses the ``rng`` passed in; ``legal_fn`` draws its ε randomness from its own.
- At the end the simulator is restored to s_t, so the caller continues its roll-in.

Each level's tree is grown by ``pistam.uct.tree.grow`` and its a*_h chosen by ``pistam.uct.tree.choose``;
``search``
is the receding-horizon driver over the H levels, and the traces are read from the trees afterwards.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Protocol

import numpy as np

from pistam.config import Config
from pistam.config_checks import BACKUPS, VALUES
from pistam.seeds import search_rng
from pistam.uct.legal import REASON_NAMES, LegalSetLike
from pistam.uct.similarity import validate_rho, validate_scale
from pistam.uct.trace import Level, SearchResult, search_result
from pistam.uct.tree import Tree, checked_legal, choose, grow

__all__ = [
    "BACKUPS",
    "DEFAULTS",
    "REASON_NAMES",
    "VALUES",
    "LegalFn",
    "LegalSetLike",
    "SearchResult",
    "Simulator",
    "Tree",
    "choose",
    "grow",
    "search",
    "search_rng",
]


class Simulator(Protocol):
    """What UCT needs of an environment: exact snapshots and a step function."""

    n_actions: int

    def get_state(self) -> object:
        """An opaque snapshot that `set_state` restores exactly (not aliased to live state)."""
        ...

    def set_state(self, snapshot: object) -> None:
        """Restore a snapshot from `get_state`."""
        ...

    def step(self, action: int) -> tuple[np.ndarray, float, bool]:
        """Apply one action: (features (D,), reward in [0, 1], done)."""
        ...

    def features(self) -> np.ndarray:
        """The current state's features, shape (D,)."""
        ...


LegalFn = Callable[[np.ndarray], LegalSetLike]


def _checked(horizon, simulations_per_legal, exploration, final_exploration, backup, value, tolerance):
    """The settings of ``search``, refused with a message naming the bad one; returns (C, C of the final choice)."""
    if int(horizon) != horizon or horizon < 1:
        raise ValueError(f"horizon must be an integer >= 1, got {horizon!r}")
    if int(simulations_per_legal) != simulations_per_legal or simulations_per_legal < 0:
        raise ValueError(f"simulations_per_legal must be an integer >= 0, got {simulations_per_legal!r}")
    c = float(exploration)
    if not (math.isfinite(c) and c >= 0):
        raise ValueError(f"exploration must be finite and >= 0, got {exploration!r}")
    if backup not in BACKUPS:
        raise ValueError(f"backup must be one of {BACKUPS}, got {backup!r}")
    if value not in VALUES:
        raise ValueError(f"value must be one of {VALUES}, got {value!r}")
    if not (math.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"tolerance must be finite and >= 0, got {tolerance!r}")
    c_final = c if final_exploration is None else float(final_exploration)
    if not (math.isfinite(c_final) and c_final >= 0):
        raise ValueError(f"final_exploration must be finite and >= 0, got {final_exploration!r}")
    return c, c_final


DEFAULTS = Config()
"""Where ``search``'s tuning arguments take their defaults: the default run's ``Config`` (``pistam.config``)."""


def search(
    sim: Simulator,
    legal_fn: LegalFn,
    rng: np.random.Generator,
    *,
    horizon: int = DEFAULTS.horizon,
    exploration: float = DEFAULTS.exploration,
    simulations_per_legal: int = DEFAULTS.simulations_per_legal,
    scale: np.ndarray,
    rho: float,
    final_exploration: float | None = DEFAULTS.final_exploration,
    rollout: Callable[[np.ndarray], int] | None = None,
    backup: str = DEFAULTS.backup,
    value: str = DEFAULTS.value,
    record_trace: bool = False,
    prefer: Callable[[np.ndarray], np.ndarray] | None = None,
    tolerance: float = DEFAULTS.label_tolerance,
) -> SearchResult:
    """UCT from the simulator's current state s_t (Sec. IV step 2, Eq. 1): D_new = (states (h, D), actions (h,)),
    h ≤ H, in a ``SearchResult``. The tuning arguments default to the default run's (``DEFAULTS``, the
    ``Config`` field of the same name; ``tolerance`` is ``label_tolerance``); ``Config.paper()`` has the paper's.

    Args:
        sim: at s_t; restored to s_t on return.
        legal_fn: features (D,) → legal set (Eq. 2 with ε); called once per tree node at its creation (not for
            leaves: ``done`` or at the depth limit) and once per later rollout state (a new node's own set serves
            its first rollout step).
        rng: every random choice of the search.
        horizon: H, levels and the window [t, t+H]; level h looks H − h + 1 steps ahead.
        exploration: C of Eq. 1.
        simulations_per_legal: UCT simulations per legal root action after each has been expanded once.
        scale: (D,) one action step per feature, for the ρ comparison.
        rho: ρ of the node comparison (Sec. IV).
        final_exploration: C of the choice of a*_h; None → ``exploration`` (Eq. 1 as written); 0 → the best value.
        rollout: the rollout policy, features (D,) → action; None → uniformly random legal actions (the paper's;
            the default run's "null" rollout is ``pistam.algorithm.searches.rollout_function``).
        backup: "final" (the mean final reward of the simulations, the paper) or "mean" (the mean reward along
            each simulation after the edge, ``pistam.uct.tree._Growth.backup``).
        value: the V of Eq. 1: "average" (the mean of an edge's samples) or "best" (its best sample, the value of
            the best window found through it; with ``final_exploration == 0`` a*_h is then the first of exactly
            tied actions).
        record_trace: keep a LevelTrace per level (features, legal sets, rollouts).
        prefer: features (D,) → (A,) scores (e.g. π_{i-1}'s probabilities). With ``value == "best"`` and
            ``final_exploration == 0``, a*_h is then the preferred action among the legal ones whose value is
            within ``tolerance`` of the best (ties to the first); ``tolerance`` 0 or no ``prefer``: the best.
    """
    c, c_final = _checked(horizon, simulations_per_legal, exploration, final_exploration, backup, value, tolerance)
    start, origin = time.perf_counter(), sim.get_state()
    x = np.array(sim.features(), dtype=np.float64)
    if x.ndim != 1:
        raise ValueError(f"sim.features() must have shape (D,), got {x.shape}")
    grown = dict(scale=validate_scale(scale, x.shape[0]), rho=validate_rho(rho), rollout=rollout, backup=backup,
                 value=value, exploration=c)  # fmt: skip
    chosen = dict(c=c_final, value=value, prefer=prefer, tolerance=tolerance)
    levels = _levels(sim, legal_fn, rng, (origin, x, 0.0), int(horizon), int(simulations_per_legal), grown, chosen)
    sim.set_state(origin)
    return search_result(levels, seconds=time.perf_counter() - start, value=value, trace=record_trace)


def _levels(sim, legal_fn, rng, root, horizon, per_legal, grown, chosen) -> list[Level]:
    """The receding horizon: level h = 1 … H searches from s_{t+h−1} and takes its real step (a ``done`` step
    ends the window)."""
    levels = []
    for h in range(1, horizon + 1):
        levels.append(_level(sim, legal_fn, rng, h, root, horizon, per_legal, grown, chosen))
        if levels[-1].next_done or h == horizon:
            break
        root = (sim.get_state(), levels[-1].next_features, levels[-1].next_reward)
    return levels


def _level(sim, legal_fn, rng, h, root, horizon, per_legal, grown, chosen) -> Level:
    """Level h from ``root`` = (snapshot, features, reward) of s_{t+h−1}: its tree, a*_h, the real step."""
    snapshot, x, reward = root
    legal = checked_legal(legal_fn, x, int(sim.n_actions))
    n_legal = int(np.count_nonzero(legal.mask))
    if n_legal == 0:
        raise ValueError(
            f"legal_fn marked no action legal at the level-{h} root; the STA "
            "must keep at least the most afforded action legal (Eq. 2)"
        )
    # The first n_legal simulations expand each legal root action once (unexpanded actions come first), then
    # the UCT budget of simulations_per_legal × n_legal.
    tree = grow(sim, legal_fn, rng, root=(snapshot, x, reward, legal), depth_limit=horizon - h + 1,
                simulations=(1 + per_legal) * n_legal, **grown)  # fmt: skip
    a = choose(tree, rng=rng, **chosen)  # Eq. 1
    sim.set_state(snapshot)
    next_x, next_reward, done = sim.step(a)
    value = tree.root_values(chosen["value"])[a]
    return Level(h, tree, a, value, np.array(next_x, dtype=np.float64), bool(done), float(next_reward))
