"""The policy pi_i: a Bayes classifier with one Gaussian mixture per action (Sec. IV, V-A).

"The policy is learned through GMM classification" (Sec. V-A): class-conditional
mixtures ``p(x | y)`` fitted as in ``pistam.sta.fit_mixtures`` plus empirical log
class priors; ``predict_proba = softmax(log prior + log p(x | y))``.
"""

from __future__ import annotations

import os

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from pistam.artifacts import save_npz_atomic
from pistam.mixture import fit_mixtures, mixture_log_density, prepare_mixtures, standardisation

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
)
_PARAMS = ("k_max", "reg_covar", "min_samples_per_component")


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
    shift_, scale_ : (D,) standardisation.
    n_features_in_ : int.
    """

    def __init__(self, k_max=3, reg_covar=1e-2, min_samples_per_component=8, random_state=None):
        self.k_max = k_max
        self.reg_covar = reg_covar
        self.min_samples_per_component = min_samples_per_component
        self.random_state = random_state

    def fit(self, X, y):
        """Fit the class-conditional mixtures by maximum likelihood on ``X (n, D)``, ``y (n,)``."""
        X, y = validate_data(self, X, y, dtype=np.float64)
        check_classification_targets(y)
        if int(self.k_max) < 1 or int(self.min_samples_per_component) < 1 or not self.reg_covar > 0:
            raise ValueError(
                "k_max and min_samples_per_component must be >= 1 and reg_covar > 0, got "
                f"{self.k_max}, {self.min_samples_per_component}, {self.reg_covar}"
            )
        self.classes_, labels = np.unique(y, return_inverse=True)
        self.shift_, self.scale_ = standardisation(X)
        mix = fit_mixtures(
            (X - self.shift_) / self.scale_,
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
        self.class_log_prior_ = np.log(self.n_samples_ / len(y))
        return self

    def _joint_log_likelihood(self, X) -> np.ndarray:
        """``log prior + log p(x | y)``, ``(n, C)``."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        prepared = prepare_mixtures(self.weights_, self.means_, self.precisions_cholesky_)
        return self.class_log_prior_ + mixture_log_density((X - self.shift_) / self.scale_, prepared)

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
        arrays.update({key: np.asarray(getattr(self, key)) for key in _PARAMS})
        if hasattr(self, "feature_names_in_"):
            arrays["feature_names_in_"] = self.feature_names_in_.astype(str)
        save_npz_atomic(path, arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> GMMPolicy:
        """Read a policy written by ``save`` (``allow_pickle=False``).

        ``random_state`` is not stored (it only matters for refitting); str labels
        come back as a fixed-width str array.
        """
        with np.load(path, allow_pickle=False) as data:
            missing = [key for key in _ARRAYS + _PARAMS if key not in data.files]
            if missing:
                raise ValueError(f"{path} is not a saved GMMPolicy: missing {missing}; use GMMPolicy.save")
            policy = cls(**{key: data[key].item() for key in _PARAMS})
            for key in _ARRAYS:
                setattr(policy, key, data[key])
            if "feature_names_in_" in data.files:
                policy.feature_names_in_ = data["feature_names_in_"].astype(object)
        policy.n_features_in_ = policy.shift_.shape[0]
        return policy


def _generator(random_state) -> np.random.Generator:
    """A Generator from ``random_state`` (int, Generator, RandomState or None)."""
    if isinstance(random_state, np.random.RandomState):
        return np.random.default_rng(random_state.randint(2**31 - 1))
    return np.random.default_rng(random_state)
