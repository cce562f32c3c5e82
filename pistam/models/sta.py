"""Spatio-temporal affordances: one Gaussian mixture per action (paper Sec. III, IV, V-A).

The signature ``theta`` holds, for every action ``j``, a mixture
``theta(j) = <pi, mu, Sigma>`` over the state vector, fitted by maximum likelihood
on the states labelled with that action (Eq. 3). ``log_affordances`` evaluates
``f_a(s)`` for all actions at once and ``legal_actions`` applies the adaptive
threshold of Eq. 2 plus epsilon-random legalisation.

Units. Features are standardised with a per-feature ``shift`` (dataset mean) and
``scale`` (dataset std; 1 for constant features) computed from the whole dataset.
The mixtures live in standardised units (``means``, ``precisions_cholesky`` are
exactly sklearn's ``means_`` / ``precisions_cholesky_`` fitted on the standardised
states), but ``log_affordances`` returns the density in ORIGINAL feature units:
``log f_a(s) = GaussianMixture.score_samples(z) - sum(log(scale))`` with
``z = (s - shift) / scale`` (the Jacobian of the standardisation). The Jacobian is
common to all actions, so it does not change the legal set of Eq. 2.

Encoding. ``encoding="raw"`` (the paper's θ) is a mixture over every raw feature. ``encoding="handover"``
maps the raw state through ``pistam.models.encoding.encode`` first: the mixture is over the continuous encoded
features and each bit (hands closed, attention) has a Bernoulli factor per action (additive smoothing
``bit_smoothing``, 1e-4 by default: a bit never seen with an action costs about 9 + log n nats) —
``f_a(s) = GMM_a(c) · Π_j Bern(b_j; p_aj)`` — so a bit never turns a density into a near-delta, and the
attention bit still separates actions seen with and without eye contact (the social rule's prior).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from pistam.artifacts import read_npz, save_npz_atomic
from pistam.config import Config
from pistam.config_checks import ENCODINGS
from pistam.models.encoding import bernoulli_log_likelihood, bernoulli_log_p, split
from pistam.models.mixture import _Prepared, fit_mixtures, mixture_log_density, prepare_mixtures, standardisation
from pistam.uct.legal import REASON_AFFORDANCE, REASON_ALL, REASON_RANDOM

_LOG_2 = float(np.log(2.0))
_ARRAY_KEYS = ("weights", "means", "precisions_cholesky", "n_components", "n_samples", "shift", "scale")
_THETA_KEYS = (*_ARRAY_KEYS, "action_names", "feature_names")
DEFAULTS = Config()
"""Where ``fit_theta``'s settings take their defaults: the default run's ``Config`` (``k_max``, ``reg_covar``,
``theta_encoding``, ``theta_shrinkage``, ``affordance``)."""


# ----------------------------------------------------------------------------- theta


@dataclass(frozen=True, eq=False)
class Theta:
    """Affordance signature theta = <pi, mu, Sigma> per action (Sec. V-A), ``A`` actions.

    ``weights (A, K)``, ``means (A, K, D)`` and ``precisions_cholesky (A, K, D, D)``
    are in standardised units (see the module docstring); ``n_components (A,)`` is 0
    for an inactive action; ``n_samples (A,)`` counts the labelled states;
    ``shift (D,)`` and ``scale (D,)`` standardise a state as ``(s - shift) / scale``.
    Arrays are stored as read-only copies.
    """

    weights: np.ndarray
    means: np.ndarray
    precisions_cholesky: np.ndarray
    n_components: np.ndarray
    n_samples: np.ndarray
    shift: np.ndarray
    scale: np.ndarray
    action_names: tuple[str, ...]
    feature_names: tuple[str, ...]
    encoding: str = "raw"
    """"raw" — the mixtures are over ``feature_names``; "handover" — over the encoded continuous features, with
    ``bit_log_p`` for the bits (module docstring). ``feature_names`` always names the raw input."""
    bit_log_p: np.ndarray | None = None
    """(A, B, 2) log probability of each bit being 0 / 1 per action (encoding "handover")."""

    def __post_init__(self):
        ints = ("n_components", "n_samples")
        for key in _ARRAY_KEYS:
            arr = np.array(getattr(self, key), dtype=np.int64 if key in ints else np.float64)
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        object.__setattr__(self, "action_names", tuple(str(a) for a in self.action_names))
        object.__setattr__(self, "feature_names", tuple(str(f) for f in self.feature_names))
        if self.encoding not in ENCODINGS:
            raise ValueError(f"Theta.encoding must be one of {ENCODINGS}, got {self.encoding!r}")
        bits = np.zeros((len(self.action_names), 0, 2)) if self.bit_log_p is None else self.bit_log_p
        bits = np.array(bits, dtype=np.float64)
        bits.setflags(write=False)
        object.__setattr__(self, "bit_log_p", bits)
        a, d = len(self.action_names), len(self.feature_names)
        if self.encoding != "raw":
            from pistam.models.encoding import BIT_COLUMNS, ENCODED_NAMES

            d = len(ENCODED_NAMES) - len(BIT_COLUMNS)
            if bits.shape != (a, len(BIT_COLUMNS), 2) or not np.all(np.isfinite(bits)):
                raise ValueError(f"Theta.bit_log_p must be finite with shape {(a, len(BIT_COLUMNS), 2)}")
        k = self.weights.shape[1] if self.weights.ndim == 2 else -1
        shapes = ((a, k), (a, k, d), (a, k, d, d), (a,), (a,), (d,), (d,))
        for key, shape in zip(_ARRAY_KEYS, shapes, strict=True):
            if getattr(self, key).shape != shape:
                raise ValueError(
                    f"Theta.{key} has shape {getattr(self, key).shape}, expected {shape} "
                    f"for A={a} action_names, D={d} feature_names, K={k}; fix the arrays "
                    "or the name tuples so they agree"
                )
        if np.any(self.scale <= 0) or not np.all(np.isfinite(self.scale)):
            raise ValueError("Theta.scale must be finite and > 0; use 1 for constant features")
        for key in ("weights", "means", "precisions_cholesky", "shift"):
            if not np.all(np.isfinite(getattr(self, key))):
                raise ValueError(f"Theta.{key} must be finite (it holds NaN or inf)")
        if np.any(self.weights < 0) or np.any(self.n_samples < 0):
            raise ValueError("Theta.weights and Theta.n_samples must be >= 0")
        if np.any(self.n_components < 0) or np.any(self.n_components > max(k, 0)):
            raise ValueError(f"Theta.n_components must lie in [0, {k}] (K components per action)")

    @property
    def n_actions(self) -> int:
        return len(self.action_names)

    @property
    def active(self) -> np.ndarray:
        """``(A,)`` bool: actions with a fitted mixture (others have affordance 0)."""
        return self.n_components > 0

    @cached_property
    def _prepared(self) -> _Prepared:
        p = prepare_mixtures(self.weights, self.means, self.precisions_cholesky)
        return p._replace(log_norm=p.log_norm - np.log(self.scale).sum())

    def save(self, path: str | os.PathLike) -> None:
        """Write theta to ``path`` as .npz atomically (temp file + ``os.replace``)."""
        arrays = {key: getattr(self, key) for key in _ARRAY_KEYS}
        arrays["action_names"] = np.array(self.action_names, dtype=str)
        arrays["feature_names"] = np.array(self.feature_names, dtype=str)
        arrays["encoding"] = np.array(self.encoding, dtype=str)
        arrays["bit_log_p"] = self.bit_log_p
        save_npz_atomic(path, arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Theta:
        """Read a theta written by ``save`` (``allow_pickle=False``); anything else raises one ValueError."""
        data = read_npz(path, "theta")
        missing = [key for key in _THETA_KEYS if key not in data]
        if missing:
            raise ValueError(f"{path} is not a pistam theta file: missing {missing}; write it with Theta.save")
        fields = {key: data[key] for key in _THETA_KEYS}
        if "encoding" in data:  # files written before "raw" was the name store "" for it
            fields["encoding"] = str(data["encoding"]) or "raw"
            fields["bit_log_p"] = data["bit_log_p"]
        try:
            fields["action_names"] = tuple(fields["action_names"].tolist())
            fields["feature_names"] = tuple(fields["feature_names"].tolist())
            return cls(**fields)
        except (TypeError, ValueError) as error:
            raise ValueError(f"{path} is not a pistam theta file: {error}") from None


def _check_fit_inputs(states, actions, action_names, feature_names) -> tuple[np.ndarray, np.ndarray]:
    """``states (n, D)`` as float64 and ``actions (n,)``, refused with a message unless they are a dataset that
    ``fit_theta`` can fit (D = ``len(feature_names)``, integer labels in ``[0, len(action_names))``)."""
    states = np.asarray(states, dtype=np.float64)
    actions = np.asarray(actions)
    a, d = len(action_names), len(feature_names)
    if a < 1 or d < 1:
        raise ValueError(f"need at least one action and one feature name, got A={a}, D={d}")
    if states.ndim != 2 or states.shape[1] != d:
        raise ValueError(f"states must have shape (n, {d}) to match feature_names, got {states.shape}")
    if actions.shape != (len(states),):
        raise ValueError(f"actions must have shape ({len(states)},) like states, got {actions.shape}")
    if len(states) == 0:
        raise ValueError("cannot fit theta on an empty dataset; collect state-action pairs first")
    if not np.all(np.isfinite(states)):
        bad = sorted({feature_names[i] for i in np.nonzero(~np.isfinite(states))[1]})
        raise ValueError(f"states contain NaN or inf in features {bad}; clean or drop those rows")
    if not np.issubdtype(actions.dtype, np.integer):
        raise ValueError(f"actions must be integer action indices, got dtype {actions.dtype}")
    if actions.min() < 0 or actions.max() >= a:
        raise ValueError(
            f"action labels must lie in [0, {a}) (one per action_names), got range [{actions.min()}, {actions.max()}]"
        )
    return states, actions


def fit_theta(
    states,
    actions,
    *,
    action_names,
    feature_names,
    k_max: int = DEFAULTS.k_max,
    reg_covar: float = DEFAULTS.reg_covar,
    min_samples: int = 2,
    min_samples_per_component: int = 8,
    encoding: str = DEFAULTS.theta_encoding,
    bit_smoothing: float = 1e-4,
    joint: bool = DEFAULTS.affordance == "joint",
    shrinkage: float = DEFAULTS.theta_shrinkage,
    seed: int,
) -> Theta:
    """Fit the affordance signature: one mixture per action (Eq. 3). The settings default to the default run's
    (``DEFAULTS``); the paper's θ is ``encoding="raw"``, ``shrinkage=0`` (``Config.paper()``).

    ``states (n, D)`` floats, ``actions (n,)`` ints in ``[0, A)`` with
    ``A = len(action_names)`` and ``D = len(feature_names)``. Standardises with
    ``standardisation(states)`` and fits with ``fit_mixtures`` (BIC over at most
    ``k_max`` components, ``reg_covar`` in standardised units, actions with fewer
    than ``min_samples`` states inactive). ``seed`` seeds a ``numpy.random.Generator``
    from which sklearn's integer ``random_state`` per action is drawn.

    ``joint`` False gives the paper's f_a(s) = p(s | a), each action's mixture normalised on its own states;
    True scales each action's mixture weights by its share of the labels, n_a / n, so that f_a(s) = p(s, a)
    and Eq. 2 compares actions as a classifier would (λ = ½ max_a p(a | s) · p(s)).

    ``shrinkage`` κ pulls each component's covariance towards unit variance as κ pseudo-samples would
    (``pistam.models.mixture.shrink_covariances``): an action seen at a handful of states gets a mixture about as wide
    as the data, one seen at hundreds keeps its own. 0: maximum likelihood (Eq. 3).
    """
    states, actions = _check_fit_inputs(states, actions, action_names, feature_names)
    mps = min_samples_per_component
    if k_max < 1 or min_samples < 1 or mps < 1 or not reg_covar > 0:
        raise ValueError(
            "k_max, min_samples, min_samples_per_component must be >= 1 and reg_covar > 0, "
            f"got {k_max}, {min_samples}, {mps}, {reg_covar}"
        )
    if not (isinstance(shrinkage, (int, float)) and 0.0 <= shrinkage < np.inf):
        raise ValueError(f"shrinkage must be a finite number >= 0, got {shrinkage!r}")
    if encoding not in ENCODINGS:
        raise ValueError(f"encoding must be one of {ENCODINGS}, got {encoding!r}")
    a = len(action_names)
    continuous, bits = split(states, encoding)
    bit_log_p = None
    if encoding != "raw":
        bit_log_p = bernoulli_log_p(bits, actions.astype(np.int64), a, smoothing=bit_smoothing)
    shift, scale = standardisation(continuous)
    kw = dict(k_max=k_max, reg_covar=reg_covar, min_samples=min_samples, rng=np.random.default_rng(seed))
    z = (continuous - shift) / scale
    mix = fit_mixtures(z, actions.astype(np.int64), a, **kw, min_samples_per_component=mps, shrinkage=shrinkage)
    if joint:
        share = np.bincount(actions.astype(np.int64), minlength=a) / len(actions)
        mix = mix._replace(weights=mix.weights * share[:, None])
    return Theta(*mix, shift, scale, tuple(action_names), tuple(feature_names), encoding, bit_log_p)


def log_affordances(theta: Theta, states) -> np.ndarray:
    """``log f_a(s)`` for all actions, ``(n, A)``, or ``(A,)`` for one state ``(D,)``.

    Density in original feature units (module docstring): ``log sum_k pi_k
    N(z; mu_k, Sigma_k) - sum(log scale)`` with ``z = (s - shift) / scale``. This is
    the STA function ``f_{E,a}(s, theta)`` used by Eq. 2. Inactive actions give -inf.
    """
    s = np.asarray(states, dtype=np.float64)
    single = s.ndim == 1
    z = s.reshape(1, -1) if single else s
    d = len(theta.feature_names)
    if z.ndim != 2 or z.shape[1] != d:
        raise ValueError(f"states must have shape ({d},) or (n, {d}) to match theta, got {s.shape}")
    if not np.isfinite(z).all():
        raise ValueError("states contain NaN or inf; affordances are undefined there")
    continuous, bits = split(z, theta.encoding)
    out = mixture_log_density((continuous - theta.shift) / theta.scale, theta._prepared)
    out = out + bernoulli_log_likelihood(theta.bit_log_p, bits)
    return out[0] if single else out


# ----------------------------------------------------------------------------- legal actions


@dataclass(frozen=True, eq=False)
class LegalSet:
    """Legal actions in one state: ``mask (A,)`` bool, ``reason (A,)`` int8 (``REASON_*``),
    ``log_f (A,)`` the log-affordances used (zeros for the baseline), ``log_threshold``
    the log of lambda in Eq. 2 (-inf when no threshold applies)."""

    mask: np.ndarray
    reason: np.ndarray
    log_f: np.ndarray
    log_threshold: float

    @property
    def legal_indices(self) -> np.ndarray:
        """Indices of the legal actions, ascending, ``(n_legal,)``."""
        return np.flatnonzero(self.mask)


def legal_actions(
    log_f,
    *,
    epsilon: float,
    rng: np.random.Generator,
    n_actions: int | None = None,
    top: int = 0,
    epsilon_inactive: float | None = None,
) -> LegalSet:
    """Legal actions by Eq. 2: ``lambda = 1/2 max_a f_a(s)``, legal iff ``f_a > lambda``.

    ``top`` k > 0 lowers λ to the k-th largest f_a(s) where that is below ½ f_max, so that at least the k most
    afforded actions are legal by affordance (ties at the k-th value included; inactive actions, f = 0, never
    are); 0 is Eq. 2 alone.

    ``log_f (A,)`` from ``log_affordances`` (compared in log space:
    ``log f_a > max log f - log 2``). Every action not legal by affordance is made
    legal with probability ``epsilon``. ``rng.random(A)`` is drawn for every action on
    every call, so the random stream advances identically whatever the mask. If all
    actions are inactive (max is -inf) none is legal by affordance. At least one
    action is always legal: the argmax is legal by affordance whenever it is finite;
    if every action is -inf and none was drawn, one action is chosen uniformly with
    ``rng.integers`` (reason random; this extra draw happens only in that case). ``n_actions``, when given,
    is the A that ``log_f`` must have. ``epsilon_inactive``, when given, replaces ``epsilon`` for the inactive
    actions (f = 0: θ has no mixture for them); the draws are the same.
    """
    log_f = np.asarray(log_f, dtype=np.float64)
    if log_f.ndim != 1 or len(log_f) == 0:
        raise ValueError(f"log_f must be a non-empty 1-D array (A,), got shape {log_f.shape}")
    if n_actions is not None and len(log_f) != n_actions:
        raise ValueError(f"log_f has {len(log_f)} entries, expected one per action ({n_actions})")
    if not (log_f < np.inf).all():  # catches NaN and +inf in one pass
        raise ValueError("log_f contains NaN or +inf; pass log_affordances(theta, state) for one state")
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"epsilon must be in [0, 1], got {epsilon}")
    if epsilon_inactive is not None and not 0.0 <= epsilon_inactive <= 1.0:
        raise ValueError(f"epsilon_inactive must be in [0, 1], got {epsilon_inactive}")
    n = len(log_f)
    if isinstance(top, bool) or not isinstance(top, (int, np.integer)) or not 0 <= top <= n:
        raise ValueError(f"top must be an int in [0, {n}] (the number of actions), got {top!r}")
    best = float(np.maximum.reduce(log_f))
    log_threshold = best - _LOG_2 if best > -np.inf else -np.inf
    active = log_f[log_f > -np.inf]
    if top > 0 and active.size:  # the k-th largest of the active actions (all of them when fewer are active)
        k = min(top, active.size)
        kth = float(np.partition(active, active.size - k)[active.size - k])
        # λ just below the k-th value where that is lower, so that "f_a > λ" still reads as Eq. 2
        log_threshold = min(log_threshold, float(np.nextafter(kth, -np.inf)))
    by_affordance = log_f > log_threshold  # all False when every action is -inf
    chance = epsilon if epsilon_inactive is None else np.where(log_f > -np.inf, epsilon, epsilon_inactive)
    by_random = (rng.random(n) < chance) & ~by_affordance
    if not (by_affordance.any() or by_random.any()):
        by_random[rng.integers(n)] = True
    reason = by_affordance * np.int8(REASON_AFFORDANCE) + by_random * np.int8(REASON_RANDOM)
    return LegalSet(by_affordance | by_random, reason, log_f, log_threshold)


def all_legal(n_actions: int) -> LegalSet:
    """Baseline without affordances: every action legal, reason ``"all"``."""
    if n_actions < 1:
        raise ValueError(f"n_actions must be >= 1, got {n_actions}")
    return LegalSet(
        np.ones(n_actions, dtype=bool),
        np.full(n_actions, REASON_ALL, dtype=np.int8),
        np.zeros(n_actions),
        -np.inf,
    )
