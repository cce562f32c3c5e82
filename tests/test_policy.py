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


# -- the handover encoding, Bernoulli bits, pluggable classifiers --------------------------------------------


def _handover_pairs(n_episodes=6, steps=30):
    from pistam.env import HandoverEnv
    from pistam.env.scripted import scripted_action

    env, xs, ys = HandoverEnv(), [], []
    rng = np.random.default_rng(0)
    for k in range(n_episodes):
        obs, _ = env.reset(seed=k)
        for _ in range(steps):
            xs.append(obs)
            ys.append(scripted_action(obs))
            obs, _, terminated, truncated, _ = env.step(int(rng.integers(27)) if rng.random() < 0.3 else ys[-1])
            if terminated or truncated:
                break
    env.close()
    return np.array(xs), np.array(ys)


def test_encoding_is_continuous_and_defined_out_of_view():
    from pistam.encoding import ENCODED_NAMES, encode
    from pistam.env import FEATURE_INDEX, HandoverEnv, action_index

    env = HandoverEnv()
    env.reset(seed=0, options={"distance": 0.5, "lateral": 0.0, "heading": 0.0})
    rows = [env.features()]
    for _ in range(12):
        rows.append(env.step(action_index("B-RL"))[0])  # turns the ball out of both images
    z = encode(np.array(rows))
    az = z[:, ENCODED_NAMES.index("gaze_azimuth")]
    assert rows[-1][FEATURE_INDEX["top_visible"]] == 0.0
    assert np.all(np.abs(np.diff(az)) < np.deg2rad(12))  # 10° turns: no jump to a sentinel
    assert az[-1] < -np.deg2rad(100)  # the ball is far to the robot's right
    assert set(np.unique(z[:, -3:])) <= {0.0, 1.0}
    with pytest.raises(ValueError, match="raw states of shape"):
        encode(np.zeros((2, 5)))


def test_bits_get_bernoulli_factors_not_gaussians():
    X, y = _handover_pairs(2)
    policy = GMMPolicy(encoding="handover", random_state=0).fit(X, y)
    k = len(policy.classes_)
    assert policy.bit_log_p_.shape == (k, 3, 2)
    np.testing.assert_allclose(np.exp(policy.bit_log_p_).sum(-1), 1.0)
    assert policy.means_.shape[-1] == 17  # only the continuous part is Gaussian
    # flipping the attention bit changes the joint log-likelihood by exactly the Bernoulli log ratio
    flipped = X[:1].copy()
    from pistam.env import FEATURE_INDEX

    a = FEATURE_INDEX["attention"]
    flipped[0, a] = 1.0 - X[0, a]
    diff = policy._joint_log_likelihood(flipped) - policy._joint_log_likelihood(X[:1])
    bit = int(X[0, a] > 0.5)
    np.testing.assert_allclose(diff[0], policy.bit_log_p_[:, 2, 1 - bit] - policy.bit_log_p_[:, 2, bit])


@pytest.mark.parametrize("name", ["gmm", "gmm-raw", "random_forest", "hist_gradient_boosting"])
def test_every_classifier_saves_and_loads_without_pickle(tmp_path, name):
    from pistam.policy import load, make_policy, policy_file, save

    X, y = _handover_pairs(3)
    policy = make_policy(name, random_state=0).fit(X, y)
    path = tmp_path / policy_file(policy)
    save(policy, path)
    loaded = load(path)
    np.testing.assert_array_equal(loaded.predict(X), policy.predict(X))
    np.testing.assert_allclose(loaded.predict_proba(X), policy.predict_proba(X))
    assert policy.score(X, y) > 0.5


def _shifted(x):
    return x + 1.0


def test_load_refuses_untrusted_types_and_unknown_files(tmp_path):
    import skops.io as sio
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import FunctionTransformer

    from pistam.policy import load

    X, y = _handover_pairs(1)
    sio.dump(make_pipeline(FunctionTransformer(_shifted), LogisticRegression()).fit(X, y), tmp_path / "policy.skops")
    with pytest.raises(ValueError, match="does not trust"):
        load(tmp_path / "policy.skops")
    sio.dump(LogisticRegression(max_iter=50).fit(X, y), tmp_path / "other.skops")
    with pytest.raises(ValueError, match="not a pistam policy"):
        load(tmp_path / "other.skops")
    (tmp_path / "policy.pkl").write_bytes(b"x")
    with pytest.raises(ValueError, match=r"\.npz \(GMMPolicy\) or a \.skops"):
        load(tmp_path / "policy.pkl")


@pytest.mark.parametrize("k_max", [2.7, True, 10**6])
def test_k_max_must_be_a_sane_int(k_max):
    X, y = _separable(0, n=30)
    with pytest.raises(ValueError, match="k_max must be an int"):
        GMMPolicy(k_max=k_max).fit(X, y)


def test_bernoulli_factors_count_with_additive_smoothing():
    from pistam.encoding import bernoulli_log_likelihood, bernoulli_log_p

    bits = np.array([[1, 0], [1, 1], [0, 0], [1, 0]])
    labels = np.array([0, 0, 1, 1])
    log_p = bernoulli_log_p(bits, labels, 3, smoothing=0.5)
    p = np.exp(log_p)
    np.testing.assert_allclose(p[0, :, 1], [(2 + 0.5) / 3, (1 + 0.5) / 3])  # class 0: two ones, then one
    np.testing.assert_allclose(p[1, :, 1], [(1 + 0.5) / 3, 0.5 / 3])
    np.testing.assert_allclose(p[2, :, 1], [0.5, 0.5])  # an unseen class: no information
    ll = bernoulli_log_likelihood(log_p, bits[:1])
    np.testing.assert_allclose(ll[0], log_p[:, 0, 1] + log_p[:, 1, 0])
