"""Behaviour of pistam.policy.GMMPolicy."""

import numpy as np
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from pistam.policy import GMMPolicy


@parametrize_with_checks([GMMPolicy()])
def test_sklearn_compatible(estimator, check):
    check(estimator)


def _separable(seed=0, n=300):
    rng = np.random.default_rng(seed)
    centres = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 1.0], [0.0, 3.0, 0.0]])
    y = rng.integers(0, 3, n)
    X = centres[y] + rng.normal(0, 0.5, size=(n, 3))
    X[:, 2] = centres[y, 2]  # a binary feature, constant within each class
    return X, np.array(["forward", "left", "grasp"])[y]


def test_separable_problem_is_classified():
    X, y = _separable(0)
    Xt, yt = _separable(1)
    policy = GMMPolicy(random_state=0).fit(X, y)
    assert policy.score(Xt, yt) > 0.95
    np.testing.assert_allclose(policy.predict_proba(Xt).sum(axis=1), 1.0)


def test_one_sample_class_is_still_predicted():
    X, y = _separable(0, n=60)
    X = np.vstack([X, [[10.0, 10.0, 0.5]]])
    y = np.append(y, "null")
    policy = GMMPolicy(random_state=0).fit(X, y)
    assert "null" in policy.classes_
    assert policy.predict([[10.0, 10.0, 0.5]])[0] == "null"


def test_save_load_roundtrip(tmp_path):
    X, y = _separable(0)
    policy = GMMPolicy(k_max=2, random_state=0).fit(X, y)
    path = tmp_path / "policy.npz"
    policy.save(path)
    with np.load(path, allow_pickle=False) as data:
        assert data["classes_"].dtype.kind == "U"
    loaded = GMMPolicy.load(path)
    assert loaded.k_max == 2
    np.testing.assert_array_equal(loaded.predict_proba(X), policy.predict_proba(X))
    np.testing.assert_array_equal(loaded.predict(X), policy.predict(X))


def test_same_random_state_same_model():
    X, y = _separable(0)
    p1 = GMMPolicy(random_state=5).fit(X, y)
    p2 = GMMPolicy(random_state=5).fit(X, y)
    np.testing.assert_array_equal(p1.means_, p2.means_)
    np.testing.assert_array_equal(p1.predict_proba(X), p2.predict_proba(X))


def test_bad_parameters_raise():
    X, y = _separable(0, n=30)
    with pytest.raises(ValueError, match="reg_covar > 0"):
        GMMPolicy(reg_covar=0.0).fit(X, y)
