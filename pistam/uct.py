"""UCT over legal actions in a window of H steps (Sec. IV, step 2; Eq. 1; Algorithm 1, line 2).

From a roll-in state s_t, for each level h = 1 … H a fresh tree is grown at the level
root s_{t+h−1}; its lookahead reaches the end of the window [t, t+H], i.e. depth
L_h = H − h + 1 steps below the level root. Every legal action of the root is first
expanded once (and followed by a random legal rollout to depth L_h), then
``simulations_per_legal × n_legal(root)`` UCT simulations run; a*_h is chosen with
Eq. 1 among the root's legal actions, the real step s_{t+h} = T(s_{t+h−1}, a*_h) is
taken and the pair (s_{t+h−1}, a*_h) is recorded (D_new).

Details the paper leaves open, chosen here:

- Statistics live on edges: n(s, a) and V(T(s, a)) = mean of the final rewards of
  the simulations that took a in s (back-propagation of "the final reward of each
  simulation to all the traversed states"). The final reward is R of the last
  simulated state (a ``done`` state ends the simulation with its reward).
- Nodes are identified with the ρ comparison (`pistam.similarity`): a simulated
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
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from pistam.similarity import validate_rho, validate_scale
from pistam.trace import Expansion, LevelTrace, NodeRecord, Rollout, SearchResult

#: Why an action is legal: index = ``LegalSetLike.reason`` code.
REASON_NAMES = ("none", "affordance", "random", "all")
BACKUPS = ("final", "mean")
VALUES = ("average", "best")
_REASON_AFFORDANCE, _REASON_RANDOM, _REASON_ALL = 1, 2, 3


class LegalSetLike(Protocol):
    """The legal actions at one state (Eq. 2 with ε), as returned by ``legal_fn``.

    Attributes:
        mask: (A,) bool, True where the action is legal.
        reason: (A,) int8, REASON_NAMES code; non-zero wherever ``mask`` is True.
        log_f: (A,) log affordance likelihoods (anything for the all-legal baseline).
        log_threshold: log λ = log(½ f_max) (Eq. 2).
    """

    mask: np.ndarray
    reason: np.ndarray
    log_f: np.ndarray
    log_threshold: float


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


def search_rng(seed: int, iteration: int, t: int) -> np.random.Generator:
    """The Generator for the search at roll-in step ``t`` of ``iteration``.

    Built from ``SeedSequence([seed, iteration, t])``, so each search's randomness
    depends only on its own coordinates: the searches of an iteration can run in any
    order (or in parallel) and give the same D_new.
    """
    for name, v in (("seed", seed), ("iteration", iteration), ("t", t)):
        if int(v) != v or v < 0:
            raise ValueError(f"{name} must be a non-negative integer, got {v!r}")
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, iteration, t])))


@dataclass(slots=True, eq=False)
class _Node:
    """A tree node: its first arrival's snapshot, reward, done, legal set; edge stats."""

    snap: object
    depth: int
    reward: float
    done: bool
    legal: LegalSetLike | None
    n: np.ndarray  # (A,) n(s, a)
    w: np.ndarray  # (A,) summed final rewards; V(T(s, a)) = w / n
    best: np.ndarray  # (A,) the best value sample of the edge (for value="best")
    legal_idx: np.ndarray  # legal action indices, ascending
    unexpanded: list[int]
    children: dict[int, int] = field(default_factory=dict)


def _new_node(snap, depth, reward, done, legal, n_actions):
    idx = np.zeros(0, dtype=np.int64) if legal is None else np.flatnonzero(legal.mask)
    zeros = np.zeros(n_actions)
    return _Node(
        snap, depth, reward, done, legal, zeros.astype(np.int64), zeros, np.full(n_actions, -np.inf), idx, idx.tolist()
    )


class _DepthIndex:
    """Features of the nodes at one depth, for ρ look-ups of transpositions."""

    __slots__ = ("buf", "ids", "size")

    def __init__(self, n_features):
        self.buf = np.empty((8, n_features), dtype=np.float64)
        self.ids: list[int] = []
        self.size = 0

    def find(self, x, scale, rho):
        if self.size == 0:
            return -1
        near = np.max(np.abs(self.buf[: self.size] - x) / scale, axis=1) < rho
        hit = near.argmax()
        return self.ids[hit] if near[hit] else -1

    def add(self, node_id, x):
        if self.size == self.buf.shape[0]:
            self.buf = np.concatenate([self.buf, np.empty_like(self.buf)])
        self.buf[self.size] = x
        self.ids.append(node_id)
        self.size += 1


def _pick(rng, options):
    """Uniform choice from a non-empty sequence of ints (no draw when only one)."""
    k = len(options)
    return int(options[0] if k == 1 else options[rng.integers(k)])


def _ucb_choice(n, w, legal_idx, c, rng, best=None):
    """Eq. 1 over ``legal_idx`` (all with n > 0): argmax V + C·sqrt(log Σn / n), random ties.

    V is the mean sample ``w / n`` (UCT), or the edge's best sample when ``best`` is given."""
    nl = n[legal_idx]
    score = w[legal_idx] / nl if best is None else best[legal_idx]
    if c:
        score = score + c * np.sqrt(math.log(nl.sum()) / nl)
    return _pick(rng, legal_idx[score == score.max()])


@dataclass(slots=True)
class _Counters:
    """Search statistics shared by the levels; ``by_reason`` indexed by reason code."""

    by_reason: list[int] = field(default_factory=lambda: [0, 0, 0, 0])
    rollout_steps: int = 0
    simulations: int = 0
    legal_calls: int = 0


@dataclass(eq=False)
class _Level:
    """The tree of one level h: root s_{t+h−1}, lookahead ``depth_limit`` = H − h + 1."""

    sim: Simulator
    legal_fn: LegalFn
    rng: np.random.Generator
    scale: np.ndarray
    rho: float
    depth_limit: int
    counters: _Counters
    record: bool
    rollout_fn: Callable[[np.ndarray], int] | None = None
    backup_rule: str = "final"
    value_rule: str = "average"
    nodes: list[_Node] = field(default_factory=list)
    index: list[_DepthIndex] = field(default_factory=list)
    rec_nodes: list[NodeRecord] = field(default_factory=list)
    rec_exp: list[Expansion] = field(default_factory=list)
    rec_roll: list[Rollout] = field(default_factory=list)

    def __post_init__(self):
        self.n_actions = int(self.sim.n_actions)

    def legal_at(self, x):
        self.counters.legal_calls += 1
        legal = self.legal_fn(x)
        if legal.mask.shape != (self.n_actions,) or legal.mask.dtype != np.bool_:
            raise ValueError(
                f"legal_fn must return a mask of shape ({self.n_actions},) bool, got "
                f"{legal.mask.shape} {legal.mask.dtype}; one entry per simulator action"
            )
        return legal

    def add_root(self, snap, x, reward, legal):
        self.index = [_DepthIndex(x.shape[0]) for _ in range(self.depth_limit + 1)]
        self.nodes.append(_new_node(snap, 0, reward, False, legal, self.n_actions))
        self.index[0].add(0, x)
        if self.record:
            self.rec_nodes.append(NodeRecord(0, 0, x.copy(), legal))

    def expand(self, parent_id, a):
        """Step legal ``a`` from the restored parent: (child id, x, reward, done, transposed)."""
        parent = self.nodes[parent_id]
        reason = int(parent.legal.reason[a])
        if reason not in (_REASON_AFFORDANCE, _REASON_RANDOM, _REASON_ALL):
            raise ValueError(
                f"legal_fn marked action {a} legal with reason {reason}; legal actions "
                "need reason 1 (affordance), 2 (random) or 3 (all)"
            )
        self.counters.by_reason[reason] += 1
        x, rew, dn = self.sim.step(a)
        x = np.asarray(x, dtype=np.float64)
        rew, dn = float(rew), bool(dn)
        depth = parent.depth + 1
        child = self.index[depth].find(x, self.scale, self.rho)
        transposed = child >= 0
        if not transposed:
            child = len(self.nodes)
            leaf = dn or depth == self.depth_limit
            legal = None if leaf else self.legal_at(x)
            snap = self.sim.get_state()
            self.nodes.append(_new_node(snap, depth, rew, dn, legal, self.n_actions))
            self.index[depth].add(child, x)
            if self.record:
                self.rec_nodes.append(NodeRecord(child, depth, x.copy(), legal))
        parent.children[a] = child
        parent.unexpanded.remove(a)
        if self.record:
            e = Expansion(child, parent_id, a, reason, depth, x.copy(), rew, dn, transposed)
            self.rec_exp.append(e)
        return child, x, rew, dn, transposed

    def rollout(self, node_id, x, rew, dn, transposed):
        """Actions from the simulator's state to the depth limit; returns the reward of every step.

        Uniformly random legal actions (the paper's rollout), or ``rollout_fn(x)`` at each state when
        given (e.g. the null action, or the previous policy; no legal sets are asked for then). For
        random rollouts the first step uses the node's own legal set when the simulator is exactly at
        that node (a new node); otherwise ``legal_fn`` is asked.
        """
        record = self.record
        rewards: list[float] = []
        path_x, path_a, path_m = ([x.copy()] if record else None), [], []
        depth = self.nodes[node_id].depth
        legal = None if transposed else self.nodes[node_id].legal
        while not dn and depth < self.depth_limit:
            if self.rollout_fn is not None:
                a, mask = int(self.rollout_fn(x)), None
            else:
                if legal is None:
                    legal = self.legal_at(x)
                idx = np.flatnonzero(legal.mask)
                if idx.size == 0:
                    break
                a, mask = _pick(self.rng, idx), legal.mask
            x, rew, dn = self.sim.step(a)
            rew, dn = float(rew), bool(dn)
            rewards.append(rew)
            self.counters.rollout_steps += 1
            depth += 1
            if record:
                path_x.append(np.array(x, dtype=np.float64))
                path_a.append(a)
                path_m.append(np.ones(self.n_actions, dtype=bool) if mask is None else mask.copy())
            legal = None
        if record:
            masks = np.asarray(path_m, dtype=bool).reshape(len(path_a), self.n_actions)
            actions = np.asarray(path_a, dtype=np.int64)
            self.rec_roll.append(Rollout(node_id, np.stack(path_x), actions, masks, rew))
        return rewards

    def backup(self, path, rewards, root_reward):
        """Back up one simulation: every traversed (node, action) pair gets its value sample; V = mean.

        ``rewards`` are the rewards of the simulation's steps (``path`` entry j was taken at depth j).
        ``backup == "final"``: every pair gets the final reward of the simulation (the paper). ``"mean"``:
        the pair at depth j gets the mean reward of the steps after it, up to the depth limit, a simulation
        that ended early (a completed handover) holding its last reward; earlier gains then count for more,
        so the best window's first action is the one that gains first.
        """
        final = rewards[-1] if rewards else root_reward
        if self.backup_rule == "mean" and path:
            tail = np.asarray(rewards + [final] * (self.depth_limit - len(rewards)))
            samples = np.cumsum(tail[::-1])[::-1] / np.arange(len(tail), 0, -1)
        for j, (node_id, a) in enumerate(path):
            node = self.nodes[node_id]
            node.n[a] += 1
            sample = samples[j] if self.backup_rule == "mean" else final
            node.w[a] += sample
            if sample > node.best[a]:
                node.best[a] = sample
        self.counters.simulations += 1

    def simulate(self, c):
        """One UCT simulation: descend with Eq. 1, expand one edge, roll out, back up."""
        node_id, path, rewards = 0, [], []
        while True:
            node = self.nodes[node_id]
            if node.done or node.depth == self.depth_limit or node.legal is None:
                break
            if node.unexpanded:
                a = _pick(self.rng, node.unexpanded)
                self.sim.set_state(node.snap)
                path.append((node_id, a))
                child, x, rew, dn, tr = self.expand(node_id, a)
                rewards.append(rew)
                rewards += self.rollout(child, x, rew, dn, tr)
                break
            if node.legal_idx.size == 0:
                break
            a = _ucb_choice(
                node.n, node.w, node.legal_idx, c, self.rng, node.best if self.value_rule == "best" else None
            )
            path.append((node_id, a))
            node_id = node.children[a]
            rewards.append(self.nodes[node_id].reward)
        self.backup(path, rewards, self.nodes[0].reward)

    def trace(self, level, root_x, root_idx, best, next_x, done):
        """This level's LevelTrace, after its search and real step."""
        root = self.nodes[0]
        values = np.full(self.n_actions, np.nan)
        v = root.w[root_idx] / root.n[root_idx] if self.value_rule == "average" else root.best[root_idx]
        values[root_idx] = v
        return LevelTrace(
            level=level,
            depth_limit=self.depth_limit,
            root_features=root_x.copy(),
            root_legal=root.legal,
            nodes=tuple(self.rec_nodes),
            expansions=tuple(self.rec_exp),
            rollouts=tuple(self.rec_roll),
            root_values=values,
            root_counts=root.n.copy(),
            chosen_action=best,
            next_features=next_x.copy(),
            next_done=done,
        )


def search(
    sim: Simulator,
    legal_fn: LegalFn,
    rng: np.random.Generator,
    *,
    horizon: int = 4,
    exploration: float = 1.0 / math.sqrt(2.0),
    simulations_per_legal: int = 4,
    scale: np.ndarray,
    rho: float,
    final_exploration: float | None = None,
    rollout: Callable[[np.ndarray], int] | None = None,
    backup: str = "final",
    value: str = "average",
    record_trace: bool = False,
    prefer: Callable[[np.ndarray], np.ndarray] | None = None,
    tolerance: float = 0.0,
) -> SearchResult:
    """UCT from the simulator's current state s_t (Sec. IV step 2, Eq. 1).

    Args:
        sim: at s_t; restored to s_t on return.
        legal_fn: features (D,) → legal set (Eq. 2 with ε); called once per tree node
            at its creation (not for leaves: ``done`` or at the depth limit) and once
            per later rollout state (a new node's own set serves its first rollout step).
        rng: every random choice of the search.
        horizon: H, levels and the window [t, t+H]; level h looks H − h + 1 steps ahead.
        exploration: C of Eq. 1 (the paper gives no value; 1/√2 is a common choice
            for rewards in [0, 1]).
        simulations_per_legal: UCT simulations per legal root action after each root
            action has been expanded once.
        scale: (D,) one action step per feature, for the ρ comparison.
        rho: ρ of the node comparison (Sec. IV).
        final_exploration: C used for the choice of a*_h; None → ``exploration``,
            i.e. Eq. 1 as the paper writes it. 0 → the best mean value.
        rollout: the rollout policy, features (D,) → action; None → uniformly random
            legal actions (the paper's UCT).
        backup: "final" — V is the mean final reward of the simulations (the paper); "mean" — the mean
            reward along each simulation after the edge (``_Level.backup``).
        value: the V of Eq. 1: "average" — the mean of an edge's samples (UCT); "best" — its best sample,
            the value of the best window found through it (exact for a deterministic simulator); with
            ``final_exploration == 0`` a*_h is then the first of exactly tied actions (the same state gets
            the same label whatever the seed).
        record_trace: keep a LevelTrace per level (features, legal sets, rollouts).
        prefer: features (D,) → (A,) scores (e.g. π_{i-1}'s probabilities). With ``value == "best"`` and
            ``final_exploration == 0``, a*_h is then the preferred action among the legal ones whose value is
            within ``tolerance`` of the best (ties to the first); ``tolerance`` 0 or no ``prefer``: the best.

    Returns:
        SearchResult with D_new = (states (h, D), actions (h,)), h ≤ H.
    """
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
    start = time.perf_counter()
    origin = sim.get_state()
    root_x = np.array(sim.features(), dtype=np.float64)
    if root_x.ndim != 1:
        raise ValueError(f"sim.features() must have shape (D,), got {root_x.shape}")
    s, r = validate_scale(scale, root_x.shape[0]), validate_rho(rho)
    counters = _Counters()
    states, actions, values, traces = [], [], [], []
    root_snap, root_reward, done = origin, 0.0, False
    for level in range(1, int(horizon) + 1):
        tree = _Level(
            sim, legal_fn, rng, s, r, int(horizon) - level + 1, counters, record_trace, rollout, backup, value
        )
        root_legal = tree.legal_at(root_x)
        root_idx = np.flatnonzero(root_legal.mask)
        if root_idx.size == 0:
            raise ValueError(
                f"legal_fn marked no action legal at the level-{level} root; the STA "
                "must keep at least the most afforded action legal (Eq. 2)"
            )
        tree.add_root(root_snap, root_x, root_reward, root_legal)
        # The first n_legal simulations expand each legal root action once (unexpanded
        # actions come first), then the UCT budget of simulations_per_legal × n_legal.
        for _ in range((1 + int(simulations_per_legal)) * root_idx.size):
            tree.simulate(c)
        root = tree.nodes[0]
        if value == "best" and c_final == 0:  # the best window found; exact ties go to the first action
            best = int(root_idx[np.argmax(root.best[root_idx])])
            if prefer is not None and tolerance > 0:  # near-ties go to the preferred action
                near = root_idx[root.best[root_idx] >= root.best[best] - tolerance]
                best = int(near[np.argmax(np.asarray(prefer(root_x))[near])])
        else:
            best = _ucb_choice(root.n, root.w, root_idx, c_final, rng, root.best if value == "best" else None)  # Eq. 1
        sim.set_state(root_snap)
        next_x, next_r, done = sim.step(best)
        next_x, done = np.array(next_x, dtype=np.float64), bool(done)
        states.append(root_x)
        actions.append(best)
        values.append(root.w[best] / root.n[best] if value == "average" else root.best[best])
        if record_trace:
            traces.append(tree.trace(level, root_x, root_idx, best, next_x, done))
        if done or level == horizon:
            break
        root_x, root_reward, root_snap = next_x, float(next_r), sim.get_state()
    sim.set_state(origin)
    return SearchResult(
        states=np.stack(states),
        actions=np.asarray(actions, dtype=np.int64),
        values=np.asarray(values, dtype=np.float64),
        expanded_affordance=counters.by_reason[_REASON_AFFORDANCE],
        expanded_random=counters.by_reason[_REASON_RANDOM],
        expanded_all=counters.by_reason[_REASON_ALL],
        rollout_steps=counters.rollout_steps,
        simulations=counters.simulations,
        legal_calls=counters.legal_calls,
        seconds=time.perf_counter() - start,
        n_levels=len(actions),
        done=done,
        trace=tuple(traces),
    )
