"""The sensor filter (``pistam.env.estimator``, ``Config.sensor_filter``) and the odometry it predicts with."""

import numpy as np
import pytest

from pistam.config import Config
from pistam.env import FEATURE_INDEX, N_ACTIONS, N_FEATURES, HandoverEnv
from pistam.env.estimator import FILTERED, Estimator, sensor_variance
from pistam.env.odometry import Odometry, measure_deltas, measure_odometry
from pistam.env.perturbations import NOISE_FEATURES, Perturbation, PerturbedEnv
from pistam.env.scripted import scripted_action
from pistam.evaluation.reality_gap import compensated, perturbed_trials
from pistam.seeds import odometry_rng


@pytest.fixture(scope="module")
def odometry():
    env = HandoverEnv()
    try:
        return measure_odometry(env, odometry_rng(), trials=12)
    finally:
        env.close()


def _recorder(seen, commands=None):
    def act(obs):
        seen.append(obs.copy())
        return len(seen) % N_ACTIONS if commands is None else commands[len(seen) - 1]

    return act


def _table(rng, residual=0.0):
    return Odometry(rng.normal(scale=0.01, size=(N_ACTIONS, N_FEATURES)), np.full(N_FEATURES, residual))


def test_without_sensor_noise_the_controller_sees_the_observation_itself():
    rng, seen = np.random.default_rng(0), []
    act = Estimator(_recorder(seen), _table(rng, 1.0), np.zeros(N_FEATURES), latency=1)
    observations = rng.normal(size=(5, N_FEATURES))
    for obs in observations:
        act(obs)
    assert all(np.array_equal(s, o) for s, o in zip(seen, observations, strict=True))


def test_with_a_still_world_the_estimate_is_the_mean_of_the_observations():
    """No motion (zero deltas, zero residual): K = 1/(n + 1), so the estimate after n observations is their mean."""
    rng, seen = np.random.default_rng(1), []
    noise = np.zeros(N_FEATURES)
    noisy = NOISE_FEATURES["ball_noise"]
    noise[noisy] = 0.01**2
    still = Odometry(np.zeros((N_ACTIONS, N_FEATURES)), np.zeros(N_FEATURES))
    act = Estimator(_recorder(seen), still, noise)
    observations = rng.normal(scale=0.01, size=(6, N_FEATURES))
    for n, obs in enumerate(observations, start=1):
        act(obs)
        np.testing.assert_allclose(seen[-1][noisy], observations[:n, noisy].mean(axis=0), atol=1e-15)
        others = np.setdiff1d(np.arange(N_FEATURES), noisy)
        assert np.array_equal(seen[-1][others], obs[others])
    np.testing.assert_allclose(act.variance[noisy], 0.01**2 / len(observations))


@pytest.mark.parametrize("latency", [0, 1, 2])
def test_the_prediction_follows_the_command_that_moved_the_late_observation(latency):
    """Observations that follow the odometry exactly (no residual) are predicted exactly, latency or not: the
    estimate is the observation. A prediction with the wrong command would pull it away."""
    rng = np.random.default_rng(2)
    odometry = _table(rng)
    noise = sensor_variance(Perturbation(position_noise=0.002, ball_noise=0.01))
    commands = rng.integers(N_ACTIONS, size=8).tolist()
    seen, states = [], [rng.normal(size=N_FEATURES)]
    act = Estimator(_recorder(seen, commands), odometry, noise, latency=latency)
    for t in range(8):
        obs = states[max(0, t - latency)]
        act(obs)
        np.testing.assert_allclose(seen[-1], obs, atol=1e-12, err_msg=f"step {t}")
        states.append(states[-1] + odometry.deltas[commands[t]])
    assert act.variance[noise > 0].max() < noise.max() / 8  # every consistent observation made it surer


def test_the_filter_brings_the_ball_estimates_nearer_the_truth(odometry):
    """The scripted controller under ball noise of 1 cm: the filtered ball features err less than the raw ones."""
    perturbation = Perturbation(ball_noise=0.01)
    env = PerturbedEnv(HandoverEnv(), perturbation)
    seen, raw_errors, filtered_errors = [], [], []
    idx = NOISE_FEATURES["ball_noise"]
    try:
        for seed in range(3):
            obs, _ = env.reset(seed=seed)
            act = Estimator(lambda o: seen.append(o.copy()) or scripted_action(o), odometry,
                            sensor_variance(perturbation))  # fmt: skip
            for _ in range(25):
                truth = env.unwrapped.features()
                action = act(obs)
                raw_errors.append(obs[idx] - truth[idx])
                filtered_errors.append(seen[-1][idx] - truth[idx])
                obs, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    break
    finally:
        env.close()
    raw, filtered = np.sqrt(np.mean(np.square(raw_errors))), np.sqrt(np.mean(np.square(filtered_errors)))
    assert raw == pytest.approx(0.01, rel=0.2)
    assert filtered < 0.8 * raw


def test_the_odometry_holds_the_deltas_and_what_they_leave_unexplained(odometry):
    env = HandoverEnv()
    try:
        assert np.array_equal(measure_deltas(env, odometry_rng(), trials=12), odometry.deltas)
    finally:
        env.close()
    assert odometry.residual.shape == (N_FEATURES,) and (odometry.residual >= 0).all()
    i = FEATURE_INDEX
    assert odometry.residual[i["head_yaw"]] < 1e-5  # the robot's own head moves as commanded
    assert odometry.residual[i["ball_x"]] > 1e-5  # the partner's hand moves the ball as no command does


def test_sensor_variance_is_each_noise_factors_square_on_its_features():
    variance = sensor_variance(Perturbation(position_noise=0.002, angle_noise=0.01, image_noise=0.05, latency=2))
    assert (variance[NOISE_FEATURES["position_noise"]] == 0.002**2).all()
    assert (variance[NOISE_FEATURES["angle_noise"]] == 0.01**2).all()
    assert (variance[NOISE_FEATURES["ball_noise"]] == 0).all()
    assert np.count_nonzero(variance) == len(NOISE_FEATURES["position_noise"]) + len(NOISE_FEATURES["angle_noise"])
    ball = sensor_variance(Perturbation(position_noise=0.002, ball_noise=0.01), FILTERED["ball"])
    assert np.flatnonzero(ball).tolist() == NOISE_FEATURES["ball_noise"].tolist() and (ball[ball > 0] == 1e-4).all()


def test_the_filter_is_the_identity_without_sensor_noise_and_acts_with_it():
    config = Config.quick(trial_steps=30, sensor_filter="none")
    on, ball = config.replace(sensor_filter="all"), config.replace(sensor_filter="ball")
    assert compensated(on, Perturbation(latency=0, mass=0.05), scripted_action) is scripted_action
    assert compensated(config, Perturbation(ball_noise=0.01), scripted_action) is scripted_action
    assert compensated(ball, Perturbation(position_noise=0.002), scripted_action) is scripted_action
    assert isinstance(compensated(on, Perturbation(position_noise=0.002), scripted_action), Estimator)
    filtered = compensated(ball, Perturbation(ball_noise=0.01, angle_noise=0.01, latency=1), scripted_action)
    assert isinstance(filtered, Estimator) and filtered.sent.maxlen == 2
    assert np.flatnonzero(filtered.noise).tolist() == NOISE_FEATURES["ball_noise"].tolist()

    def trials(c, p):
        return perturbed_trials(c, p, lambda env, k: scripted_action, 3, c.trial_seed)

    assert trials(on, Perturbation(mass=0.2)) == trials(config, Perturbation(mass=0.2))
    noisy = Perturbation(ball_noise=0.04)
    assert trials(on, noisy) != trials(config, noisy)


def test_bad_estimator_inputs_are_refused(odometry):
    noise = np.zeros(N_FEATURES)
    with pytest.raises(ValueError, match="latency must be"):
        Estimator(scripted_action, odometry, noise, latency=-1)
    with pytest.raises(ValueError, match="odometry must hold"):
        Estimator(scripted_action, Odometry(np.zeros((3, N_FEATURES)), odometry.residual), noise)
    with pytest.raises(ValueError, match="noise must be"):
        Estimator(scripted_action, odometry, -np.ones(N_FEATURES))
    with pytest.raises(ValueError, match="noise must be"):
        Estimator(scripted_action, odometry, np.zeros(3))
    with pytest.raises(ValueError, match="sensor_filter"):
        Config(sensor_filter="median")
