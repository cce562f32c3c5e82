"""Algorithm 1 end to end on the real environment: both algorithms, tables, artifacts, determinism."""

import json

import numpy as np
import pandas as pd
import pytest
from run_comparison import assert_same_policy

from pistam.algorithm.events import Observer
from pistam.algorithm.loop import WALL_CLOCK_COLUMNS, epsilon_at, run
from pistam.cli import main
from pistam.config import Config
from pistam.env import FEATURE_NAMES, FEATURE_SCALE
from pistam.models.policy import load
from pistam.models.sta import Theta, log_affordances
from pistam.uct.similarity import near_mask

TRIAL_COLUMNS = {"algorithm", "iteration", "trial", "seed", "mean_reward", "success"}
SEARCH_COLUMNS = {"algorithm", "iteration", "t", "expanded_affordance", "expanded_random", "expanded_all",
                  "rollout_steps", "seconds"}  # fmt: skip


def _policy_name(config):
    """The file an iteration's π is saved in: GMMs as plain arrays, scikit-learn classifiers with skops."""
    return "policy.npz" if config.policy.startswith("gmm") else "policy.skops"


def _quick(tmp_path, name, *extra):
    out = tmp_path / name
    assert main(["reproduce", "--quick", "--no-record", "--no-figures", "--no-progress", "--out", str(out),
                 *extra]) == 0  # fmt: skip
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("loop")
    return _quick(tmp, "a"), _quick(tmp, "b")


def test_tables_have_the_promised_columns(runs):
    out, _ = runs
    trials = pd.read_parquet(out / "trials.parquet")
    searches = pd.read_parquet(out / "searches.parquet")
    iterations = pd.read_parquet(out / "iterations.parquet")
    assert TRIAL_COLUMNS <= set(trials.columns)
    assert SEARCH_COLUMNS <= set(searches.columns)
    assert {"algorithm", "iteration", "iteration_seconds", "reward_mean", "reward_std"} <= set(iterations.columns)
    config = Config.load(out / "config.json")
    n = config.iterations
    assert sorted(trials["algorithm"].unique()) == ["baseline", "pistam"]
    assert len(trials) == 2 * (n + 1) * config.trials
    assert len(searches) == 2 * n * config.rollin_steps
    assert trials["mean_reward"].between(0, 1).all()


def test_pistam_expands_fewer_states_than_the_baseline_from_iteration_1_on(runs):
    searches = pd.read_parquet(runs[0] / "searches.parquet")
    per_iteration = searches.groupby(["iteration", "algorithm"])["expanded"].sum().unstack()
    config = Config.load(runs[0] / "config.json")
    assert config.prior == "demonstrations" and epsilon_at(config, 1) == config.epsilon  # θ_0 knows: ε_1 = ε
    assert len(per_iteration) == config.iterations
    assert (per_iteration["pistam"] < per_iteration["baseline"]).all(), per_iteration
    pistam = searches[searches.algorithm == "pistam"]
    baseline = searches[searches.algorithm == "baseline"]
    assert (pistam["expanded_all"] == 0).all() and (pistam["expanded_affordance"] > 0).all()
    assert (baseline["expanded_affordance"] == 0).all() and (baseline["expanded_random"] == 0).all()
    assert (pistam[["expanded_affordance", "expanded_random"]].sum(axis=1) == pistam["expanded"]).all()


def test_the_baseline_expands_every_action_at_every_level_root(runs):
    config = Config.load(runs[0] / "config.json")
    baseline = pd.read_parquet(runs[0] / "searches.parquet").query("algorithm == 'baseline'")
    # each level root expands all 27 actions once, then more expansions deeper in the tree
    assert (baseline["expanded"] >= 27 * baseline["levels"]).all()
    assert (baseline["levels"] <= config.horizon).all()


def test_artifacts_load_without_pickle_and_datasets_have_no_conflicting_duplicates(runs):
    out = runs[0]
    config = Config.load(out / "config.json")
    for algorithm in ("pistam", "baseline"):
        for i in range(config.iterations + 1):
            folder = out / algorithm / f"iteration_{i:02d}"
            theta = Theta.load(folder / "theta.npz")
            policy = load(folder / _policy_name(config))
            dataset = pd.read_parquet(folder / "dataset.parquet")
            assert theta.n_actions == 27 and len(theta.feature_names) == len(FEATURE_NAMES)
            x = dataset[list(FEATURE_NAMES)].to_numpy()
            assert policy.predict(x[:5]).shape == (5,)
            near = near_mask(x, x, scale=FEATURE_SCALE, rho=config.rho)
            np.fill_diagonal(near, False)
            labels = dataset["action"].to_numpy()
            assert not (near & (labels[:, None] != labels[None, :])).any()
        last = pd.read_parquet(out / algorithm / f"iteration_{config.iterations:02d}" / "dataset.parquet")
        assert (last["source"] == "uct").sum() > 0


def test_same_seed_gives_identical_datasets_theta_and_tables(runs):
    a, b = runs
    for name in ("trials", "searches", "iterations"):
        ta, tb = pd.read_parquet(a / f"{name}.parquet"), pd.read_parquet(b / f"{name}.parquet")
        drop = [c for c in WALL_CLOCK_COLUMNS if c in ta.columns]
        pd.testing.assert_frame_equal(ta.drop(columns=drop), tb.drop(columns=drop))
    for folder in sorted(p.relative_to(a) for p in a.glob("*/iteration_*")):
        pd.testing.assert_frame_equal(pd.read_parquet(a / folder / "dataset.parquet"),
                                      pd.read_parquet(b / folder / "dataset.parquet"))  # fmt: skip
        if (a / folder / "policy.skops").exists():
            assert_same_policy(a / folder / "policy.skops", b / folder / "policy.skops")
        npz = ["theta.npz"] + (["policy.npz"] if (a / folder / "policy.npz").exists() else [])
        for name in npz:
            with np.load(a / folder / name, allow_pickle=False) as x, np.load(b / folder / name) as y:
                assert set(x.files) == set(y.files)
                for key in x.files:
                    assert np.array_equal(x[key], y[key]), (folder, name, key)
    assert json.loads((a / "config.json").read_text()) == json.loads((b / "config.json").read_text())


def test_a_different_seed_gives_a_different_run(tmp_path, runs):
    other = _quick(tmp_path, "c", "--seed", "7")
    a = pd.read_parquet(runs[0] / "searches.parquet")
    c = pd.read_parquet(other / "searches.parquet")
    assert not a["expanded"].equals(c["expanded"]) or not a["rollout_steps"].equals(c["rollout_steps"])


def test_bad_config_gets_one_clear_error(tmp_path):
    with pytest.raises(ValueError, match="epsilon must be a finite number in"):
        Config(epsilon=1.5)
    with pytest.raises(ValueError, match="algorithms"):
        Config(algorithms=("dagger",))
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"horizont": 4}))
    with pytest.raises(ValueError, match="unknown config fields"):
        Config.load(bad)


def test_policy_data_searched_trains_the_policy_on_uct_labels_only():
    from pistam.algorithm.loop import fit_models

    rng = np.random.default_rng(0)
    x = rng.normal(size=(60, len(FEATURE_NAMES)))
    frame = pd.DataFrame(x, columns=list(FEATURE_NAMES))
    frame["action"] = np.r_[np.zeros(30, int), np.ones(30, int)]  # D0 says 0, the searches say 1
    frame["source"] = ["d0"] * 30 + ["uct"] * 30
    all_policy, theta_all = fit_models(frame, Config(policy_data="all", mirror="none"), 1)
    searched = Config(policy_data="searched", mirror="none", policy_prior=False)
    searched_policy, theta_searched = fit_models(frame, searched, 1)
    assert list(all_policy.classes_) == [0, 1]
    assert list(searched_policy.classes_) == [1]
    kept, _ = fit_models(frame, searched.replace(policy_prior=True), 1)  # the default: π keeps the demonstrations
    assert list(kept.classes_) == [0, 1]
    small, _ = fit_models(frame, searched.replace(policy_prior=True, policy_estimators=3, policy_l2=0.5), 1)
    assert small.named_steps["classify"].n_iter_ == 3  # Config.policy_estimators reaches the classifier
    assert small.named_steps["classify"].l2_regularization == 0.5  # and Config.policy_l2
    assert np.array_equal(theta_all.n_samples, theta_searched.n_samples)  # θ sees all of D either way
    d0_only = frame.iloc[:30]
    first, _ = fit_models(d0_only, Config(policy_data="searched", mirror="none"), 0)
    assert list(first.classes_) == [0]  # π0 still on D0
    with pytest.raises(ValueError, match="policy_data"):
        Config(policy_data="demonstrations")


def test_policy_data_delta_leaves_the_wide_rollins_pairs_to_theta():
    """``policy_data`` "delta": π learns from the searched pairs of the roll-ins from Δ, θ from those and the
    wide roll-ins' (the last ``rollins_wide`` of each iteration, t > (rollins − rollins_wide)·T); "delta_near"
    keeps the pairs of the near roll-ins (the last ``rollins_near``) for π too."""
    from pistam.algorithm.loop import fit_models

    rng = np.random.default_rng(0)
    frame = pd.DataFrame(rng.normal(size=(90, len(FEATURE_NAMES))), columns=list(FEATURE_NAMES))
    frame["action"] = np.r_[np.zeros(30, int), np.full(30, 3), np.full(30, 5)]
    frame["source"] = ["d0"] * 30 + ["uct"] * 60
    frame["t"] = np.r_[np.zeros(30, int), np.arange(1, 31), np.arange(61, 91)]  # roll-in 0 and roll-in 2 (T = 30)
    # a random D0 leaves θ once searches have labelled states
    config = Config(rollin_lateral=0.25, rollins=3, rollins_wide=1, policy_data="delta", mirror="none", rollins_near=0,
                    prior="random")  # fmt: skip
    delta, theta = fit_models(frame, config, 1)
    assert list(delta.classes_) == [3]
    assert theta.n_samples[[0, 3, 5]].tolist() == [0, 30, 30]
    searched, theta_searched = fit_models(frame, config.replace(policy_data="searched"), 1)
    assert list(searched.classes_) == [3, 5] and np.array_equal(theta.n_samples, theta_searched.n_samples)
    two_wide, _ = fit_models(frame, config.replace(rollins_wide=2), 1)  # roll-in 1 is wide too: t 31–60
    assert list(two_wide.classes_) == [3]
    no_wide, _ = fit_models(frame, config.replace(rollins_wide=0), 1)
    assert list(no_wide.classes_) == [3, 5]
    near = config.replace(rollins_near=1, policy_data="delta_near")  # roll-in 2 starts near the ball
    assert list(fit_models(frame, near, 1)[0].classes_) == [3, 5]
    assert list(fit_models(frame, near.replace(policy_data="delta"), 1)[0].classes_) == [3]
    assert list(fit_models(frame, near.replace(rollins_near=0), 1)[0].classes_) == [3]  # beside Δ: dropped
    demonstrations = config.replace(prior="demonstrations", policy_prior=True)  # π keeps a prior D0, as θ does
    assert list(fit_models(frame, demonstrations, 1)[0].classes_) == [0, 3]  # the wide roll-in's pairs still not
    assert list(fit_models(frame, demonstrations.replace(policy_prior=False), 1)[0].classes_) == [3]
    assert list(fit_models(frame, demonstrations.replace(prior="random"), 1)[0].classes_) == [3]  # random: dropped
    first, _ = fit_models(frame.iloc[:30].drop(columns="t"), config, 0)
    assert list(first.classes_) == [0]  # π0 on D0, which has no t
    frame["t"] = frame["t"].where(frame["source"] == "uct")  # D0's t is missing once D holds searched pairs
    assert list(fit_models(frame, config, 1)[0].classes_) == [3]


def test_theta_data_searched_fits_theta_on_uct_labels_only_and_class_weight_balances_pi():
    from pistam.algorithm.loop import fit_models

    rng = np.random.default_rng(0)
    frame = pd.DataFrame(rng.normal(size=(90, len(FEATURE_NAMES))), columns=list(FEATURE_NAMES))
    frame["action"] = np.r_[np.zeros(30, int), np.ones(40, int), np.full(20, 2)]
    frame["source"] = ["d0"] * 30 + ["uct"] * 60
    _, theta_all = fit_models(frame, Config(theta_data="all", mirror="policy", prior="random"), 1)  # θ on D as it is
    _, theta_searched = fit_models(frame, Config(theta_data="searched", mirror="policy", prior="random"), 1)
    assert theta_all.n_samples[:3].tolist() == [30, 40, 20]
    assert theta_searched.n_samples[:3].tolist() == [0, 40, 20] and not theta_searched.active[0]
    _, theta_prior = fit_models(frame, Config(theta_data="searched", prior="eye_contact", mirror="policy"), 1)
    assert theta_prior.n_samples[:3].tolist() == [30, 40, 20]  # a prior D0 stays in θ
    gmm = Config(policy="gmm", mirror="none", policy_prior=False)  # π on the searched pairs; 0 and 1 are mirrors
    plain, _ = fit_models(frame, gmm, 1)
    balanced, _ = fit_models(frame, gmm.replace(class_weight="balanced"), 1)
    np.testing.assert_allclose(np.exp(plain.class_log_prior_), [40 / 60, 20 / 60])
    np.testing.assert_allclose(np.exp(balanced.class_log_prior_), [0.5, 0.5])
    forest, _ = fit_models(frame, Config(class_weight="balanced", policy="random_forest"), 1)
    assert forest.named_steps["classify"].class_weight == "balanced"


def test_every_rollin_searches_its_steps_and_each_search_has_its_own_seed():
    from pistam.algorithm.loop import run

    config = Config.quick(rollins=2, iterations=1, record=False, algorithms=("pistam",))
    result = run(config, "pistam", progress=False)
    searches = result.searches[result.searches["iteration"] == 1]
    assert list(searches["t"]) == list(range(1, 2 * config.rollin_steps + 1))
    uct = result.dataset[result.dataset["source"] == "uct"]
    assert set(uct["t"]) <= set(searches["t"]) and uct["t"].max() > config.rollin_steps  # the second roll-in


@pytest.mark.parametrize("policy", ["gmm-raw", "random_forest"])
def test_the_policy_is_pluggable_and_saved_without_pickle(tmp_path, policy):
    from pistam.algorithm.loop import run

    config = Config.quick(iterations=1, record=False, algorithms=("pistam",), policy=policy)
    result = run(config, "pistam", out_dir=tmp_path, progress=False)
    loaded = load(tmp_path / "pistam" / "iteration_01" / _policy_name(config))
    x = result.dataset.loc[:, list(FEATURE_NAMES)].to_numpy()
    assert np.array_equal(loaded.predict(x), result.policy.predict(x))


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("rollout", "greedy", "rollout must be one of"),
        ("backup", "max", "backup must be one of"),
        ("value", "median", "value must be one of"),
        ("policy", "svm", "policy must be one of"),
        ("theta_encoding", "pca", "theta_encoding must be one of"),
        ("rollins", 0, "rollins must be an int in"),
        ("rollins", True, "rollins must be an int in"),
        ("policy_k_max", 0, "policy_k_max must be an int in"),
        ("present_reach", 0.5, "present_reach must be a finite number in"),
        ("prior", "oracle", "prior must be one of"),
        ("theta_data", "d0", "theta_data must be one of"),
        ("rollin_lateral", 0.6, "rollin_lateral must be a finite number in"),
        ("rollin_lateral", "wide", "rollin_lateral must be a finite number in"),
        ("policy_prior", 1, "policy_prior must be true or false"),
    ],
)
def test_new_settings_are_validated(field, value, message):
    with pytest.raises(ValueError, match=message):
        Config(**{field: value})


def test_paper_literal_settings_are_all_still_accepted():
    paper = Config(
        rollout="random", backup="final", value="average", policy="gmm-raw", theta_encoding="raw",
        policy_data="all", rollins=1, rollin_lateral=None, present_reach=0.0, afforded_top=0,
        epsilon_schedule="constant",
    )  # fmt: skip
    assert Config.from_json(paper.to_json()) == paper


def test_cli_policy_flag_picks_the_classifier(tmp_path):
    out = _quick(tmp_path, "rf", "--policy", "random_forest", "--no-ladder")
    assert json.loads((out / "config.json").read_text())["policy"] == "random_forest"
    assert (out / "pistam" / "iteration_02" / "policy.skops").exists()
    assert not (out / "pistam" / "iteration_02" / "policy.npz").exists()


def test_cli_theta_data_flag_sets_what_theta_is_fitted_on(capsys):
    from pistam.cli import build_parser
    from pistam.commands import config_from_args as _config

    parser = build_parser()
    assert _config(parser.parse_args(["reproduce", "--theta-data", "all"])).theta_data == "all"
    assert _config(parser.parse_args(["train", "--quick", "--theta-data", "searched"])).theta_data == "searched"
    assert _config(parser.parse_args(["reproduce"])).theta_data == Config().theta_data
    assert _config(parser.parse_args(["reproduce", "--epsilon-inactive", "1"])).epsilon_inactive == 1.0
    assert _config(parser.parse_args(["reproduce", "--epsilon-inactive", "0"])).epsilon_inactive == 0.0
    assert _config(parser.parse_args(["reproduce"])).epsilon_inactive is None
    assert _config(parser.parse_args(["reproduce", "--epsilon-schedule", "constant"])).epsilon_schedule == "constant"
    assert _config(parser.parse_args(["reproduce"])).epsilon_schedule == Config().epsilon_schedule
    with pytest.raises(ValueError, match="epsilon_inactive"):
        _config(parser.parse_args(["reproduce", "--epsilon-inactive", "2"]))
    with pytest.raises(SystemExit):
        parser.parse_args(["reproduce", "--theta-data", "d0"])
    assert "invalid choice: 'd0'" in capsys.readouterr().err


def test_epsilon_schedule_constant_is_the_papers_and_decay_is_epsilon_over_i():

    assert Config().epsilon_schedule == "all-first"
    constant, decay = Config(epsilon=0.3, epsilon_schedule="constant"), Config(epsilon=0.3, epsilon_schedule="decay")
    assert [epsilon_at(constant, i) for i in range(1, 5)] == [0.3, 0.3, 0.3, 0.3]
    assert [epsilon_at(decay, i) for i in range(1, 5)] == [0.3, 0.3 / 2, 0.3 / 3, 0.3 / 4]
    assert epsilon_at(decay.replace(epsilon=0.0), 3) == 0.0
    with pytest.raises(ValueError, match="iteration must be ≥ 1"):
        epsilon_at(decay, 0)
    with pytest.raises(ValueError, match="epsilon_schedule must be one of"):
        Config(epsilon_schedule="linear")
    assert Config.from_json(decay.to_json()).epsilon_schedule == "decay"
    first = Config(epsilon=0.3, epsilon_schedule="all-first", prior="random")
    assert [epsilon_at(first, i) for i in range(1, 5)] == [1.0, 0.3 / 2, 0.3 / 3, 0.3 / 4]
    for prior in ("eye_contact", "demonstrations"):  # θ_0 knows
        assert [epsilon_at(first.replace(prior=prior), i) for i in (1, 2)] == [0.3, 0.3 / 2]


def test_all_first_makes_pistam_s_first_iteration_the_baseline_s_and_the_later_ones_its_own(tmp_path):
    config = Config.quick(epsilon_schedule="all-first", rollins=2, prior="random")  # θ_0 of random pairs
    results = {
        name: run(c, algorithm, progress=False, out_dir=tmp_path / name)
        for name, c, algorithm in (
            ("pistam", config, "pistam"),
            ("baseline", config, "baseline"),
            ("decay", config.replace(epsilon_schedule="decay"), "pistam"),
        )
    }

    def first(name):
        folder = tmp_path / name / results[name].algorithm / "iteration_01"
        return pd.read_parquet(folder / "dataset.parquet"), Theta.load(folder / "theta.npz")

    (d_pistam, theta_pistam), (d_baseline, theta_baseline), (d_decay, _) = map(first, results)
    pd.testing.assert_frame_equal(d_pistam, d_baseline)
    assert np.array_equal(theta_pistam.means, theta_baseline.means)
    assert not d_decay.equals(d_baseline)
    searches = {name: r.searches.drop(columns=["algorithm", "seconds"]) for name, r in results.items()}
    one = {name: s[s["iteration"] == 1].reset_index(drop=True) for name, s in searches.items()}
    pd.testing.assert_frame_equal(one["pistam"], one["baseline"])
    assert (one["pistam"]["expanded_all"] > 0).all() and (one["decay"]["expanded_all"] == 0).all()
    two = {name: s[s["iteration"] == 2] for name, s in searches.items()}
    assert (two["pistam"]["expanded_all"] == 0).all() and (two["pistam"]["expanded_affordance"] > 0).all()
    assert two["pistam"]["expanded"].sum() < two["baseline"]["expanded"].sum()


def test_epsilon_inactive_is_none_by_default_and_a_probability():
    assert Config().epsilon_inactive is None
    assert Config(epsilon_inactive=1.0).epsilon_inactive == 1.0
    assert Config.from_json(Config(epsilon_inactive=0.3).to_json()).epsilon_inactive == 0.3
    for bad in (1.5, -0.1, True, "0.3"):
        with pytest.raises(ValueError, match="epsilon_inactive"):
            Config(epsilon_inactive=bad)


def test_a_search_of_iteration_i_with_decay_legalises_with_epsilon_over_i():
    from pistam.algorithm.datasets import config_dataset
    from pistam.algorithm.loop import fit_models, search_state
    from pistam.env.simulator import HandoverSimulator

    config = Config.quick(epsilon=0.6, epsilon_schedule="decay")
    _, theta = fit_models(config_dataset(config), config, 0)
    env = config.make_env()
    env.reset(seed=3)
    sim = HandoverSimulator(env)
    results = {
        name: [search_state(sim, c, "pistam", theta, iteration=3, t=t) for t in range(1, 6)]
        for name, c in (
            ("decay", config),
            ("0.2", config.replace(epsilon=0.2, epsilon_schedule="constant")),
            ("0.6", config.replace(epsilon_schedule="constant")),
        )
    }
    random = {name: [r.expanded_random for r in rs] for name, rs in results.items()}
    assert random["decay"] == random["0.2"]  # ε_3 = 0.6 / 3
    assert sum(random["decay"]) < sum(random["0.6"])
    for a, b in zip(results["decay"], results["0.2"], strict=True):
        assert np.array_equal(a.actions, b.actions) and np.array_equal(a.values, b.values)


def test_epsilon_inactive_is_the_chance_of_the_actions_theta_has_no_data_of():
    from pistam.algorithm.datasets import config_dataset
    from pistam.algorithm.loop import fit_models, search_state
    from pistam.env.simulator import HandoverSimulator

    config = Config.quick(epsilon=0.6, epsilon_schedule="decay", d0_per_action=10, mirror="policy", prior="random")
    d0 = config_dataset(config)  # random labels: every action has pairs
    seen = d0[d0["action"] < 9]  # θ has a mixture for 9 of the 27 actions only
    _, partial = fit_models(seen, config, 0)
    _, full = fit_models(d0, config, 0)
    assert (full.n_components > 0).all() and (partial.n_components[9:] == 0).all()
    assert np.isinf(log_affordances(partial, d0[list(FEATURE_NAMES)].to_numpy()[:1])[0, 9:]).all()
    env = config.make_env()
    env.reset(seed=3)
    sim = HandoverSimulator(env)

    def random_expansions(c, theta):
        return [search_state(sim, c, "pistam", theta, iteration=3, t=t).expanded_random for t in range(1, 6)]

    active = config.replace(epsilon_inactive=0.3)
    assert random_expansions(active, full) == random_expansions(config, full)  # no inactive action: no change
    assert sum(random_expansions(active, partial)) > sum(random_expansions(config, partial))


def test_afforded_top_makes_the_k_most_afforded_actions_legal_in_every_search_node():
    from pistam.algorithm.datasets import config_dataset
    from pistam.algorithm.loop import fit_models, search_state
    from pistam.env.simulator import HandoverSimulator

    config = Config.quick(epsilon=0.0, epsilon_schedule="constant", simulations_per_legal=1)
    _, theta = fit_models(config_dataset(config), config, 0)
    env = config.make_env()
    env.reset(seed=3)
    sim = HandoverSimulator(env)
    expanded = {}
    for k in (0, 5):
        chosen = config.replace(afforded_top=k)
        result = search_state(sim, chosen, "pistam", theta, iteration=1, t=1, record_trace=True)
        for level in result.trace:
            reason = level.root_legal.reason
            assert (reason == 2).sum() == 0  # ε = 0: nothing is legal by chance
            assert (reason == 1).sum() >= max(k, 1)
        expanded[k] = result.expanded_affordance
    assert expanded[5] > expanded[0]
    assert Config().afforded_top == 6 and Config(afforded_top=0).afforded_top == 0  # 0: Eq. 2 alone
    with pytest.raises(ValueError, match="afforded_top must be an int in"):
        Config(afforded_top=28)


class _RollinLog(Observer):
    """Keeps each roll-in step's action and each search's a*_1, by t."""

    def __init__(self):
        self.steps, self.first, self.features = {}, {}, {}

    def rollin_step(self, *, algorithm, iteration, t, features, action, reward) -> None:
        self.steps[(iteration, t)] = action
        self.features[(iteration, t)] = np.array(features)

    def search_done(self, *, algorithm, iteration, t, result) -> None:
        self.first[(iteration, t)] = int(result.actions[0])


def test_an_expert_led_rollin_steps_with_the_previous_search_and_is_the_same_on_two_workers():
    """rollin_expert = 1: every step after a roll-in's first takes the search's a*_1 at the state before it;
    the roll-ins run on the workers with their own Generators, so two workers give the same run."""
    config = Config.quick(
        rollins=2, rollin_steps=4, iterations=1, rollin_expert=1.0, record=False, rollin_world="nominal"
    )
    log = _RollinLog()
    one = run(config, "pistam", progress=False, observer=log)
    led = [(t, log.steps[(1, t)] == log.first[(1, t - 1)]) for t in range(1, 9) if (t - 1) % config.rollin_steps != 0]
    assert len(led) == 6 and all(same for _, same in led)
    two = run(config, "pistam", progress=False, workers=2)
    pd.testing.assert_frame_equal(one.dataset, two.dataset)
    keep = [c for c in one.searches.columns if c not in WALL_CLOCK_COLUMNS]
    pd.testing.assert_frame_equal(one.searches[keep], two.searches[keep])
    follow = run(config.replace(rollin_expert=0.0), "pistam", progress=False, observer=(plain := _RollinLog()))
    assert follow.dataset.shape[1] == one.dataset.shape[1]
    assert [plain.steps[(1, t)] for t in range(1, 9)] != [log.steps[(1, t)] for t in range(1, 9)]


def test_rollin_lateral_widens_only_the_lateral_offset_of_the_rollin_starts():
    """``rollin_lateral`` L: a roll-in's s_0 is Δ's start of its seed with the lateral offset redrawn in ±L
    from that seed; None is Δ itself. Both roll-in paths (β = 0 and β > 0) start there."""
    from pistam.algorithm.rollin import rollin_reset
    from pistam.env import FEATURE_INDEX
    from pistam.seeds import start_seed

    # π learns from the wide roll-ins
    wide = Config.quick(rollin_lateral=0.3, policy_data="searched", rollin_world="nominal")
    env = wide.make_env()
    y, x, yaw = (FEATURE_INDEX[n] for n in ("base_y", "base_x", "base_yaw"))
    lateral = []
    for seed in range(12):
        delta = env.reset(seed=seed)[0]
        assert np.array_equal(rollin_reset(env, Config.quick(), seed, 0), delta)
        start = rollin_reset(env, wide, seed, 0)
        assert np.array_equal(start, rollin_reset(env, wide, seed, 5))  # the seed alone decides
        assert start[x] == delta[x] and start[yaw] == delta[yaw] and abs(delta[y]) <= 0.05 + 1e-9
        lateral.append(start[y])
    assert max(np.abs(lateral)) <= 0.3 and max(np.abs(lateral)) > 0.15 and min(lateral) < 0 < max(lateral)
    for beta in (0.0, 1.0):
        config = wide.replace(rollins=2, rollin_steps=3, iterations=1, rollin_expert=beta, record=False)
        log = _RollinLog()
        run(config, "pistam", progress=False, observer=log)
        for k in range(2):
            t = k * config.rollin_steps + 1
            rollin_reset(env, config, start_seed(config.seed, 1, k), k)
            after = env.step(log.steps[(1, t)])[0]
            assert np.allclose(log.features[(1, t)], after)
            assert abs(after[y] - rollin_reset(env, config, start_seed(config.seed, 1, k), k)[y]) < 0.05


def test_rollins_wide_widens_only_the_last_rollins_of_an_iteration():
    """``rollins_wide`` W: of R roll-ins, the last W start within ±``rollin_lateral``, the first R − W from Δ
    itself; None widens all of them. Both roll-in paths (β = 0 and β > 0) start there."""
    from pistam.algorithm.rollin import is_wide, rollin_reset
    from pistam.env import FEATURE_INDEX
    from pistam.seeds import start_seed

    wide = Config.quick(rollin_lateral=0.3, rollins=3, policy_data="searched", rollin_world="nominal")
    assert [is_wide(wide, k) for k in range(3)] == [True] * 3
    assert [is_wide(wide.replace(rollins_wide=1), k) for k in range(3)] == [False, False, True]
    assert [is_wide(wide.replace(rollins_wide=0), k) for k in range(3)] == [False] * 3
    assert [is_wide(Config.quick(rollins=3), k) for k in range(3)] == [False] * 3
    env = wide.make_env()
    y = FEATURE_INDEX["base_y"]
    mixed = wide.replace(rollins_wide=1)
    moved = [seed for seed in range(6) if rollin_reset(env, mixed, seed, 2)[y] != env.reset(seed=seed)[0][y]]
    assert len(moved) == 6
    for seed in range(6):
        for k in (0, 1):
            assert np.array_equal(rollin_reset(env, mixed, seed, k), env.reset(seed=seed)[0])
        assert np.array_equal(rollin_reset(env, mixed, seed, 2), rollin_reset(env, wide, seed, 0))
    for beta in (0.0, 1.0):
        config = mixed.replace(rollin_steps=2, iterations=1, rollin_expert=beta, record=False)
        log = _RollinLog()
        run(config, "pistam", progress=False, observer=log)
        for k in range(3):
            start = rollin_reset(env, config, start_seed(config.seed, 1, k), k)
            after = env.step(log.steps[(1, k * config.rollin_steps + 1)])[0]
            assert np.allclose(log.features[(1, k * config.rollin_steps + 1)], after)
            assert (start[y] != env.reset(seed=start_seed(config.seed, 1, k))[0][y]) == (k == 2)


def test_wide_steps_shortens_the_wide_rollins_and_keeps_every_rollin_s_t():
    """``wide_steps`` W: a wide roll-in takes W steps (t = k·T + 1 … k·T + W), the others T; the same on both
    roll-in paths and on two workers."""
    from pistam.algorithm.rollin import n_rollin_steps, rollin_times

    config = Config.quick(
        rollin_lateral=0.3, rollins=3, rollins_wide=1, wide_steps=2, rollin_steps=4, rollin_world="nominal"
    )
    assert [list(rollin_times(config, k)) for k in range(3)] == [[1, 2, 3, 4], [5, 6, 7, 8], [9, 10]]
    assert n_rollin_steps(config) == 10 and n_rollin_steps(config.replace(wide_steps=None)) == 12
    expected = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
    for beta in (0.0, 0.5):
        beta_config = config.replace(iterations=1, rollin_expert=beta, record=False, algorithms=("pistam",))
        log = _RollinLog()
        one = run(beta_config, "pistam", progress=False, observer=log)
        searches = one.searches[one.searches["iteration"] == 1]
        assert list(searches["t"]) == expected and sorted(t for i, t in log.steps if i == 1) == expected
        two = run(beta_config, "pistam", progress=False, workers=2)
        pd.testing.assert_frame_equal(one.dataset, two.dataset)
    for bad in (0, 5):
        with pytest.raises(ValueError, match=r"wide_steps must be None or an int in \[1, rollin_steps = 4\]"):
            config.replace(wide_steps=bad)
    assert n_rollin_steps(Config.quick(rollins=3, rollins_wide=1, wide_steps=2)) == 9  # no wide starts: ignored
    assert Config(rollin_lateral=0.25, rollins=12, rollins_wide=6, policy_data="delta").rollins_wide == 6


def test_theta_shrinkage_reaches_theta_and_leaves_the_policy_alone():
    """``Config.theta_shrinkage`` κ: θ_i is ``fit_theta(..., shrinkage=κ)`` of the same pairs (θ_0 on the random
    D0 too), θ_0 of a prior D0 is Eq. 3's maximum-likelihood fit, and the policy is the same as with κ = 0."""
    from pistam.algorithm.datasets import config_dataset
    from pistam.algorithm.loop import fit_models
    from pistam.env import ACTION_NAMES, FEATURE_NAMES
    from pistam.models.sta import fit_theta
    from pistam.seeds import theta_seed

    config = Config.quick(mirror="policy", prior="random")  # θ on D as it is: fit_theta of the same pairs compares
    d0 = config_dataset(config)
    plain_policy, plain = fit_models(d0, config.replace(theta_shrinkage=0.0), 1)
    policy, shrunk = fit_models(d0, config.replace(theta_shrinkage=10.0), 1)
    x, y = d0.loc[:, list(FEATURE_NAMES)].to_numpy(), d0["action"].to_numpy()
    np.testing.assert_array_equal(policy.predict_proba(x), plain_policy.predict_proba(x))
    assert not np.array_equal(shrunk.precisions_cholesky, plain.precisions_cholesky)
    np.testing.assert_array_equal(shrunk.means, plain.means)
    direct = fit_theta(
        x, y, action_names=ACTION_NAMES, feature_names=FEATURE_NAMES, k_max=config.k_max, reg_covar=config.reg_covar,
        encoding=config.theta_encoding, shrinkage=10.0, seed=theta_seed(config.seed, 1),
    )  # fmt: skip
    np.testing.assert_array_equal(shrunk.precisions_cholesky, direct.precisions_cholesky)
    random_prior = fit_models(d0, config.replace(theta_shrinkage=10.0), 0)[1]
    ml_random = fit_models(d0, config.replace(theta_shrinkage=0.0), 0)[1]
    assert not np.array_equal(random_prior.precisions_cholesky, ml_random.precisions_cholesky)
    eye = config.replace(prior="eye_contact")
    eye_d0 = config_dataset(eye)
    prior = fit_models(eye_d0, eye.replace(theta_shrinkage=10.0), 0)[1]
    ml_prior = fit_models(eye_d0, eye.replace(theta_shrinkage=0.0), 0)[1]
    np.testing.assert_array_equal(prior.precisions_cholesky, ml_prior.precisions_cholesky)
    later = fit_models(eye_d0, eye.replace(theta_shrinkage=10.0), 1)[1]
    assert not np.array_equal(later.precisions_cholesky, ml_prior.precisions_cholesky)


def test_aggregating_an_iterations_searches_at_once_gives_the_search_by_search_dataset():
    from types import SimpleNamespace

    from pistam.algorithm.datasets import config_dataset
    from pistam.algorithm.loop import aggregate_search, aggregate_searches

    config = Config.quick(record=False)
    d0 = config_dataset(config)
    x = d0.loc[:, list(FEATURE_NAMES)].to_numpy()
    rng = np.random.default_rng(3)
    searches = []
    for t in range(1, 9):  # odd t: states of D0 (which they replace); even t: near the previous search's and new
        if t % 2:
            states = x[rng.choice(len(x), size=3, replace=False)]
        else:
            states = np.concatenate([states + 0.1 * FEATURE_SCALE, x[rng.choice(len(x), size=1)] + 3 * FEATURE_SCALE])
        searches.append((t, SimpleNamespace(states=states, actions=rng.integers(27, size=len(states)))))
    searches.append((9, SimpleNamespace(states=np.empty((0, len(FEATURE_NAMES))), actions=np.empty(0, np.int64))))
    one_by_one = d0
    for t, result in searches:
        one_by_one = aggregate_search(one_by_one, result, iteration=1, t=t, rho=config.rho)
    at_once = aggregate_searches(d0, searches, iteration=1, rho=config.rho)
    pd.testing.assert_frame_equal(at_once, one_by_one)
    assert len(one_by_one) <= len(d0) - 12 + 16  # D0's states replaced, then the odd searches' own pairs
    assert set(one_by_one["t"].dropna()) == {2, 4, 6, 8}


def test_rollins_near_start_the_last_wide_rollins_near_the_ball():
    """``rollins_near`` K: the last K of the wide roll-ins start at a distance drawn in [NEAR_MIN,
    ``near_distance``] from their seed, with Δ's lateral offset and heading; the other wide roll-ins stay beside Δ."""
    from pistam.algorithm.rollin import NEAR_MIN, is_near, rollin_reset
    from pistam.env import FEATURE_INDEX

    config = Config.quick(rollin_lateral=0.3, rollins=4, rollins_wide=3, rollins_near=2, policy_data="delta")
    assert [is_near(config, k) for k in range(4)] == [False, False, True, True]
    assert not any(is_near(config.replace(rollins_near=0), k) for k in range(8))  # none, whatever k
    assert not any(is_near(config.replace(rollin_lateral=None), k) for k in range(4))
    env = config.make_env()
    x, y, yaw = (FEATURE_INDEX[n] for n in ("base_x", "base_y", "base_yaw"))
    distances = []
    for seed in range(12):
        delta = env.reset(seed=seed)[0]
        near = rollin_reset(env, config, seed, 3)
        assert np.array_equal(near, rollin_reset(env, config, seed, 2))  # the seed alone decides
        assert near[y] == delta[y] and near[yaw] == delta[yaw]
        assert not np.array_equal(rollin_reset(env, config, seed, 1)[[x, y]], near[[x, y]])  # beside Δ, not near
        distances.append(np.hypot(near[x], near[y]))
    lateral = np.array([env.reset(seed=s)[0][y] for s in range(12)])
    along = np.sqrt(np.array(distances) ** 2 - lateral**2)
    assert along.min() >= NEAR_MIN - 1e-6 and along.max() <= config.near_distance + 1e-6
    assert along.max() - along.min() > 0.05  # drawn, not fixed
    far = config.replace(near_distance=0.6)
    assert max(np.hypot(*rollin_reset(env, far, s, 3)[[x, y]]) for s in range(12)) > 0.3


def test_every_named_variant_of_the_loop_benchmark_is_a_valid_config():
    """``studies/loop_variants.py`` runs each named variant as the GMM defaults with a few fields changed; a
    default that makes one of them invalid (e.g. fewer roll-ins than ``rollins_wide``) must be caught here."""
    import importlib.util
    import sys
    from pathlib import Path

    studies = Path(__file__).parents[1] / "studies"
    sys.path.insert(0, str(studies))  # loop_variants imports _table from its own folder
    try:
        spec = importlib.util.spec_from_file_location("loop_variants", studies / "loop_variants.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(studies))
    assert {"default", "gmm", "paper", "previous-default", "near-4-both"} <= set(module.VARIANTS)
    base = Config(**module.GMM_POLICY)
    for name, overrides in module.VARIANTS.items():
        config = base.replace(record=False, **overrides)
        assert all(getattr(config, k) == v for k, v in overrides.items()), name
    assert base.replace(**module.VARIANTS["default"]) == Config()  # the defaults, named
    assert base.replace(**module.VARIANTS["near-4-both"]) == base  # the GMM defaults, named
    assert base.replace(**module.VARIANTS["paper"]) == Config.paper()  # the paper preset, every field
    previous = base.replace(**module.VARIANTS["previous-default"])
    assert (previous.rollins, previous.rollins_wide, previous.rollins_near, previous.mirror) == (12, 6, 0, "policy")
