"""``pistam heldout``: held-out seeds, the same table on any number of workers, and its report's arithmetic."""

import json

import numpy as np
import pandas as pd
import pytest

from pistam.cli import main
from pistam.config import Config
from pistam.experiments.heldout import COLUMNS, conditions_table, headline, heldout, of_clean_ci, report
from pistam.experiments.runfolder import config_hash
from pistam.seeds import DEVELOPMENT_SEEDS, HELD_OUT_SEEDS, HELD_OUT_TRIAL_SEED


def test_held_out_seeds_are_apart_from_the_development_ones():
    assert len(HELD_OUT_SEEDS) == 5 and not set(HELD_OUT_SEEDS) & set(DEVELOPMENT_SEEDS)
    trials = Config().trials
    development = set(range(Config().trial_seed, Config().trial_seed + trials))
    assert not development & set(range(HELD_OUT_TRIAL_SEED, HELD_OUT_TRIAL_SEED + 20))


def test_the_same_seeds_give_the_same_tables_on_one_and_two_workers():
    kwargs = dict(seeds=(3, 4), factors=("latency", "ball_height"), trials=2)
    one, it_one = heldout(Config.quick(), workers=1, **kwargs)
    two, it_two = heldout(Config.quick(), workers=2, **kwargs)
    pd.testing.assert_frame_equal(one, two)
    keep = [c for c in it_one.columns if c != "iteration_seconds"]
    pd.testing.assert_frame_equal(it_one[keep], it_two[keep])
    assert list(one.columns) == list(COLUMNS)
    assert len(one) == 2 * 2 * 4 * 2  # algorithms × seeds × (clean, 2 factors, all) × trials
    assert sorted(set(one["trial_seed"])) == [HELD_OUT_TRIAL_SEED, HELD_OUT_TRIAL_SEED + 1]
    assert set(it_one["iteration"]) == {0, 1, 2} and set(it_one["seed"]) == {3, 4}


def _table(pistam: dict, baseline: dict, seeds=(1, 2)) -> pd.DataFrame:
    """Trials with the given (rewards, successes) per algorithm and condition, the same on every seed."""
    rows = []
    for algorithm, by_condition in (("pistam", pistam), ("baseline", baseline)):
        for (factor, level), (rewards, successes) in by_condition.items():
            for seed in seeds:
                for k, (r, s) in enumerate(zip(rewards, successes, strict=True)):
                    rows.append((seed, algorithm, factor, level, np.nan, k, 90_000 + k, r, s, 10))
    return pd.DataFrame(rows, columns=list(COLUMNS))


def test_the_targets_are_counted_from_the_means_and_handover_rates():
    clean = ([0.8, 0.8, 0.8, 0.8], [True, True, True, True])
    table = _table(
        {("clean", "clean"): clean, ("latency", "realistic"): ([0.75] * 4, [True, True, True, False]),
         ("drift", "realistic"): ([0.70] * 4, [True] * 4),
         ("mass", "realistic"): ([0.8] * 4, [True, True, False, False])},
        {("clean", "clean"): ([0.5, 0.6, 0.7, 0.8], [False, True, True, True])},
    )  # fmt: skip
    rows = conditions_table(table).set_index(["algorithm", "factor"])
    assert rows.loc[("pistam", "latency"), "of_clean"] == pytest.approx(0.9375)
    assert rows.loc[("pistam", "latency"), "handovers"] == 0.75 and rows.loc[("pistam", "latency"), "target_met"]
    assert not rows.loc[("pistam", "drift"), "target_met"]  # 0.875× its clean reward
    assert not rows.loc[("pistam", "mass"), "target_met"]  # 50 % handovers
    assert rows.loc[("baseline", "clean"), "reward_iqm"] == pytest.approx(0.65)  # the middle half of 0.5…0.8 twice
    assert rows.loc[("pistam", "clean"), "seeds"] == 2 and rows.loc[("pistam", "clean"), "trials"] == 8
    iterations = pd.DataFrame(
        [(s, a, i, 0.0, 0.0, e, 0.0) for s in (1, 2) for a, e in (("pistam", 30), ("baseline", 100)) for i in (0, 3)],
        columns=["seed", "algorithm", "iteration", "reward_mean", "success_rate", "expanded", "iteration_seconds"],
    )
    head = headline(table, iterations)
    assert head["expansion_ratio"] == pytest.approx(0.3) and head["iteration"] == 3
    assert head["pistam"]["expanded"] == 60 and head["baseline"]["handovers"] == 0.75
    # P(X > Y) + ½ P(X = Y): 0.8 beats 0.5, 0.6 and 0.7 and ties 0.8, so (3 + ½) / 4 of every pair
    assert head["p_improvement"].value == pytest.approx(0.875)
    assert head["clean_target_met"]  # 0.8 ≥ 0.75, 100 % ≥ 80 %, 0.3 ≤ 0.35
    text = report(table, iterations)
    assert "P(π-STAM's reward > the baseline's, ties ½) = 0.875" in text and "| pistam | drift | realistic |" in text
    # drift keeps 0.70 / 0.80 of every clean trial, so its paired interval is that ratio alone
    assert "missed: drift 0.875× [0.875, 0.875] and 100%; mass 1.000× [1.000, 1.000] and 50%." in text
    with pytest.raises(ValueError, match="not the clean trials"):
        of_clean_ci(table[(table["factor"] != "drift") | (table["trial"] > 0)], "pistam", "drift", "realistic")
    kept = table[~table["factor"].isin(["drift", "mass"])]
    assert "in 1 of 1 perturbed conditions; the closest: latency 0.938× [0.938, 0.938] and 75%." in report(
        kept, iterations
    )


def test_cli_writes_the_tables_and_the_report(tmp_path, capsys):
    out = tmp_path / "held"
    assert (
        main(["heldout", "--quick", "--seeds", "3", "--factors", "latency", "--workers", "1", "--out", str(out)]) == 0
    )
    printed = capsys.readouterr().out
    assert "P(π-STAM's reward > the baseline's" in printed
    table = pd.read_parquet(out / "heldout.parquet")
    assert set(table["factor"]) == {"clean", "latency", "all"} and set(table["seed"]) == {3}
    assert (out / "heldout.md").read_text() in printed
    assert main(["heldout", "--quick", "--seeds", "3,x", "--out", str(tmp_path / "bad")]) == 2
    assert "--seeds must be comma-separated whole numbers" in capsys.readouterr().err
    other = tmp_path / "other"
    flags = ["--policy", "random_forest", "--mirror", "both", "--latency-compensation", "none"]
    flags += ["--theta-shrinkage", "10", "--prior", "random", "--no-policy-prior", "--factors", "", "--workers", "1"]
    flags += ["--rollin-world", "partner"]
    flags += ["--out", str(other)]
    assert main(["heldout", "--quick", "--seeds", "3", "--algorithms", "pistam", *flags]) == 0
    written = json.loads((other / "heldout.json").read_text())["config_hash"]
    named = Config.quick(policy="random_forest", mirror="both", latency_compensation="none", theta_shrinkage=10.0)
    named = named.replace(prior="random", policy_prior=False, rollin_world="partner")
    assert written == config_hash(named)
    assert written != config_hash(Config.quick())
