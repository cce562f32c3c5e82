"""Latency compensation (``pistam.env.odometry``, ``Config.latency_compensation``)."""

import numpy as np
import pytest

from pistam.config import Config
from pistam.env import FEATURE_INDEX, N_ACTIONS, N_FEATURES, HandoverEnv, action_index
from pistam.env.actions import BODY_STEP, HAND_STEP, HEAD_STEP
from pistam.env.features import OUT_OF_VIEW
from pistam.env.odometry import Compensator, measure_deltas
from pistam.env.perturbations import Perturbation, PerturbedEnv
from pistam.env.scripted import scripted_action
from pistam.evaluation.reality_gap import compensated, perturbed_trials
from pistam.seeds import odometry_rng


@pytest.fixture(scope="module")
def deltas():
    env = HandoverEnv()
    try:
        return measure_deltas(env, odometry_rng(), trials=12)
    finally:
        env.close()


def _recorder(seen):
    def act(obs):
        seen.append(obs.copy())
        return len(seen) % N_ACTIONS

    return act


def test_without_latency_the_controller_sees_the_observation_itself():
    seen, obs = [], np.arange(N_FEATURES, dtype=float)
    act = Compensator(_recorder(seen), np.ones((N_ACTIONS, N_FEATURES)), latency=0)
    for _ in range(3):
        act(obs)
    assert all(np.array_equal(s, obs) for s in seen)


@pytest.mark.parametrize("latency", [1, 2, 3])
def test_the_prediction_adds_the_changes_of_the_last_k_commands(latency):
    rng = np.random.default_rng(0)
    table = rng.normal(scale=0.01, size=(N_ACTIONS, N_FEATURES))
    seen, sent = [], []
    act = Compensator(_recorder(seen), table, latency=latency)
    obs = np.full(N_FEATURES, 0.5)
    seeing = [FEATURE_INDEX["top_visible"], FEATURE_INDEX["bottom_visible"]]
    obs[seeing] = 1.0  # both cameras see the ball and keep seeing it: their bits stay, every other feature moves
    for step in range(6):
        expected = table[sent[-latency:]].sum(axis=0) if sent else np.zeros(N_FEATURES)
        expected[seeing] = 0.0
        sent.append(act(obs))
        np.testing.assert_allclose(seen[step], obs + expected, atol=1e-15, err_msg=f"step {step}")
    assert len(act.sent) == latency


def test_image_coordinates_and_bits_stay_what_they_can_be():
    """u, v within ±2 and the visible bit read from them; the no-image sentinel kept; the hands' bits in [0, 1]."""
    i = FEATURE_INDEX
    table = np.zeros((N_ACTIONS, N_FEATURES))
    table[0, [i["top_u"], i["bottom_u"], i["top_visible"], i["lhand_closed"], i["ball_x"]]] = (0.3, -0.3, 1.0, 1.0, 0.1)
    obs = np.zeros(N_FEATURES)
    obs[[i["top_u"], i["top_v"], i["top_visible"]]] = (1.9, 0.0, 1.0)  # the top camera sees the ball
    obs[[i["bottom_u"], i["bottom_v"], i["bottom_visible"]]] = (OUT_OF_VIEW, OUT_OF_VIEW, 0.0)  # no image: sentinel
    obs[i["lhand_closed"]] = 1.0
    act = Compensator(lambda o: 0, table, latency=1)
    act(obs)
    predicted = act.predict(obs)
    assert predicted[i["ball_x"]] == pytest.approx(0.1)
    assert predicted[i["top_u"]] == OUT_OF_VIEW and predicted[i["top_visible"]] == 0.0  # moved out of the image
    assert (predicted[[i["bottom_u"], i["bottom_v"], i["bottom_visible"]]] == (OUT_OF_VIEW, OUT_OF_VIEW, 0.0)).all()
    assert predicted[i["lhand_closed"]] == 1.0


@pytest.mark.parametrize("latency", [1, 2])
def test_the_prediction_is_where_the_robot_is_now(deltas, latency):
    """Turning the head left every step: the late observation lags by ``latency`` steps, the prediction does not."""
    env = PerturbedEnv(HandoverEnv(), Perturbation(latency=latency))
    yaw, left, errors, lags = FEATURE_INDEX["head_yaw"], action_index("H-L"), [], []
    try:
        obs, _ = env.reset(seed=3)
        act = Compensator(lambda o: left, deltas, latency=latency)
        for _ in range(6):
            now = env.unwrapped.features()[yaw]
            errors.append(abs(act.predict(obs)[yaw] - now))
            lags.append(now - obs[yaw])
            obs, *_ = env.step(act(obs))
    finally:
        env.close()
    assert max(errors) < 0.03
    assert lags[latency:] == pytest.approx([latency * HEAD_STEP] * (6 - latency), abs=0.03)


def test_the_table_is_the_same_from_the_same_generator():
    env = HandoverEnv()
    try:
        first, second = (measure_deltas(env, odometry_rng(), trials=3) for _ in range(2))
    finally:
        env.close()
    assert np.array_equal(first, second)
    assert not first.any(axis=1).all()  # 3 short trials leave some action untaken: its row is zeros


def test_bad_compensator_inputs_are_refused():
    with pytest.raises(ValueError, match="latency must be"):
        Compensator(scripted_action, np.zeros((N_ACTIONS, N_FEATURES)), latency=-1)
    with pytest.raises(ValueError, match="deltas must be"):
        Compensator(scripted_action, np.zeros((3, N_FEATURES)), latency=1)
    assert Compensator(scripted_action, np.zeros((N_ACTIONS, N_FEATURES)), latency=np.int64(2)).latency == 2
    with pytest.raises(ValueError, match="latency_compensation"):
        Config(latency_compensation="kalman")


def test_the_measured_changes_are_the_actions_steps(deltas):
    i = FEATURE_INDEX
    assert deltas.shape == (N_ACTIONS, N_FEATURES)
    assert deltas[action_index("B-F"), i["ball_x"]] == pytest.approx(-BODY_STEP, abs=0.01)
    assert deltas[action_index("B-L"), i["ball_y"]] == pytest.approx(-BODY_STEP, abs=0.01)
    assert deltas[action_index("H-L"), i["head_yaw"]] == pytest.approx(HEAD_STEP, abs=0.02)
    assert deltas[action_index("LA-F"), i["lhand_x"]] == pytest.approx(HAND_STEP, abs=0.008)
    own = [i[n] for n in ("head_yaw", "head_pitch", "lhand_x", "lhand_y", "lhand_z", "rhand_x", "rhand_y", "rhand_z")]
    assert np.abs(deltas[action_index("B-N"), own]).max() < 1e-3  # standing still moves nothing of the robot
    assert deltas[:, i["attention"]].tolist() == [0.0] * N_ACTIONS  # the partner's bit is not the robot's doing


def test_compensation_is_the_identity_without_latency_and_acts_with_it():
    config = Config.quick(trial_steps=30, latency_compensation="none")
    on = config.replace(latency_compensation="odometry")
    assert compensated(on, Perturbation(), scripted_action) is scripted_action
    assert compensated(config, Perturbation(latency=1), scripted_action) is scripted_action

    def trials(c, p):
        return perturbed_trials(c, p, lambda env, k: scripted_action, 3, c.trial_seed)

    assert trials(on, Perturbation(ball_noise=0.01)) == trials(config, Perturbation(ball_noise=0.01))
    late = Perturbation(latency=1)
    assert trials(on, late) != trials(config, late)
