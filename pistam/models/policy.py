"""The policy pi_i: a Bayes classifier with one Gaussian mixture per action (Sec. IV, V-A), or any classifier.

"The policy is learned through GMM classification" (Sec. V-A): class-conditional
mixtures ``p(x | y)`` fitted as in ``pistam.models.sta.fit_mixtures`` plus empirical log
class priors; ``predict_proba = softmax(log prior + log p(x | y))``.

With ``encoding="handover"`` the policy first maps the raw state to ``pistam.models.encoding``'s continuous
features and bits, and models each bit with a Bernoulli factor per class (Laplace-smoothed) next to the
mixture of the continuous part: ``p(x | y) = GMM_y(c) · Π_j Bern(b_j; p_yj)``. ``encoding="raw"`` is the
paper-literal GMM over every raw feature. The parameters default to the default run's GMM settings (``DEFAULTS``:
``Config()``'s ``policy_k_max`` and ``policy_reg_covar``).

Sec. IV calls the policy "a (generic) classifier": ``make_policy`` also builds scikit-learn classifiers
behind the same encoding, saved with ``skops.io`` (no pickle); ``load`` reads either kind back.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from pistam.artifacts import atomic_path, read_npz, save_npz_atomic
from pistam.config import Config
from pistam.config_checks import CLASS_WEIGHTS, ENCODINGS, GMM_ENCODINGS, POLICIES
from pistam.env.features import N_FEATURES
from pistam.models.encoding import HandoverEncoding, bernoulli_log_likelihood, bernoulli_log_p, split
from pistam.models.mixture import fit_mixtures, mixture_log_density, prepare_mixtures, standardisation

_ARRAYS = (
    "classes_",
    "class_log_prior_",
    "weights_",
    "means_",
    "precisions_cholesky_",
    "n_components_",
    "n_samples_",
    "shift_",
    "scale_",
    "bit_log_p_",
)
_PARAMS = ("k_max", "reg_covar", "min_samples_per_component", "encoding")
DEFAULTS = Config()
"""Where ``GMMPolicy`` and ``make_policy`` take their defaults: the default run's ``Config`` (``policy_k_max``,
``policy_reg_covar``, the encoding of its ``policy``, ``class_weight``)."""


class GMMPolicy(ClassifierMixin, BaseEstimator):
    """Gaussian-mixture Bayes classifier over states (the paper's GMM classification).

    Parameters
    ----------
    k_max : int
        Most mixture components per class, chosen by BIC (see ``fit_mixtures``).
    reg_covar : float
        Added to covariance diagonals, in standardised units (features are
        standardised with the training mean/std; constant features get scale 1).
    min_samples_per_component : int
        A class needs this many samples per component for ``k > 1``.
    encoding : "raw" or "handover" (``pistam.config_checks.ENCODINGS``)
        "raw": a mixture over every input feature (the paper's GMM classification). "handover": inputs are
        raw handover states (n, 36), encoded by ``pistam.models.encoding.encode``; the bits get Bernoulli factors.
    class_weight : "none", "balanced" (``pistam.config_checks.CLASS_WEIGHTS``) or dict label → weight
        "none": the class prior is the label share n_c / n (GMM classification). "balanced": every class gets
        the same prior (scikit-learn's ``class_weight="balanced"``, weights n / (C n_c)), so that a rare label
        (closing the hand happens a few times per episode) wins where its own density is high. A dict w:
        prior ∝ w_c · n_c. Saved policies keep the resulting prior (``class_log_prior_``).
    random_state : int, numpy.random.Generator or None
        Seeds the ``Generator`` from which sklearn's integer seeds are drawn.
        ``None`` uses fresh OS entropy (not reproducible).

    Attributes
    ----------
    classes_ : (C,) sorted labels seen in ``fit``; every one gets a mixture (a class
        with one sample gets a single Gaussian at it with ``reg_covar * I``).
    class_log_prior_ : (C,) ``log(n_c / n)``.
    weights_, means_, precisions_cholesky_ : (C, K), (C, K, D), (C, K, D, D) padded
        mixtures in standardised units, ``K = k_max``.
    n_components_, n_samples_ : (C,) ints.
    shift_, scale_ : (D,) standardisation of the continuous part.
    bit_log_p_ : (C, B, 2) log Bernoulli probabilities of each bit being 0 / 1 per class (B = 0 without
        an encoding).
    n_features_in_ : int.
    """

    def __init__(
        self,
        k_max=DEFAULTS.policy_k_max,
        reg_covar=DEFAULTS.policy_reg_covar,
        min_samples_per_component=8,
        encoding=GMM_ENCODINGS["gmm"],
        class_weight=DEFAULTS.class_weight,
        random_state=None,
    ):
        self.k_max = k_max
        self.reg_covar = reg_covar
        self.min_samples_per_component = min_samples_per_component
        self.encoding = encoding
        self.class_weight = class_weight
        self.random_state = random_state

    def fit(self, X, y):
        """Fit the class-conditional mixtures by maximum likelihood on ``X (n, D)``, ``y (n,)``."""
        X, y = validate_data(self, X, y, dtype=np.float64)
        check_classification_targets(y)
        if (
            isinstance(self.k_max, bool)
            or int(self.k_max) != self.k_max
            or not 1 <= int(self.k_max) <= 50
            or int(self.min_samples_per_component) < 1
            or not 0 < self.reg_covar < 1e6
        ):
            raise ValueError(
                "k_max must be an int in [1, 50], min_samples_per_component >= 1 and reg_covar > 0 (and < 1e6), "
                f"got {self.k_max}, {self.min_samples_per_component}, {self.reg_covar}"
            )
        if self.encoding not in ENCODINGS:
            raise ValueError(f"encoding must be one of {ENCODINGS}, got {self.encoding!r}")
        if not (self.class_weight in CLASS_WEIGHTS or isinstance(self.class_weight, dict)):
            raise ValueError(
                f"class_weight must be one of {CLASS_WEIGHTS} or a dict label → weight, got {self.class_weight!r}"
            )
        self.classes_, labels = np.unique(y, return_inverse=True)
        cont, bits = split(X, self.encoding)
        self.bit_log_p_ = bernoulli_log_p(bits, labels, len(self.classes_), smoothing=1.0)  # Laplace
        self.shift_, self.scale_ = standardisation(cont)
        mix = fit_mixtures(
            (cont - self.shift_) / self.scale_,
            labels,
            len(self.classes_),
            k_max=int(self.k_max),
            reg_covar=float(self.reg_covar),
            min_samples=1,
            min_samples_per_component=int(self.min_samples_per_component),
            rng=_generator(self.random_state),
        )
        self.weights_, self.means_, self.precisions_cholesky_ = mix[:3]
        self.n_components_, self.n_samples_ = mix[3], mix[4]
        # the prior of class c is ∝ w_c · n_c: w = 1 (the label share), n / (C n_c) ("balanced": uniform), or given
        if isinstance(self.class_weight, dict):
            weights = np.array([float(self.class_weight.get(c, 1.0)) for c in self.classes_.tolist()])
            if not (np.all(np.isfinite(weights)) and np.all(weights > 0)):
                raise ValueError(f"class_weight values must be finite and > 0, got {self.class_weight!r}")
            mass = weights * self.n_samples_
        elif self.class_weight == "balanced":
            mass = np.ones(len(self.classes_))
        else:
            mass = self.n_samples_.astype(np.float64)
        self.class_log_prior_ = np.log(mass / mass.sum())
        return self

    def _joint_log_likelihood(self, X) -> np.ndarray:
        """``log prior + log p(x | y)``, ``(n, C)``."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        cont, bits = split(X, self.encoding)
        prepared = prepare_mixtures(self.weights_, self.means_, self.precisions_cholesky_)
        jll = self.class_log_prior_ + mixture_log_density((cont - self.shift_) / self.scale_, prepared)
        jll = jll + bernoulli_log_likelihood(self.bit_log_p_, bits)
        bad = np.isnan(jll).any(axis=1) | ~np.isfinite(jll).any(axis=1)
        if bad.any():
            rows = np.flatnonzero(bad)
            raise ValueError(
                f"states {rows[:5].tolist()} lie outside every class's support (largest |value| "
                f"{np.abs(X[rows]).max():.3g}); pass states of the world the policy was fitted on"
            )
        return jll

    def predict_log_proba(self, X) -> np.ndarray:
        """Log posterior class probabilities, ``(n, C)`` in the order of ``classes_``."""
        jll = self._joint_log_likelihood(X)
        jll = jll - jll.max(axis=1, keepdims=True)
        return jll - np.log(np.exp(jll).sum(axis=1, keepdims=True))

    def predict_proba(self, X) -> np.ndarray:
        """Posterior class probabilities ``softmax(log prior + log p(x | y))``, ``(n, C)``."""
        return np.exp(self.predict_log_proba(X))

    def predict(self, X) -> np.ndarray:
        """Most probable class per row, ``(n,)``."""
        jll = self._joint_log_likelihood(X)  # checks fitted before classes_ is touched
        return self.classes_[np.argmax(jll, axis=1)]

    def save(self, path: str | os.PathLike) -> None:
        """Write the fitted policy to ``path`` as .npz (no pickle; atomic replace)."""
        check_is_fitted(self)
        classes = self.classes_
        if classes.dtype == object:
            if not all(isinstance(c, str) for c in classes):
                raise ValueError("only numeric or str class labels can be saved without pickle")
            classes = classes.astype(str)
        arrays = {key: getattr(self, key) for key in _ARRAYS}
        arrays["classes_"] = classes
        arrays.update({key: np.asarray(getattr(self, key)) for key in _PARAMS if key != "encoding"})
        arrays["encoding"] = np.asarray(self.encoding)
        # "" is "none" or a dict (kept in class_log_prior_), as in every policy file written so far
        weight = self.class_weight if isinstance(self.class_weight, str) and self.class_weight != "none" else ""
        arrays["class_weight"] = np.asarray(weight)
        if hasattr(self, "feature_names_in_"):
            arrays["feature_names_in_"] = self.feature_names_in_.astype(str)
        save_npz_atomic(path, arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> GMMPolicy:
        """Read a policy written by ``save`` (``allow_pickle=False``).

        ``random_state`` is not stored (it only matters for refitting); str labels
        come back as a fixed-width str array.
        """
        data = read_npz(path, "policy")
        missing = [key for key in _ARRAYS + _PARAMS if key not in data]
        if missing:
            raise ValueError(f"{path} is not a pistam policy file: missing {missing}; write it with GMMPolicy.save")
        try:
            params = {key: data[key].item() for key in _PARAMS}
            params["encoding"] = str(params["encoding"]) or "raw"  # older files store "" for "raw"
            params["class_weight"] = (str(data["class_weight"]) if "class_weight" in data else "") or "none"
            if params["encoding"] not in ENCODINGS:
                raise ValueError(f"encoding must be one of {ENCODINGS}, got {params['encoding']!r}")
            policy = cls(**params)
            _check_arrays(data, params["encoding"])
        except (TypeError, ValueError) as error:
            raise ValueError(f"{path} is not a pistam policy file: {error}") from None
        for key in _ARRAYS:
            setattr(policy, key, data[key])
        if "feature_names_in_" in data:
            policy.feature_names_in_ = data["feature_names_in_"].astype(object)
        policy.n_features_in_ = N_FEATURES if policy.encoding != "raw" else policy.shift_.shape[0]
        return policy


def _check_arrays(data: dict[str, np.ndarray], encoding: str) -> None:
    """Raise ValueError unless a saved GMMPolicy's arrays agree in shape and are finite."""
    c = data["classes_"].shape[0] if data["classes_"].ndim == 1 else -1
    k = data["weights_"].shape[1] if data["weights_"].ndim == 2 else -1
    d = data["shift_"].shape[0] if data["shift_"].ndim == 1 else -1
    b = 0
    if encoding != "raw":
        from pistam.models.encoding import BIT_COLUMNS, ENCODED_NAMES

        b = len(BIT_COLUMNS)
        if d != len(ENCODED_NAMES) - b:
            raise ValueError(f"shift_ has {d} features, the {encoding!r} encoding {len(ENCODED_NAMES) - b}")
    shapes = dict(
        class_log_prior_=(c,),
        weights_=(c, k),
        means_=(c, k, d),
        precisions_cholesky_=(c, k, d, d),
        n_components_=(c,),
        n_samples_=(c,),
        scale_=(d,),
        bit_log_p_=(c, b, 2),
    )
    for key, shape in shapes.items():
        if data[key].shape != shape:
            raise ValueError(f"{key} has shape {data[key].shape}, expected {shape} (C={c} classes, K={k}, D={d})")
        if not np.all(np.isfinite(data[key])):
            raise ValueError(f"{key} holds NaN or inf")
    if not np.all(data["scale_"] > 0):
        raise ValueError("scale_ must be > 0")


def _generator(random_state) -> np.random.Generator:
    """A Generator from ``random_state`` (int, Generator, RandomState or None)."""
    if isinstance(random_state, np.random.RandomState):
        return np.random.default_rng(random_state.randint(2**31 - 1))
    return np.random.default_rng(random_state)


CLASSIFIERS = POLICIES
"""The classifiers ``make_policy`` builds: the GMM on the encoded state, the GMM on the raw state, and two
scikit-learn ensembles behind the same encoding."""


def make_policy(
    name: str = DEFAULTS.policy,
    *,
    k_max: int = DEFAULTS.policy_k_max,
    reg_covar: float = DEFAULTS.policy_reg_covar,
    class_weight: str = DEFAULTS.class_weight,
    estimators: int = DEFAULTS.policy_estimators,
    l2: float = DEFAULTS.policy_l2,
    random_state: int = 0,
):
    """An unfitted classifier π whose ``fit``/``predict`` take raw states ``(n, 36)`` (defaults: the default
    run's, ``DEFAULTS``).

    ``class_weight`` "none" or "balanced" (``CLASS_WEIGHTS``): see ``GMMPolicy``; the scikit-learn classifiers
    take it as their own ``class_weight`` (None for "none"); ``estimators`` is their size (``Config``'s
    ``policy_estimators``: boosting iterations or the forest's trees); ``l2`` the boosting's leaf regularisation
    (``policy_l2``).
    """
    if class_weight not in CLASS_WEIGHTS:
        raise ValueError(f"class_weight must be one of {CLASS_WEIGHTS}, got {class_weight!r}")
    if name in GMM_ENCODINGS:
        return GMMPolicy(
            k_max=k_max,
            reg_covar=reg_covar,
            encoding=GMM_ENCODINGS[name],
            class_weight=class_weight,
            random_state=random_state,
        )
    sklearn_weight = None if class_weight == "none" else class_weight
    if name == "random_forest":
        from sklearn.ensemble import RandomForestClassifier

        classifier = RandomForestClassifier(
            n_estimators=estimators, min_samples_leaf=2, class_weight=sklearn_weight, random_state=random_state
        )
    elif name == "hist_gradient_boosting":
        from sklearn.ensemble import HistGradientBoostingClassifier

        classifier = HistGradientBoostingClassifier(
            max_iter=estimators,
            learning_rate=0.1,
            l2_regularization=l2,
            class_weight=sklearn_weight,
            random_state=random_state,
        )
    else:
        raise ValueError(f"policy must be one of {CLASSIFIERS}, got {name!r}")
    from sklearn.pipeline import Pipeline

    return Pipeline([("encode", HandoverEncoding()), ("classify", classifier)])


_SKLEARN_CLASSIFIERS = ("RandomForestClassifier", "HistGradientBoostingClassifier")
TRUSTED_TYPES = (
    "pistam.models.encoding.HandoverEncoding",
    "sklearn.ensemble._forest.RandomForestClassifier",
    "sklearn.tree._classes.DecisionTreeClassifier",
    "sklearn.tree._tree.Tree",
    "sklearn.ensemble._hist_gradient_boosting.gradient_boosting.HistGradientBoostingClassifier",
    "sklearn.ensemble._hist_gradient_boosting.binning._BinMapper",
    "sklearn.ensemble._hist_gradient_boosting.predictor.TreePredictor",
    "sklearn._loss.loss.HalfMultinomialLoss",
    "sklearn._loss.loss.HalfBinomialLoss",
    "sklearn._loss.link.MultinomialLogit",
    "sklearn._loss.link.LogitLink",
    "sklearn._loss.link.Interval",
    "sklearn._loss._loss.CyHalfMultinomialLoss",
    "sklearn._loss._loss.CyHalfBinomialLoss",
    "sklearn.pipeline.Pipeline",
    "numpy.dtype",
    "builtins.slice",
    "collections.OrderedDict",
)
"""The only types ``load`` accepts in a ``.skops`` file; anything else is refused before it is built."""


def save(policy, path: str | os.PathLike) -> None:
    """Write a fitted π: a ``GMMPolicy`` as plain-array ``.npz``, any other classifier with ``skops.io``."""
    path = Path(path)
    if isinstance(policy, GMMPolicy):
        policy.save(path)
        return
    import skops.io as sio

    with atomic_path(path) as tmp:
        sio.dump(policy, tmp)


POLICY_FILES = ("policy.npz", "policy.skops")
"""The names an iteration folder's π is saved under: the GMM's plain arrays, any other classifier's skops file."""


def policy_file(policy) -> str:
    """The file name ``save`` should get for ``policy``."""
    return POLICY_FILES[0] if isinstance(policy, GMMPolicy) else POLICY_FILES[1]


def saved_policy(folder: str | os.PathLike) -> Path | None:
    """The π saved in an iteration ``folder`` (one of ``POLICY_FILES``), or None if it holds none."""
    return next((p for p in (Path(folder) / name for name in POLICY_FILES) if p.exists()), None)


def load(path: str | os.PathLike):
    """A saved π (``.npz``: ``GMMPolicy``; ``.skops``: a pipeline of ``TRUSTED_TYPES`` only), never unpickled.

    The estimator's ``predict`` takes raw states ``(n, 36)`` as ``env.step`` returns them.
    """
    path = Path(path)
    if path.suffix == ".npz":
        return GMMPolicy.load(path)
    if path.suffix != ".skops":
        raise ValueError(f"{path}: a saved policy is a .npz (GMMPolicy) or a .skops file (other classifiers)")
    import skops.io as sio

    untrusted = [t for t in sio.get_untrusted_types(file=path) if t not in TRUSTED_TYPES]
    if untrusted:
        raise ValueError(f"{path} holds types pistam does not trust: {untrusted}; refusing to load it")
    policy = sio.load(path, trusted=list(sio.get_untrusted_types(file=path)))
    steps = getattr(policy, "named_steps", {})
    if list(steps) != ["encode", "classify"] or type(steps["classify"]).__name__ not in _SKLEARN_CLASSIFIERS:
        raise ValueError(f"{path} is not a pistam policy (a make_policy pipeline); refusing to use it")
    return policy
