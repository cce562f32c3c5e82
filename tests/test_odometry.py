"""Latency compensation (``pistam.env.odometry``, ``Config.latency_compensation``)."""

import numpy as np
import pytest

from pistam.config import Config
from pistam.env import FEATURE_INDEX, N_ACTIONS, N_FEATURES, HandoverEnv, action_index
from pistam.env.actions import BODY_STEP, HAND_STEP, HEAD_STEP
from pistam.env.odometry import Compensator, measure_deltas
from pistam.env.perturbations import Perturbation
from pistam.env.scripted import scripted_action
from pistam.evaluation.reality_gap import compensated, perturbed_trials


@pytest.fixture(scope="module")
def deltas():
    env = HandoverEnv()
    try:
        return measure_deltas(env, trials=12)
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
    obs = np.zeros(N_FEATURES)
    for step in range(6):
        expected = table[sent[-latency:]].sum(axis=0) if sent else np.zeros(N_FEATURES)
        sent.append(act(obs))
        np.testing.assert_allclose(seen[step], obs + expected, atol=1e-15, err_msg=f"step {step}")
    assert len(act.sent) == latency


def test_bad_compensator_inputs_are_refused():
    with pytest.raises(ValueError, match="latency must be"):
        Compensator(scripted_action, np.zeros((N_ACTIONS, N_FEATURES)), latency=-1)
    with pytest.raises(ValueError, match="deltas must be"):
        Compensator(scripted_action, np.zeros((3, N_FEATURES)), latency=1)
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
