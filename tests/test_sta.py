"""Behaviour of pistam.sta: Eq. 3 fit, vectorised densities, Eq. 2 legal sets, maps."""

import numpy as np
import pytest
from sklearn.mixture import GaussianMixture

from pistam import sta

A_NAMES = ("forward", "left", "grasp", "unused")
F_NAMES = ("base_x", "base_y", "hand_closed", "attention")


def _dataset(seed=0, n_per=60):
    """Four actions; action 3 gets a single state so it is inactive."""
    rng = np.random.default_rng(seed)
    blocks, labels = [], []
    centres = [(-0.6, 0.0), (-0.3, 0.3), (-0.1, -0.1)]
    for a, (cx, cy) in enumerate(centres):
        n = n_per * (a + 1)  # action 2 gets enough samples for up to 3 components
        xy = rng.normal((cx, cy), 0.05, size=(n, 2))
        if a == 2:
            xy[: n // 2] += (0.2, 0.2)  # two clusters
        hand = np.full((n, 1), float(a == 2))  # binary, constant within each action
        attention = np.ones((n, 1))  # constant over the whole dataset
        blocks.append(np.hstack([xy, hand, attention]))
        labels.append(np.full(n, a))
    blocks.append([[0.0, 0.0, 0.0, 1.0]])
    labels.append([3])
    return np.vstack(blocks), np.concatenate(labels)


@pytest.fixture(scope="module")
def fitted():
    states, actions = _dataset()
    theta = sta.fit_theta(states, actions, action_names=A_NAMES, feature_names=F_NAMES, seed=0)
    return states, actions, theta


def _sklearn_mixture(theta, a):
    """A GaussianMixture rebuilt from theta's stored arrays for action ``a``."""
    k = theta.n_components[a]
    gm = GaussianMixture(n_components=k, covariance_type="full")
    gm.weights_ = np.array(theta.weights[a, :k])
    gm.means_ = np.array(theta.means[a, :k])
    gm.precisions_cholesky_ = np.array(theta.precisions_cholesky[a, :k])
    gm.precisions_ = gm.precisions_cholesky_ @ gm.precisions_cholesky_.transpose(0, 2, 1)
    gm.covariances_ = np.linalg.inv(gm.precisions_)
    gm.n_features_in_ = theta.means.shape[2]
    return gm


def _hand_theta(means, sigma, *, weights=None, shift=None, scale=None, names=("base_x", "base_y")):
    """Hand-made theta: one isotropic Gaussian per action (K=1)."""
    means = np.asarray(means, dtype=float)
    a, d = means.shape
    weights = np.ones((a, 1)) if weights is None else np.asarray(weights, dtype=float)
    prec = np.tile(np.eye(d) / sigma, (a, 1, 1, 1))
    return sta.Theta(
        weights=weights,
        means=means[:, None, :],
        precisions_cholesky=prec,
        n_components=(weights > 0).sum(axis=1),
        n_samples=np.full(a, 10),
        shift=np.zeros(d) if shift is None else shift,
        scale=np.ones(d) if scale is None else scale,
        action_names=tuple(f"a{i}" for i in range(a)),
        feature_names=names,
    )


# ----------------------------------------------------------------------------- fit and density


def test_fit_components_and_inactive(fitted):
    _, actions, theta = fitted
    np.testing.assert_array_equal(theta.n_samples, np.bincount(actions, minlength=4))
    assert theta.n_components[3] == 0 and not theta.active[3]
    assert theta.n_components[2] == 2  # BIC finds the two clusters
    assert theta.weights.shape == (4, 3)
    np.testing.assert_allclose(theta.weights.sum(axis=1), [1, 1, 1, 0])
    assert np.all(theta.weights[theta.n_components == 1, 1:] == 0)
    assert theta.scale[3] == 1.0  # constant feature keeps scale 1


def test_single_component_mean_is_the_sample_mean(fitted):
    states, actions, theta = fitted
    z = (states[actions == 0] - theta.shift) / theta.scale
    np.testing.assert_allclose(theta.means[0, 0], z.mean(axis=0), atol=1e-10)


@pytest.mark.parametrize("offset_std", [0.0, 50.0])
def test_log_affordances_match_sklearn(fitted, offset_std):
    states, _, theta = fitted
    query = states[::7] + offset_std * states.std(axis=0)
    log_f = sta.log_affordances(theta, query)
    assert log_f.shape == (len(query), 4)
    z = (query - theta.shift) / theta.scale
    jacobian = np.log(theta.scale).sum()
    for a in range(3):
        expected = _sklearn_mixture(theta, a).score_samples(z) - jacobian
        np.testing.assert_allclose(log_f[:, a], expected, rtol=1e-8)
    assert np.all(log_f[:, 3] == -np.inf)
    assert np.all(sta.affordances(theta, query)[:, 3] == 0)
    np.testing.assert_array_equal(sta.log_affordances(theta, query[0]), log_f[0])


def test_density_is_in_original_units():
    mean, sigma = np.array([0.3, -0.2]), 0.1
    shift, scale = np.array([1.0, -2.0]), np.array([0.5, 4.0])
    theta = _hand_theta([(mean - shift) / scale], sigma, shift=shift, scale=scale)
    s = np.array([0.35, -0.1])
    z = (s - shift) / scale
    expected = -np.log(2 * np.pi) - 2 * np.log(sigma) - 0.5 * np.sum(((z - theta.means[0, 0]) / sigma) ** 2)
    expected -= np.log(scale).sum()
    assert sta.log_affordances(theta, s)[0] == pytest.approx(expected, rel=1e-12)


def test_fit_is_deterministic_for_a_seed():
    states, actions = _dataset()
    kw = dict(action_names=A_NAMES, feature_names=F_NAMES, seed=3)
    t1, t2 = sta.fit_theta(states, actions, **kw), sta.fit_theta(states, actions, **kw)
    np.testing.assert_array_equal(t1.means, t2.means)
    np.testing.assert_array_equal(t1.precisions_cholesky, t2.precisions_cholesky)


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda s, a: (s[:, :3], a), "shape"),
        (lambda s, a: (s, a[:-1]), "actions must have shape"),
        (lambda s, a: (np.where(np.arange(4) == 1, np.nan, s), a), "NaN"),
        (lambda s, a: (s, np.where(a == 3, 4, a)), r"\[0, 4\)"),
        (lambda s, a: (s, a.astype(float)), "integer"),
    ],
)
def test_fit_rejects_bad_input(mutate, match):
    states, actions = mutate(*_dataset())
    with pytest.raises(ValueError, match=match):
        sta.fit_theta(states, actions, action_names=A_NAMES, feature_names=F_NAMES, seed=0)


def test_log_affordances_rejects_wrong_width(fitted):
    with pytest.raises(ValueError, match=r"\(n, 4\)"):
        sta.log_affordances(fitted[2], np.zeros((2, 5)))


def test_theta_save_load_roundtrip(fitted, tmp_path):
    theta = fitted[2]
    path = tmp_path / "theta.npz"
    theta.save(path)
    assert [p.name for p in tmp_path.iterdir()] == ["theta.npz"]  # temp file replaced
    with np.load(path, allow_pickle=False) as data:
        assert data["action_names"].dtype.kind == "U"
    loaded = sta.Theta.load(path)
    for key in ("weights", "means", "precisions_cholesky", "n_components", "n_samples", "shift", "scale"):
        np.testing.assert_array_equal(getattr(loaded, key), getattr(theta, key))
    assert loaded.action_names == A_NAMES and loaded.feature_names == F_NAMES
    states = fitted[0][:5]
    np.testing.assert_array_equal(sta.log_affordances(loaded, states), sta.log_affordances(theta, states))


def test_theta_rejects_inconsistent_shapes():
    with pytest.raises(ValueError, match=r"Theta\.means has shape"):
        sta.Theta(
            np.ones((2, 1)),
            np.zeros((2, 1, 3)),
            np.tile(np.eye(2), (2, 1, 1, 1)),
            [1, 1],
            [5, 5],
            np.zeros(2),
            np.ones(2),
            ("a", "b"),
            ("x", "y"),
        )


# ----------------------------------------------------------------------------- legal actions (Eq. 2)


def test_lambda_rule_exactly_half_the_max():
    tiny = 1e-9
    f = np.array([1.0, 0.5 + tiny, 0.5 - tiny, 0.5, 0.0])
    with np.errstate(divide="ignore"):
        legal = sta.legal_actions(np.log(f), epsilon=0.0, rng=np.random.default_rng(0))
    np.testing.assert_array_equal(legal.mask, [True, True, False, False, False])
    assert legal.log_threshold == pytest.approx(np.log(0.5))
    np.testing.assert_array_equal(legal.legal_indices, [0, 1])
    assert [sta.REASON_NAMES[r] for r in legal.reason] == ["affordance"] * 2 + ["none"] * 3


def test_top_k_lowers_lambda_to_the_kth_largest_affordance():
    log_f = np.array([-1.0, 0.0, -5.0, -3.0, -np.inf, -3.0, -0.2])
    rng = np.random.default_rng(0)
    paper = sta.legal_actions(log_f, epsilon=0.0, rng=rng)
    np.testing.assert_array_equal(paper.legal_indices, [1, 6])  # Eq. 2: within log 2 of the best
    three = sta.legal_actions(log_f, epsilon=0.0, rng=rng, top=3)
    np.testing.assert_array_equal(three.legal_indices, [0, 1, 6])
    assert three.log_threshold == np.nextafter(-1.0, -np.inf)  # f_a > λ exactly for the three
    assert set(three.reason[three.mask]) == {sta.REASON_AFFORDANCE}
    tie = sta.legal_actions(log_f, epsilon=0.0, rng=rng, top=4)  # the 4th value, -3, is shared by two actions
    np.testing.assert_array_equal(tie.legal_indices, [0, 1, 3, 5, 6])
    one = sta.legal_actions(log_f, epsilon=0.0, rng=rng, top=1)  # Eq. 2's set already holds the top one
    np.testing.assert_array_equal(one.legal_indices, [1, 6])
    assert one.log_threshold == pytest.approx(-np.log(2))
    every = sta.legal_actions(log_f, epsilon=0.0, rng=rng, top=7)  # an inactive (-inf) action is never afforded
    np.testing.assert_array_equal(every.legal_indices, [0, 1, 2, 3, 5, 6])
    r1, r2 = np.random.default_rng(3), np.random.default_rng(3)
    sta.legal_actions(log_f, epsilon=0.5, rng=r1, top=3)
    sta.legal_actions(log_f, epsilon=0.5, rng=r2)
    assert r1.random() == r2.random()  # the ε stream does not depend on k
    with pytest.raises(ValueError, match=r"top must be an int in \[0, 7\]"):
        sta.legal_actions(log_f, epsilon=0.0, rng=rng, top=8)


def test_epsilon_one_makes_everything_legal():
    log_f = np.array([0.0, -5.0, -np.inf, -1.0])
    legal = sta.legal_actions(log_f, epsilon=1.0, rng=np.random.default_rng(0))
    assert legal.mask.all()
    np.testing.assert_array_equal(legal.reason, [1, 2, 2, 2])


def test_random_legalisation_frequency_matches_epsilon():
    epsilon, draws = 0.3, 4000
    log_f = np.array([0.0, -0.1, -3.0, -4.0, -np.inf, -10.0])
    rng = np.random.default_rng(42)
    masks = np.array([sta.legal_actions(log_f, epsilon=epsilon, rng=rng).mask for _ in range(draws)])
    assert masks[:, :2].all()  # legal by affordance every time
    freq = masks[:, 2:].mean(axis=0)
    tolerance = 5 * np.sqrt(epsilon * (1 - epsilon) / draws)
    np.testing.assert_array_less(np.abs(freq - epsilon), tolerance)


def test_same_seed_same_mask_and_stream_independent_of_mask():
    a = sta.legal_actions(np.array([0.0, -2.0, -3.0]), epsilon=0.5, rng=np.random.default_rng(7))
    b = sta.legal_actions(np.array([0.0, -2.0, -3.0]), epsilon=0.5, rng=np.random.default_rng(7))
    np.testing.assert_array_equal(a.mask, b.mask)
    r1, r2 = np.random.default_rng(9), np.random.default_rng(9)
    sta.legal_actions(np.zeros(3), epsilon=0.5, rng=r1)  # all legal by affordance
    sta.legal_actions(np.array([0.0, -9.0, -9.0]), epsilon=0.5, rng=r2)
    assert r1.random() == r2.random()


def test_all_inactive_still_yields_one_random_legal_action():
    legal = sta.legal_actions(np.full(5, -np.inf), epsilon=0.0, rng=np.random.default_rng(1))
    assert legal.mask.sum() == 1
    assert legal.reason[legal.mask][0] == sta.REASON_RANDOM
    assert legal.log_threshold == -np.inf


def test_all_legal_baseline():
    legal = sta.all_legal(4)
    assert legal.mask.all() and np.all(legal.reason == sta.REASON_ALL)
    assert np.all(np.isfinite(legal.log_f))


@pytest.mark.parametrize(
    "log_f, epsilon, match",
    [([0.0, np.nan], 0.1, "NaN"), ([0.0], 1.3, r"epsilon must be in \[0, 1\], got 1.3"), ([[0.0]], 0.1, "1-D")],
)
def test_legal_actions_rejects_bad_input(log_f, epsilon, match):
    with pytest.raises(ValueError, match=match):
        sta.legal_actions(np.array(log_f), epsilon=epsilon, rng=np.random.default_rng(0))


def test_legal_actions_on_theta_state():
    theta = _hand_theta([[0.0, 0.0], [0.05, 0.0], [3.0, 3.0]], 0.1)
    legal = sta.legal_actions(sta.log_affordances(theta, np.zeros(2)), epsilon=0.0, rng=np.random.default_rng(0))
    # f_1 / f_0 = exp(-0.125) > 1/2; action 2 is far away.
    np.testing.assert_array_equal(legal.mask, [True, True, False])


# ----------------------------------------------------------------------------- maps


def test_phi_properties():
    rng = np.random.default_rng(0)
    maps = rng.random((3, 4, 5)) * np.array([1.0, 10.0, 0.1])[:, None, None]
    combined = sta.phi(maps)
    assert combined.shape == (4, 5)
    assert combined.max() == pytest.approx(1.0)
    np.testing.assert_allclose(combined, (maps / maps.max(axis=(1, 2), keepdims=True)).max(axis=0))
    np.testing.assert_allclose(sta.phi(maps[:1]), maps[0] / maps[0].max())
    np.testing.assert_array_equal(sta.phi(np.zeros((2, 3))), np.zeros(3))
    with pytest.raises(ValueError, match="non-negative"):
        sta.phi(-maps)


def test_heat_map_grid_and_peak():
    names = ("base_x", "base_y", "head_yaw")
    peak = (-0.325, 0.125)
    theta = _hand_theta([[*peak, 0.0], [0.0, 0.0, 0.0]], 0.08, names=names)
    make_states = sta.reference_states(np.array([9.0, 9.0, 0.0]), names)
    heat = sta.affordance_grid(theta, 0, make_states)
    assert heat.cell == 0.05
    assert heat.values.shape == (16, 17)  # (0.8 / 0.05, 0.85 / 0.05)
    np.testing.assert_allclose(np.diff(heat.x), 0.05)
    np.testing.assert_allclose(np.diff(heat.y), 0.05)
    assert heat.x[0] == pytest.approx(-0.725) and heat.y[-1] == pytest.approx(0.375)
    iy, ix = np.unravel_index(np.argmax(heat.values), heat.values.shape)
    assert (heat.x[ix], heat.y[iy]) == pytest.approx(peak)
    np.testing.assert_allclose(heat.values, np.exp(heat.log_values))


def test_heat_map_rejects_fractional_extent():
    theta = _hand_theta([[0.0, 0.0]], 0.1)
    make_states = sta.reference_states(np.zeros(2), theta.feature_names)
    with pytest.raises(ValueError, match="whole number"):
        sta.affordance_grid(theta, 0, make_states, extent=(-0.75, 0.12, -0.4, 0.4))
    with pytest.raises(ValueError, match="not in feature_names"):
        sta.reference_states(np.zeros(2), theta.feature_names, x_name="robot_x")


# -- θ on the encoded handover state ------------------------------------------------------------------------


def _handover_d0(prior="random", seed=3):
    from pistam.datasets import initial_dataset
    from pistam.env import FEATURE_NAMES, HandoverEnv

    d0 = initial_dataset(HandoverEnv(), prior=prior, per_action=6, walk=4, seed=seed)
    return d0[list(FEATURE_NAMES)].to_numpy(), d0["action"].to_numpy()


def test_encoded_theta_is_mixture_plus_bernoulli_and_survives_save(tmp_path):
    from sklearn.mixture import GaussianMixture

    from pistam.encoding import BIT_COLUMNS, encode
    from pistam.env import ACTION_NAMES, FEATURE_NAMES

    X, y = _handover_d0()
    theta = sta.fit_theta(X, y, action_names=ACTION_NAMES, feature_names=FEATURE_NAMES, encoding="handover", seed=0)
    assert theta.means.shape[-1] == 17 and theta.bit_log_p.shape == (27, 3, 2)
    z = encode(X[:7])
    bits = (z[:, list(BIT_COLUMNS)] > 0.5).astype(int)
    c = (np.delete(z, list(BIT_COLUMNS), axis=1) - theta.shift) / theta.scale
    a, k = 4, theta.n_components[4]
    gm = GaussianMixture(n_components=k, covariance_type="full")
    gm.weights_, gm.means_ = theta.weights[a, :k], theta.means[a, :k]
    gm.precisions_cholesky_ = theta.precisions_cholesky[a, :k]
    expected = gm.score_samples(c) - np.log(theta.scale).sum() + theta.bit_log_p[a, np.arange(3), bits].sum(axis=1)
    np.testing.assert_allclose(sta.log_affordances(theta, X[:7])[:, a], expected, atol=1e-8)
    theta.save(tmp_path / "theta.npz")
    again = sta.Theta.load(tmp_path / "theta.npz")
    assert again.encoding == "handover"
    np.testing.assert_array_equal(sta.log_affordances(again, X), sta.log_affordances(theta, X))


def test_encoded_eye_contact_theta_keeps_the_social_rule():
    """Without eye contact only head and null were labelled: every arm or hand action falls below λ."""
    from pistam.datasets import NO_EYE_CONTACT_ACTIONS
    from pistam.env import ACTION_NAMES, FEATURE_INDEX, FEATURE_NAMES

    X, y = _handover_d0("eye_contact")
    theta = sta.fit_theta(X, y, action_names=ACTION_NAMES, feature_names=FEATURE_NAMES, encoding="handover", seed=0)
    looked_away = X[X[:, FEATURE_INDEX["attention"]] < 0.5]
    log_f = sta.log_affordances(theta, looked_away)
    others = [a for a in range(27) if a not in NO_EYE_CONTACT_ACTIONS]
    gap = log_f[:, list(NO_EYE_CONTACT_ACTIONS)].max(axis=1) - log_f[:, others].max(axis=1)
    assert np.mean(gap > np.log(2.0)) > 0.9  # Eq. 2: none of them legal by affordance, in 9 states of 10
    assert np.all(np.isfinite(log_f[:, theta.active])) and np.median(gap) < 100  # bounded, not a near-delta
    loose = sta.fit_theta(
        X, y, action_names=ACTION_NAMES, feature_names=FEATURE_NAMES, encoding="handover", bit_smoothing=1.0, seed=0
    )
    loose_f = sta.log_affordances(loose, looked_away)
    loose_gap = loose_f[:, list(NO_EYE_CONTACT_ACTIONS)].max(axis=1) - loose_f[:, others].max(axis=1)
    assert np.mean(loose_gap > np.log(2.0)) < np.mean(gap > np.log(2.0))  # the smoothing is what keeps it


def test_joint_theta_adds_each_actions_log_share_of_the_labels():
    """affordance "joint": log f_a(s) = log p(s | a) + log(n_a / n) for every state, the same mixtures."""
    from pistam.env import ACTION_NAMES, FEATURE_NAMES

    X, y = _handover_d0()
    keep = np.isin(y, [0, 4, 26]) | (np.arange(len(y)) % 3 == 0)  # unequal label counts
    X, y = X[keep], y[keep]
    kw = dict(action_names=ACTION_NAMES, feature_names=FEATURE_NAMES, encoding="handover", seed=0)
    likelihood, joint = sta.fit_theta(X, y, **kw), sta.fit_theta(X, y, joint=True, **kw)
    share = np.bincount(y, minlength=27) / len(y)
    active = likelihood.active
    assert len(np.unique(share[active])) > 1
    np.testing.assert_array_equal(joint.means, likelihood.means)
    expected = sta.log_affordances(likelihood, X)[:, active] + np.log(share[active])
    np.testing.assert_allclose(sta.log_affordances(joint, X)[:, active], expected, atol=1e-9)


def test_a_one_sample_class_is_a_gaussian_of_covariance_reg_covar_at_its_point():
    """fit_mixtures: with min_samples 1, a class seen once is N(z; z_1, reg_covar · I) — its log density at its
    point is −D/2 · log(2π reg_covar), and it falls off with that variance."""
    from pistam.mixture import fit_mixtures, mixture_log_density, prepare_mixtures

    rng = np.random.default_rng(0)
    z = np.vstack([rng.normal(size=(30, 3)), [[0.5, -0.2, 1.0]]])
    labels = np.r_[np.zeros(30, int), 1]
    reg = 0.04
    mix = fit_mixtures(z, labels, 2, k_max=2, reg_covar=reg, min_samples=1, min_samples_per_component=8, rng=rng)
    assert mix.n_components[1] == 1
    prepared = prepare_mixtures(mix.weights, mix.means, mix.precisions_cholesky)
    at = mixture_log_density(z[-1:], prepared)[0, 1]
    assert at == pytest.approx(-1.5 * np.log(2 * np.pi * reg))
    off = mixture_log_density(z[-1:] + np.array([0.2, 0.0, 0.0]), prepared)[0, 1]
    assert at - off == pytest.approx(0.5 * 0.2**2 / reg)
