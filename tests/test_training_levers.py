"""The training levers of the reality gap: perturbed roll-ins (``rollin_noise``, ``rollin_world``) and π's augmented
pairs (``augment_noise``, ``augment_latency``)."""

import numpy as np
import pandas as pd
import pytest

from pistam.algorithm.augment import augmented, latency_pairs, noisy_copies
from pistam.algorithm.events import Observer
from pistam.algorithm.loop import fit_models, run
from pistam.algorithm.rollin import SENSING, WORLD, rollin_perturbation
from pistam.algorithm.searches import search_env
from pistam.config import Config
from pistam.env import FEATURE_NAMES
from pistam.env.features import FEATURE_INDEX
from pistam.env.perturbations import CAMERA_FEATURES, FACTORS, LEVELS, NOISE_FEATURES, Perturbation
from pistam.models.sta import log_affordances

FEATURES = list(FEATURE_NAMES)


class _Log(Observer):
    """What π̃ saw at each roll-in step, and the state each search started from."""

    def __init__(self) -> None:
        self.seen, self.root = {}, {}

    def rollin_step(self, *, algorithm, iteration, t, features, action, reward) -> None:
        self.seen[(iteration, t)] = np.array(features)

    def search_done(self, *, algorithm, iteration, t, result) -> None:
        self.root[(iteration, t)] = np.array(result.states[0])


def _run(**changes):
    """A quick run in the nominal world from a random D0, so that what π_0 samples depends on what it sees: π_0 of
    the default's demonstrations takes the same actions through the realistic noise on a run this short."""
    log = _Log()
    changes = {"prior": "random", "rollin_world": "nominal", **changes}
    config = Config.quick(rollins=2, rollin_steps=4, iterations=1, record=False, algorithms=("pistam",), **changes)
    return run(config, "pistam", progress=False, observer=log), log


@pytest.fixture(scope="module")
def nominal():
    return _run()


def test_the_levers_split_the_factors_and_the_default_randomises_the_world_alone():
    assert set(SENSING) | set(WORLD) == set(FACTORS) and not set(SENSING) & set(WORLD)
    assert rollin_perturbation(Config.paper(), 0).active == ()
    assert rollin_perturbation(Config(), 0).active == tuple(f for f in FACTORS if f in WORLD)
    noisy = rollin_perturbation(Config(rollin_noise="realistic", rollin_world="nominal"), 0)
    assert noisy.active == tuple(f for f in FACTORS if f in SENSING)
    assert noisy.latency == LEVELS["latency"].realistic
    both = rollin_perturbation(Config(rollin_noise="realistic", rollin_world="randomised"), 0)
    assert both.active == FACTORS
    partner = rollin_perturbation(Config(rollin_world="partner"), 0)
    assert partner.active == ("ball_height", "inattention", "drift")
    assert rollin_perturbation(Config(rollin_world="ball_height"), 0).active == ("ball_height",)
    half = Config(rollin_world="partner", rollin_world_share=0.5)
    assert [rollin_perturbation(half, k).active for k in range(4)] == [(), partner.active, (), partner.active]
    assert both == Perturbation.at("realistic")
    wider = rollin_perturbation(Config(rollin_noise="realistic", rollin_world_scale=1.5), 0)
    for name in FACTORS:  # the world's factors at 1.5 × their realistic level, the sensing ones as they are
        assert getattr(wider, name) == LEVELS[name].realistic * (1.5 if name in WORLD else 1.0)
    quarter = Config(rollin_world="ball_height", rollin_world_share=0.25)
    assert [k for k in range(8) if rollin_perturbation(quarter, k).active] == [3, 7]


def test_a_nominal_rollin_shows_pi_the_state_its_search_starts_from(nominal):
    _, log = nominal
    assert len(log.seen) == 8
    assert all(np.array_equal(log.seen[k], log.root[k]) for k in log.seen)


def test_rollin_noise_changes_what_pi_sees_not_where_the_search_starts(nominal):
    result, log = _run(rollin_noise="realistic")
    differs = [not np.array_equal(log.seen[k], log.root[k]) for k in log.seen]
    assert all(differs)
    position = NOISE_FEATURES["position_noise"]
    gaps = np.array([log.seen[k][position] - log.root[k][position] for k in log.seen if k[1] % 4 != 1])
    assert np.abs(gaps).max() < 1.0  # noise of centimetres (and one step of latency), not another state
    assert not result.dataset.equals(nominal[0].dataset)


def test_rollin_world_moves_the_world_and_its_searches_start_from_its_true_state(nominal):
    result, log = _run(rollin_world="randomised")
    assert all(np.array_equal(log.seen[k], log.root[k]) for k in log.seen)  # the world, not the sensors
    assert any(not np.array_equal(log.root[k], nominal[1].root[k]) for k in log.root)
    assert not result.dataset.equals(nominal[0].dataset)
    fresh = Config.quick().make_env()
    env = search_env(Config.quick(rollins=2, rollin_steps=4, iterations=1, record=False, algorithms=("pistam",)))
    for name in ("body_mass", "actuator_gainprm", "dof_damping", "dof_frictionloss", "eq_data"):
        assert np.array_equal(getattr(env.model, name), getattr(fresh.model, name)), name  # the shared env untouched


def test_perturbed_rollins_are_the_same_on_two_workers():
    config = Config.quick(rollins=2, rollin_steps=4, iterations=1, record=False, algorithms=("pistam",),
                          rollin_noise="realistic", rollin_world="randomised")  # fmt: skip
    one = run(config, "pistam", progress=False, workers=1)
    two = run(config, "pistam", progress=False, workers=2)
    pd.testing.assert_frame_equal(one.dataset, two.dataset)


@pytest.mark.parametrize("field", ["rollin_noise", "rollin_world"])
def test_a_perturbed_rollin_needs_searches_inside_it(field):
    value = "realistic" if field == "rollin_noise" else "randomised"
    with pytest.raises(ValueError, match="rollin_expert must be > 0 when the roll-ins are perturbed"):
        Config(**{field: value, "rollin_expert": 0.0})
    with pytest.raises(ValueError, match=f"{field} must be one of"):
        Config(**{field: "sometimes"})


def test_augment_latency_must_stay_inside_the_horizon():
    with pytest.raises(ValueError, match="augment_latency must be an int in \\[0, horizon − 1 = 3\\]"):
        Config(augment_latency=4)
    with pytest.raises(ValueError, match="augment_noise must be an int in"):
        Config(augment_noise=-1)


def _searched_dataset() -> pd.DataFrame:
    """Two searches' pairs (h = 1…3 and h = 1, 3: aggregation dropped h = 2) and one D0 pair."""
    rows = [(1, 5, 1, 10), (1, 5, 2, 11), (1, 5, 3, 12), (1, 6, 1, 20), (1, 6, 3, 22), (0, np.nan, np.nan, 7)]
    x = np.arange(len(rows), dtype=float)[:, None] * np.ones((1, len(FEATURES)))
    frame = pd.DataFrame(x, columns=FEATURES)
    frame["iteration"], frame["t"], frame["h"], frame["action"] = zip(*rows, strict=True)
    frame["source"] = ["uct"] * 5 + ["d0"]
    return frame


def test_latency_pairs_pair_each_state_with_the_action_k_steps_later_in_its_own_search():
    d = _searched_dataset()
    searched = (d["source"] == "uct").to_numpy()
    x, y = latency_pairs(d, searched, 1, FEATURES)
    assert x[:, 0].tolist() == [0.0, 1.0] and y.tolist() == [11, 12]  # t = 6 has no h = 2: no pair with it
    x, y = latency_pairs(d, searched, 2, FEATURES)
    assert x[:, 0].tolist() == [0.0, 3.0] and y.tolist() == [12, 22]
    x0, y0 = d.loc[:, FEATURES].to_numpy(), d["action"].to_numpy()
    px, py = augmented(x0, y0, d, searched, FEATURES, latency=1, noise=0, rng=np.random.default_rng(0))
    assert len(px) == 6 + 2 and py.tolist() == [10, 11, 12, 20, 22, 7, 11, 12]  # D0's pair keeps no partner


def test_noisy_copies_add_the_realistic_noise_to_the_continuous_features_alone():
    d = _searched_dataset()
    x = np.zeros((4000, len(FEATURES)))
    top, bottom = CAMERA_FEATURES
    x[:2000, top[2]] = 1.0  # the top camera sees the ball in the first half, the bottom one never
    copies = noisy_copies(x, 2, np.random.default_rng(3))
    assert copies.shape == (8000, len(FEATURES)) and not x.any(axis=1)[2000:].any()
    for name, idx in NOISE_FEATURES.items():
        assert np.std(copies[:, idx]) == pytest.approx(LEVELS[name].realistic, rel=0.05), name
    seen = np.tile(np.arange(4000) < 2000, 2)
    assert np.std(copies[seen][:, top[:2]]) == pytest.approx(LEVELS["image_noise"].realistic, rel=0.05)
    assert not copies[~seen][:, top[:2]].any() and not copies[:, bottom[:2]].any()
    touched = set(np.concatenate([*NOISE_FEATURES.values(), top[:2], bottom[:2]]).tolist())
    untouched = [i for i in range(len(FEATURES)) if i not in touched]
    assert np.array_equal(copies[:, untouched], np.tile(x, (2, 1))[:, untouched])
    assert FEATURE_INDEX["top_visible"] in untouched
    again = noisy_copies(x, 2, np.random.default_rng(3))
    assert np.array_equal(copies, again)
    x0, y0 = d.loc[:, FEATURES].to_numpy(), d["action"].to_numpy()
    px, py = augmented(x0, y0, d, np.ones(6, bool), FEATURES, latency=0, noise=3, rng=np.random.default_rng(0))
    assert len(px) == 24 and py.tolist() == d["action"].tolist() * 4


def test_augment_noise_and_latency_change_pi_and_leave_theta_alone(nominal):
    dataset = nominal[0].dataset
    config = Config.quick(rollins=2, rollin_steps=4, iterations=1, policy="gmm")  # gradient boosting: constant here
    policy, theta = fit_models(dataset, config, 1)
    states = dataset.loc[:, FEATURES].to_numpy()
    for changes in ({"augment_noise": 2}, {"augment_latency": 1}):
        other_policy, other_theta = fit_models(dataset, config.replace(**changes), 1)
        assert np.array_equal(log_affordances(other_theta, states), log_affordances(theta, states)), changes
        assert not np.array_equal(other_policy.predict_proba(states), policy.predict_proba(states)), changes
