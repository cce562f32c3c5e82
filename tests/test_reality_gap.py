"""The reality-gap suite on a quick run: every perturbation changes what the policy sees or does, a factor off is
the unperturbed trial bit for bit, the same seeds give the same table, and the command writes what it promises."""

import numpy as np
import pandas as pd
import pytest

from pistam.algorithm.evaluate import greedy, run_trial
from pistam.cli import main
from pistam.config import Config
from pistam.env import HandoverEnv
from pistam.env.perturbations import (
    FACTORS,
    GROUPS,
    LEVEL_NAMES,
    LEVELS,
    Perturbation,
    PerturbedEnv,
)
from pistam.env.scripted import scripted_action
from pistam.evaluation.reality_gap import COLUMNS, conditions, controllers, format_summary, reality_gap, summary
from pistam.experiments.reproduce import reproduce
from pistam.figures.reality_gap import figure_reality_gap
from pistam.models.policy import load

SEEDS = (10_000, 10_001, 10_002, 10_003)
STEPS = 30


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reality_gap") / "run"
    # the GMM π: gradient boosting, the default, predicts its class prior everywhere on a quick run's few pairs, and
    # a π that ignores what it sees would hide a factor that changes nothing
    config = Config.quick(record=False, policy="gmm", mirror="both")
    reproduce(config, out, figures=False, progress=False, ladder=False, workers=1)
    return out


@pytest.fixture(scope="module")
def policy(quick_run):
    _, iteration, path = next(job for job in controllers(quick_run, ()) if job[1] == "pistam")[1:]
    assert iteration == Config.quick().iterations
    return greedy(load(path))


def _play(env, act, seed: int, steps: int = STEPS):
    """What the policy saw and did, and the true states, over one trial."""
    seen, actions = [], []

    def recording(obs):
        action = act(obs)
        seen.append(obs.copy())
        actions.append(action)
        return action

    trial = run_trial(env, recording, seed=seed, steps=steps)
    return np.array(seen), np.array(actions), trial


@pytest.fixture(scope="module")
def clean(policy):
    env = HandoverEnv()
    return {seed: _play(env, policy, seed) for seed in SEEDS}


def test_levels_are_written_down_for_every_factor():
    assert set(LEVELS) == set(FACTORS)
    assert sum(len(g) for g in GROUPS.values()) == len(FACTORS)
    for name, level in LEVELS.items():
        assert 0 < level.realistic < level.harsh, name
        assert level.source and level.unit, name
    for level in LEVEL_NAMES:
        assert Perturbation.at(level).active == FACTORS  # every level is a valid setting of its factor


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"ball_lost": 1.5}, "ball_lost must be a probability"),
        ({"latency": -1}, "latency must be a whole number"),
        ({"latency": 1.5}, "latency must be a whole number"),
        ({"mass": 1.0}, "mass must be a relative spread"),
        ({"image_noise": float("nan")}, "image_noise must be in"),
        ({"start_turned": 4.0}, "start_turned must be in"),
        ({"drift": True}, "drift must be a number"),
    ],
)
def test_bad_perturbations_are_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        Perturbation(**changes)


def test_unknown_factor_or_level_is_refused():
    with pytest.raises(ValueError, match="unknown perturbation factors"):
        Perturbation.at("realistic", ("gravity",))
    with pytest.raises(ValueError, match="level must be one of"):
        Perturbation.at("mild")
    with pytest.raises(ValueError, match="unknown levels"):
        conditions(("mass",), ("mild",))


def test_no_perturbation_is_the_unperturbed_trial_bit_for_bit(policy, clean):
    env = PerturbedEnv(HandoverEnv(), Perturbation())
    for seed in SEEDS[:2]:
        seen, actions, trial = _play(env, policy, seed)
        np.testing.assert_array_equal(seen, clean[seed][0])
        np.testing.assert_array_equal(actions, clean[seed][1])
        np.testing.assert_array_equal(trial.states, clean[seed][2].states)
        assert trial.mean_reward == clean[seed][2].mean_reward


@pytest.mark.parametrize("factor", FACTORS)
def test_every_factor_changes_what_the_policy_sees_or_does(policy, clean, factor):
    env = PerturbedEnv(HandoverEnv(), Perturbation.at("harsh", (factor,)))
    changed = []
    for seed in SEEDS:
        seen, actions, trial = _play(env, policy, seed)
        base_seen, base_actions, base_trial = clean[seed]
        n = min(len(seen), len(base_seen))
        sees = len(seen) != len(base_seen) or not np.array_equal(seen[:n], base_seen[:n])
        does = len(actions) != len(base_actions) or not np.array_equal(actions[:n], base_actions[:n])
        world = trial.states.shape != base_trial.states.shape or not np.array_equal(trial.states, base_trial.states)
        changed.append(sees or does or world)
    assert any(changed), f"{factor} at its harsh level changed nothing in {len(SEEDS)} trials"


def test_sensing_factors_leave_the_world_alone_on_a_fixed_action_sequence(clean):
    # with the actions fixed, noise, misses and latency change only what is seen, never the states themselves
    seed = SEEDS[0]
    actions = clean[seed][1]
    for factor in ("position_noise", "ball_lost", "latency"):
        env, plain = PerturbedEnv(HandoverEnv(), Perturbation.at("harsh", (factor,))), HandoverEnv()
        seen, _ = env.reset(seed=seed)
        truth, _ = plain.reset(seed=seed)
        differs = not np.array_equal(seen, truth) and factor != "latency"
        for action in actions.tolist():
            seen, *_ = env.step(action)
            truth, *_ = plain.step(action)
            differs = differs or not np.array_equal(seen, truth)
            np.testing.assert_array_equal(env.unwrapped.data.qpos, plain.data.qpos)
        assert differs, factor


def test_latency_shows_the_observation_of_k_steps_ago():
    env, plain = PerturbedEnv(HandoverEnv(), Perturbation(latency=2)), HandoverEnv()
    first, _ = env.reset(seed=SEEDS[1])
    truth = [plain.reset(seed=SEEDS[1])[0]]
    np.testing.assert_array_equal(first, truth[0])
    for t in range(1, 6):
        action = scripted_action(truth[-1])
        seen, *_ = env.step(action)
        truth.append(plain.step(action)[0])
        np.testing.assert_array_equal(seen, truth[max(t - 2, 0)])


def test_a_factor_draws_the_same_numbers_alone_or_with_others():
    alone = PerturbedEnv(HandoverEnv(), Perturbation(ball_height=0.1))
    together = PerturbedEnv(HandoverEnv(), Perturbation(ball_height=0.1, mass=0.2, start_turned=0.3))
    alone.reset(seed=SEEDS[2])
    together.reset(seed=SEEDS[2])
    assert alone.world["ball_height"] == together.world["ball_height"] != 0.0
    assert -0.1 <= alone.world["ball_height"] <= 0.1


def test_the_ball_is_held_where_the_draw_says():
    env, plain = PerturbedEnv(HandoverEnv(), Perturbation(ball_height=0.1)), HandoverEnv()
    env.reset(seed=SEEDS[0])
    plain.reset(seed=SEEDS[0])
    height = env.world["ball_height"]
    for _ in range(5):  # the null action: the robot waits, the human's hand drifts the same in both worlds
        env.step(26)
        plain.step(26)
    moved = env.unwrapped.ball_position() - plain.ball_position()
    np.testing.assert_allclose(moved, [0.0, 0.0, height], atol=2e-3)


def test_the_same_seeds_give_the_same_table_for_any_number_of_workers(quick_run):
    config = Config.load(quick_run / "config.json")
    options = dict(references=("stand_still", "scripted"), factors=("ball_noise", "start_turned"), trials=2)
    one = reality_gap(config, quick_run, workers=1, **options)
    two = reality_gap(config, quick_run, workers=2, **options)
    pd.testing.assert_frame_equal(one, two)
    assert list(one.columns) == list(COLUMNS)
    # 2 references + the final π of each algorithm, × (clean + 2 factors × 2 levels + all), × 2 trials
    assert len(one) == 4 * 6 * 2
    assert set(one["controller"]) == {"stand_still", "scripted", "pistam π_2", "baseline π_2"}
    pd.testing.assert_frame_equal(summary(one), summary(two))
    # the clean rows are the unperturbed trials
    plain = run_trial(config.make_env(), scripted_action, seed=config.trial_seed + 1, steps=config.trial_steps)
    row = one[(one.controller == "scripted") & (one.factor == "clean") & (one.trial == 1)].iloc[0]
    assert row.reward == plain.mean_reward and row.steps == plain.steps_taken
    # and the harsh turn changes the scripted controller's trials
    scripted = one[one.controller == "scripted"]
    turned = scripted[(scripted.factor == "start_turned") & (scripted.level == "harsh")]["reward"].to_numpy()
    assert not np.array_equal(turned, scripted[scripted.factor == "clean"]["reward"].to_numpy())


def test_summary_and_figure(quick_run):
    config = Config.load(quick_run / "config.json")
    table = reality_gap(config, quick_run, references=("stand_still",), factors=("latency",), trials=2, workers=1)
    reduced = summary(table)
    assert list(reduced["factor"].unique()) == ["clean", "latency", "all"]
    named = [c for c in conditions(("latency",)) if c[1] != "harsh"]  # a suite given as it is runs just that
    given = reality_gap(config, quick_run, references=("stand_still",), suite=named, trials=2, workers=1)
    pd.testing.assert_frame_equal(given, table[table["level"] != "harsh"].reset_index(drop=True))
    for _, row in reduced.iterrows():
        assert row.reward_low <= row.reward_iqm <= row.reward_high
        assert row.trials == 2
    text = format_summary(reduced)
    assert "latency" in text and "0/2" in text
    _, axes = figure_reality_gap(reduced)
    assert set(axes) == {"reward_mean realistic", "reward_mean harsh", "handover_rate realistic", "handover_rate harsh"}
    # three controllers, one marker series each; realistic shows latency and all, harsh latency only
    assert len(axes["reward_mean realistic"].lines[0].get_xdata()) == 2
    assert len(axes["reward_mean harsh"].lines[0].get_xdata()) == 1


def test_command_writes_the_table_and_the_figure(quick_run, tmp_path, capsys):
    out = tmp_path / "gap" / "reality_gap.parquet"
    code = main(["evaluate", "--suite", "reality-gap", "--run", str(quick_run), "--trials", "2", "--factors",
                 "ball_lost", "--references", "scripted", "--workers", "1", "--out", str(out)])  # fmt: skip
    assert code == 0
    table = pd.read_parquet(out)
    assert set(table["factor"]) == {"clean", "ball_lost", "all"}
    assert out.with_suffix(".png").stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "ball_lost" in printed and "scripted" in printed and str(out) in printed
