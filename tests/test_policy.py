"""Behaviour of pistam.models.policy.GMMPolicy."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from pistam.config import Config
from pistam.models.policy import POLICY_FILES, GMMPolicy, make_policy, saved_policy

RAW = dict(k_max=3, encoding="raw")
"""The GMM on every input feature with up to three components per class: what these tests fit on small
synthetic states (``GMMPolicy`` itself defaults to the default run's policy, on the handover encoding)."""


def _gmm(**params):
    """A ``GMMPolicy`` with ``RAW``'s parameters unless a test gives its own."""
    return GMMPolicy(**{**RAW, **params})


@parametrize_with_checks([_gmm()])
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
    policy = _gmm(random_state=0).fit(X, y)
    assert policy.score(Xt, yt) > 0.95
    np.testing.assert_allclose(policy.predict_proba(Xt).sum(axis=1), 1.0)


def test_one_sample_class_is_still_predicted():
    X, y = _separable(0, n=60)
    X = np.vstack([X, [[10.0, 10.0, 0.5]]])
    y = np.append(y, "null")
    policy = _gmm(random_state=0).fit(X, y)
    assert "null" in policy.classes_
    assert policy.predict([[10.0, 10.0, 0.5]])[0] == "null"


def test_save_load_roundtrip(tmp_path):
    X, y = _separable(0)
    policy = _gmm(k_max=2, random_state=0).fit(X, y)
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
    p1 = _gmm(random_state=5).fit(X, y)
    p2 = _gmm(random_state=5).fit(X, y)
    np.testing.assert_array_equal(p1.means_, p2.means_)
    np.testing.assert_array_equal(p1.predict_proba(X), p2.predict_proba(X))


def test_bad_parameters_raise():
    X, y = _separable(0, n=30)
    with pytest.raises(ValueError, match="reg_covar > 0"):
        _gmm(reg_covar=0.0).fit(X, y)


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
    from pistam.env import FEATURE_INDEX, HandoverEnv, action_index
    from pistam.models.encoding import ENCODED_NAMES, encode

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
    policy = _gmm(encoding="handover", random_state=0).fit(X, y)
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
    from pistam.models.policy import load, policy_file, save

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

    from pistam.models.policy import load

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
        _gmm(k_max=k_max).fit(X, y)


def test_bernoulli_factors_count_with_additive_smoothing():
    from pistam.models.encoding import bernoulli_log_likelihood, bernoulli_log_p

    bits = np.array([[1, 0], [1, 1], [0, 0], [1, 0]])
    labels = np.array([0, 0, 1, 1])
    log_p = bernoulli_log_p(bits, labels, 3, smoothing=0.5)
    p = np.exp(log_p)
    np.testing.assert_allclose(p[0, :, 1], [(2 + 0.5) / 3, (1 + 0.5) / 3])  # class 0: two ones, then one
    np.testing.assert_allclose(p[1, :, 1], [(1 + 0.5) / 3, 0.5 / 3])
    np.testing.assert_allclose(p[2, :, 1], [0.5, 0.5])  # an unseen class: no information
    ll = bernoulli_log_likelihood(log_p, bits[:1])
    np.testing.assert_allclose(ll[0], log_p[:, 0, 1] + log_p[:, 1, 0])


# -- exact parameters, priors, validation and the saved file (mutation testing) ------------------------------


def _resaved(tmp_path, policy, **changes):
    """``policy`` saved, then its arrays changed (a value of None drops the key) and written back plainly."""
    path = tmp_path / "policy.npz"
    policy.save(path)
    with np.load(path, allow_pickle=False) as data:
        arrays = {key: data[key] for key in data.files}
    for key, value in changes.items():
        if value is None:
            del arrays[key]
        else:
            arrays[key] = value
    np.savez(tmp_path / "changed.npz", **arrays)
    return tmp_path / "changed.npz"


def test_default_and_given_parameters_are_kept():
    config = Config()
    assert GMMPolicy().get_params() == dict(
        k_max=config.policy_k_max,
        reg_covar=config.policy_reg_covar,
        min_samples_per_component=8,
        encoding="handover",
        class_weight=config.class_weight,
        random_state=None,
    )
    assert config.policy == "hist_gradient_boosting" and config.class_weight == "none"
    policy = _gmm(class_weight="balanced", random_state=4)
    assert (policy.class_weight, policy.random_state) == ("balanced", 4)


def test_make_policy_passes_its_parameters_on():

    config = Config()
    default, named = make_policy(), make_policy(config.policy)
    assert [type(step) for _, step in default.steps] == [type(step) for _, step in named.steps]
    assert default.named_steps["classify"].get_params() == named.named_steps["classify"].get_params()
    assert make_policy("gmm", k_max=3).get_params() == dict(
        k_max=3, reg_covar=1e-2, min_samples_per_component=8, encoding="handover", class_weight="none", random_state=0
    )
    raw = make_policy("gmm-raw", k_max=2, reg_covar=0.5, class_weight="balanced", random_state=7)
    assert raw.get_params() == dict(
        k_max=2, reg_covar=0.5, min_samples_per_component=8, encoding="raw", class_weight="balanced", random_state=7
    )
    forest = make_policy("random_forest", class_weight="balanced", random_state=3).named_steps["classify"]
    assert (forest.n_estimators, forest.min_samples_leaf, forest.class_weight, forest.random_state) == (
        100,
        2,
        "balanced",
        3,
    )
    boosting = make_policy("hist_gradient_boosting", class_weight="balanced", random_state=3).named_steps["classify"]
    assert (boosting.max_iter, boosting.learning_rate, boosting.class_weight, boosting.random_state) == (
        100,
        0.1,
        "balanced",
        3,
    )
    assert boosting.l2_regularization == 0.0
    assert make_policy("hist_gradient_boosting", l2=1.5).named_steps["classify"].l2_regularization == 1.5
    for name, size in (("random_forest", "n_estimators"), ("hist_gradient_boosting", "max_iter")):
        assert getattr(make_policy(name, estimators=7).named_steps["classify"], size) == 7
    with pytest.raises(ValueError, match="policy must be one of"):
        make_policy("svm")
    with pytest.raises(ValueError, match="class_weight must be one of"):
        make_policy("gmm", class_weight="weird")


@pytest.mark.parametrize(
    "params", [dict(k_max=1), dict(k_max=50), dict(min_samples_per_component=1), dict(reg_covar=999_999.0)]
)
def test_parameters_at_the_edges_of_their_ranges_fit(params):
    X, y = _separable(0, n=30)
    policy = _gmm(random_state=0, **params).fit(X, y)
    assert policy.weights_.shape == (3, policy.k_max)
    assert np.all(policy.n_components_ <= policy.k_max)


@pytest.mark.parametrize(
    "params, message",
    [
        (dict(k_max=51), r"^k_max must be an int"),
        (dict(min_samples_per_component=0), "min_samples_per_component >= 1"),
        (dict(reg_covar=1e6), r"reg_covar > 0 \(and < 1e6\)"),
        (dict(encoding="onehot"), "encoding must be one of"),
        (dict(class_weight="uniform"), "class_weight must be one of"),
        (dict(class_weight={"left": 0.0}), "class_weight values must be finite and > 0"),
        (dict(class_weight={"left": -1.0}), "class_weight values must be finite and > 0"),
        (dict(class_weight={"left": np.inf}), "class_weight values must be finite and > 0"),
    ],
)
def test_parameters_out_of_range_raise(params, message):
    X, y = _separable(0, n=30)
    with pytest.raises(ValueError, match=message):
        _gmm(**params).fit(X, y)


def test_class_priors_follow_class_weight():
    X, y = _separable(0, n=90)
    counts = np.array([np.sum(y == c) for c in np.unique(y)], dtype=float)  # forward, grasp, left
    policy = _gmm(random_state=0).fit(X, y)
    np.testing.assert_array_equal(policy.n_samples_, counts)
    np.testing.assert_allclose(np.exp(policy.class_log_prior_), counts / counts.sum(), rtol=1e-12)
    balanced = _gmm(class_weight="balanced", random_state=0).fit(X, y)
    np.testing.assert_allclose(balanced.class_log_prior_, np.log(np.full(3, 1 / 3)), rtol=1e-12)
    weighted = _gmm(class_weight={"left": 0.5, "grasp": 3.0}, random_state=0).fit(X, y)
    mass = np.array([1.0, 3.0, 0.5]) * counts  # "forward" is missing from the dict: weight 1
    np.testing.assert_allclose(weighted.class_log_prior_, np.log(mass / mass.sum()), rtol=1e-12)
    # the mixtures themselves do not depend on the prior
    np.testing.assert_array_equal(weighted.means_, policy.means_)


def test_component_counts_match_the_fitted_weights():
    X, y = _separable(0, n=200)
    policy = _gmm(k_max=3, min_samples_per_component=4, random_state=0).fit(X, y)
    np.testing.assert_array_equal(policy.n_components_, (policy.weights_ > 0).sum(axis=1))
    np.testing.assert_allclose(policy.weights_.sum(axis=1), 1.0)
    assert policy.n_samples_.sum() == 200


def test_random_state_seeds_the_fit():
    from pistam.models.policy import _generator

    X, y = _separable(0, n=200)
    rng = np.random.default_rng(1)
    _gmm(min_samples_per_component=4, random_state=rng).fit(X, y)
    assert rng.integers(2**62) != np.random.default_rng(1).integers(2**62)  # the fit drew its seeds from rng
    assert _generator(5).integers(2**62) == np.random.default_rng(5).integers(2**62)
    expected = np.random.default_rng(np.random.RandomState(3).randint(2**31 - 1)).integers(2**62)
    assert _generator(np.random.RandomState(3)).integers(2**62) == expected


def test_float32_input_is_computed_in_float64():
    X, y = _separable(0, n=90)
    X32 = X.astype(np.float32)
    p32 = _gmm(random_state=0).fit(X32, y)
    p64 = _gmm(random_state=0).fit(X32.astype(np.float64), y)
    assert p32.shift_.dtype == np.float64
    np.testing.assert_array_equal(p32.shift_, p64.shift_)
    np.testing.assert_array_equal(p32.means_, p64.means_)
    np.testing.assert_array_equal(p64.predict_log_proba(X32), p64.predict_log_proba(X32.astype(np.float64)))


def test_prediction_checks_the_number_of_features():
    X, y = _separable(0, n=30)
    policy = _gmm(random_state=0).fit(X, y)
    with pytest.raises(ValueError, match="expecting 3 features"):
        policy.predict(np.zeros((2, 4)))
    assert policy.n_features_in_ == 3


def test_posteriors_are_normalised_per_row_far_from_the_data():
    X, y = _separable(0, n=60)
    policy = _gmm(random_state=0).fit(X, y)
    rows = np.array([[0.0, 0.0, 0.0], [30.0, 0.0, 0.0]])  # the second row's log-likelihoods are near -1000
    assert policy._joint_log_likelihood(rows)[1].max() < -700
    log_proba = policy.predict_log_proba(rows)
    assert np.all(np.isfinite(log_proba.max(axis=1)))
    np.testing.assert_allclose(np.exp(log_proba).sum(axis=1), 1.0)
    np.testing.assert_allclose(log_proba.max(axis=1), 0.0, atol=1e-9)


def test_states_outside_every_support_are_named():
    X, y = _separable(0, n=60)
    policy = _gmm(random_state=0).fit(X, y)
    far = np.array([[0.0, 0.0, 0.0]] + [[1e200, 0.0, 0.0]] * 6)
    with (
        np.errstate(invalid="ignore"),
        pytest.raises(ValueError, match=r"states \[1, 2, 3, 4, 5\] lie outside .*\|value\| 1e\+200\)"),
    ):
        policy.predict(far)


def test_bits_get_laplace_smoothed_frequencies():
    from pistam.models.encoding import split

    X, y = _handover_pairs(1)
    policy = _gmm(encoding="handover", random_state=0).fit(X, y)
    _, bits = split(X.astype(np.float64), "handover")
    assert bits.shape == (len(X), 3) and 0 < bits.sum() < bits.size
    for c, label in enumerate(policy.classes_):
        ones, n = bits[y == label].sum(axis=0), np.sum(y == label)
        np.testing.assert_allclose(np.exp(policy.bit_log_p_[c, :, 1]), (ones + 1) / (n + 2))


def test_object_str_labels_and_feature_names_roundtrip(tmp_path):
    import pandas as pd

    X, y = _separable(0, n=60)
    frame = pd.DataFrame(X, columns=["a", "b", "bit"])
    policy = _gmm(class_weight="balanced", random_state=0).fit(frame, y.astype(object))
    assert policy.classes_.dtype == object
    policy.save(tmp_path / "policy.npz")
    with np.load(tmp_path / "policy.npz", allow_pickle=False) as data:
        assert data["classes_"].dtype.kind == "U"
    loaded = GMMPolicy.load(tmp_path / "policy.npz")
    assert loaded.class_weight == "balanced"
    assert loaded.feature_names_in_.dtype == object
    assert loaded.feature_names_in_.tolist() == ["a", "b", "bit"]
    assert loaded.n_features_in_ == 3
    np.testing.assert_array_equal(loaded.predict(frame), policy.predict(frame))
    plain = _gmm(random_state=0).fit(X, y)
    plain.save(tmp_path / "plain.npz")
    restored = GMMPolicy.load(tmp_path / "plain.npz")
    assert restored.class_weight == "none"
    assert not hasattr(restored, "feature_names_in_")


def test_non_str_object_labels_are_not_saved(tmp_path):
    X, y = _separable(0, n=30)
    policy = _gmm(random_state=0).fit(X, y)
    policy.classes_ = np.array(["forward", 1, "left"], dtype=object)  # sklearn's fit only lets str objects in
    with pytest.raises(ValueError, match=r"^only numeric or str class labels can be saved without pickle$"):
        policy.save(tmp_path / "policy.npz")


def test_files_from_before_class_weight_still_load(tmp_path):
    X, y = _separable(0, n=30)
    policy = _gmm(class_weight="balanced", random_state=0).fit(X, y)
    loaded = GMMPolicy.load(_resaved(tmp_path, policy, class_weight=None))
    assert loaded.class_weight == "none"
    np.testing.assert_array_equal(loaded.class_log_prior_, policy.class_log_prior_)  # the prior is kept


def _fitted(encoding="raw"):
    if encoding != "raw":
        X, y = _handover_pairs(1)
    else:
        X, y = _separable(0, n=90)
    return _gmm(k_max=2, encoding=encoding, random_state=0).fit(X, y)


@pytest.mark.parametrize(
    "changes, message",
    [
        (dict(classes_=None), r"missing \['classes_'\]; write it with GMMPolicy\.save"),
        (dict(encoding=np.asarray("onehot")), r"encoding must be one of \('raw', 'handover'\), got 'onehot'"),
        (dict(classes_=np.array([["a"], ["b"], ["c"]])), r"class_log_prior_ has shape \(3,\), expected \(-1,\) \(C=-1"),
        (dict(weights_=np.ones((3, 2, 1))), r"weights_ has shape \(3, 2, 1\), expected \(3, -1\) \(C=3 classes, K=-1"),
        (dict(shift_=np.zeros((3, 1))), r"means_ has shape \(3, 2, 3\), expected \(3, 2, -1\) .*D=-1\)"),
        (dict(class_log_prior_=np.zeros(2)), r"class_log_prior_ has shape \(2,\), expected \(3,\)"),
        (dict(means_=np.zeros((3, 2, 4))), r"means_ has shape \(3, 2, 4\)"),
        (dict(precisions_cholesky_=np.zeros((3, 2, 3, 4))), r"precisions_cholesky_ has shape \(3, 2, 3, 4\)"),
        (dict(n_components_=np.ones(2)), r"n_components_ has shape \(2,\)"),
        (dict(n_samples_=np.ones(4)), r"n_samples_ has shape \(4,\)"),
        (dict(scale_=np.ones(4)), r"scale_ has shape \(4,\)"),
        (dict(bit_log_p_=np.zeros((3, 1, 2))), r"bit_log_p_ has shape \(3, 1, 2\), expected \(3, 0, 2\)"),
        (dict(scale_=np.array([1.0, 0.0, 1.0])), "scale_ must be > 0"),
        (dict(means_=np.full((3, 2, 3), np.nan)), "means_ holds NaN or inf"),
    ],
)
def test_load_rejects_inconsistent_files(tmp_path, changes, message):
    path = _resaved(tmp_path, _fitted(), **changes)
    with pytest.raises(ValueError, match=f"is not a pistam policy file: {message}"):
        GMMPolicy.load(path)


def test_load_checks_the_encoded_width_and_names_the_file_kind(tmp_path):
    path = _resaved(tmp_path, _fitted("handover"), shift_=np.zeros(5))
    with pytest.raises(ValueError, match=r"shift_ has 5 features, the 'handover' encoding 17$"):
        GMMPolicy.load(path)
    with pytest.raises(ValueError, match="is not a pistam policy file: it does not exist"):
        GMMPolicy.load(tmp_path / "absent.npz")


def test_saved_policy_is_the_folder_s_one_policy_file_or_none(tmp_path):
    assert saved_policy(tmp_path) is None
    (tmp_path / "theta.npz").write_bytes(b"")  # θ is not a policy
    assert saved_policy(tmp_path) is None
    for name in reversed(POLICY_FILES):
        (tmp_path / name).write_bytes(b"")
        assert saved_policy(tmp_path) == tmp_path / name
    assert POLICY_FILES == ("policy.npz", "policy.skops")


PAIRS = Path(__file__).parent / "data" / "pairs_iteration_01.parquet"
"""π-STAM's dataset after iteration 1 of the default run at 10acf01 (seed 0): 877 pairs, features and action."""


@pytest.mark.parametrize("l2, fits", [(0.0, False), (1.0, True)])
def test_boosting_leaf_regularisation_keeps_repeated_pairs(l2, fits):
    """Three copies of each pair: unregularised leaves make π's scores diverge and it forgets its own pairs;
    ``l2`` (``Config.policy_l2``) keeps them bounded and π fits every pair."""
    pairs = pd.read_parquet(PAIRS)
    x, y = pairs.drop(columns="action").to_numpy(), pairs["action"].to_numpy()
    policy = make_policy("hist_gradient_boosting", l2=l2).fit(np.tile(x, (3, 1)), np.tile(y, 3))
    scores = policy.named_steps["classify"].decision_function(policy.named_steps["encode"].transform(x))
    accuracy = (policy.predict(x) == y).mean()
    assert (accuracy == 1.0 and np.abs(scores).max() < 20) == fits
    if not fits:
        assert accuracy < 0.5 and np.abs(scores).max() > 1_000
