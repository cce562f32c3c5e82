"""Behaviour of pistam.figures.paper: the PNGs of a quick ``reproduce`` and the panels each figure function draws."""

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib import image as plt_image
from matplotlib.colors import to_rgba

from pistam.config import Config
from pistam.env import ACTION_NAMES
from pistam.evaluation import heatmaps
from pistam.evaluation.heatmaps import affordance_heatmaps, social_rule_log_affordances
from pistam.experiments.reproduce import reproduce
from pistam.figures import paper as figures

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    config = Config.quick(record=False)
    return config, reproduce(config, tmp_path_factory.mktemp("reproduce"), figures=True, progress=False)


@pytest.fixture(scope="module")
def eye_contact(experiment):
    return heatmaps.eye_contact_theta(experiment[0])


def _container(ax, label):
    found = [c for c in ax.containers if c.get_label() == label]
    assert len(found) == 1, f"expected one container labelled {label!r}, got {[c.get_label() for c in ax.containers]}"
    return found[0]


def _heights(container):
    return np.array([bar.get_height() for bar in container])


def test_write_figures_writes_every_figure_as_png_atomically(experiment):
    _, exp = experiment
    assert set(exp.figures) == set(figures.FIGURES)
    assert {"rewards", "expanded", "time", "heatmaps", "social_rule"} <= set(figures.FIGURES)
    folder = exp.out_dir / "figures"
    for name, path in exp.figures.items():
        assert path == folder / f"{name}.png"
        data = path.read_bytes()
        assert data[:8] == PNG_MAGIC, f"{name}.png is not a PNG"
        pixels = plt_image.imread(path)[..., :3]
        assert min(pixels.shape[:2]) >= 300, f"{name}.png is {pixels.shape[:2]} px"
        ink = np.any(pixels < 0.9, axis=2)  # anything darker than the white background
        assert 0.01 < ink.mean() < 0.9, f"{name}.png is blank or solid ({ink.mean():.3f} of it drawn)"
        assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 50, f"{name}.png has almost no colours"
    assert sorted(p.name for p in folder.iterdir()) == sorted(f"{n}.png" for n in figures.FIGURES)  # no temp files
    if "matplotlib.pyplot" in sys.modules:
        assert sys.modules["matplotlib.pyplot"].get_fignums() == []  # no pyplot state left behind


def test_rewards_lines_are_the_trial_means(experiment):
    config, exp = experiment
    trials = exp.tables["trials"]
    _, axes = figures.figure_rewards(trials)
    ax = axes["rewards"]
    means = trials.groupby(["algorithm", "iteration"])["mean_reward"].mean()
    lines = {line.get_label(): line for line in ax.lines}
    assert set(lines) == {"π-STAM", "Baseline"}
    for algorithm in ("pistam", "baseline"):
        line = lines[figures.ALGORITHM_LABELS[algorithm]]
        np.testing.assert_array_equal(line.get_xdata(), np.arange(config.iterations + 1))
        np.testing.assert_array_equal(line.get_ydata(), means.loc[algorithm].to_numpy())
        assert line.get_color() == figures.ALGORITHM_COLOURS[algorithm]
    assert ax.get_ylim() == (0.0, 1.0)


def test_an_iteration_searched_with_every_action_legal_gets_a_bar_of_its_own():
    rows = [  # π-STAM's iteration 1 of epsilon_schedule "all-first" (ε_1 = 1), then Eq. 2 with ε
        ("pistam", 1, 0, 0, 270), ("pistam", 1, 0, 0, 250), ("pistam", 2, 58, 29, 0),
        ("baseline", 1, 0, 0, 270), ("baseline", 1, 0, 0, 250), ("baseline", 2, 0, 0, 241),
    ]  # fmt: skip
    columns = ["algorithm", "iteration", "expanded_affordance", "expanded_random", "expanded_all"]
    searches = pd.DataFrame(rows, columns=columns)
    searches["t"] = np.arange(len(rows))
    searches["expanded"] = searches[columns[2:]].sum(axis=1)
    _, axes = figures.figure_expanded(searches)
    by_reason = axes["by_reason"]
    assert _heights(_container(by_reason, "all legal (ε = 1)")).tolist() == [260.0, 0.0]
    assert _heights(_container(by_reason, "by affordance (Eq. 2)")).tolist() == [0.0, 58.0]
    assert [bar.get_y() for bar in _container(by_reason, "all legal (ε = 1)")] == [0.0, 87.0]  # stacked on top
    assert by_reason.get_ylim()[1] >= 260.0


def test_expanded_bars_are_the_mean_per_search(experiment):
    config, exp = experiment
    searches = exp.tables["searches"]
    _, axes = figures.figure_expanded(searches)
    assert set(axes) == {"by_reason", "total"}
    means = searches.groupby(["algorithm", "iteration"]).mean(numeric_only=True)
    pistam = means.loc["pistam"]
    by_reason = axes["by_reason"]
    # The figure averages the searches in its own order: equal up to rounding.
    np.testing.assert_allclose(
        _heights(_container(by_reason, "by affordance (Eq. 2)")), pistam["expanded_affordance"].to_numpy(), rtol=1e-12
    )
    np.testing.assert_allclose(
        _heights(_container(by_reason, "random (ε)")), pistam["expanded_random"].to_numpy(), rtol=1e-12
    )
    # θ_0 of the default's demonstrations prunes from iteration 1 on: no search had every action legal, no such bar
    assert (pistam["expanded_all"] == 0).all()
    assert not [c for c in by_reason.containers if c.get_label() == "all legal (ε = 1)"]
    for algorithm in ("pistam", "baseline"):
        bars = _container(axes["total"], figures.ALGORITHM_LABELS[algorithm])
        assert len(bars) == config.iterations
        np.testing.assert_array_equal(_heights(bars), means.loc[algorithm, "expanded"].to_numpy())
    totals = figures.expanded_statistics(searches, per="iteration")
    np.testing.assert_array_equal(
        totals.loc["baseline", "expanded"],
        exp.tables["iterations"].query("algorithm == 'baseline' and iteration > 0")["expanded"],
    )


def test_time_bars_are_iteration_seconds(experiment):
    config, exp = experiment
    iterations = exp.tables["iterations"]
    _, axes = figures.figure_time(iterations)
    for algorithm in ("pistam", "baseline"):
        rows = iterations[(iterations["algorithm"] == algorithm) & (iterations["iteration"] > 0)]
        bars = _container(axes["time"], figures.ALGORITHM_LABELS[algorithm])
        assert len(bars) == config.iterations
        np.testing.assert_array_equal(_heights(bars), rows["iteration_seconds"].to_numpy())


def test_heatmaps_show_the_grid_of_each_action(experiment):
    _, exp = experiment
    theta = exp.runs["pistam"].theta
    maps = affordance_heatmaps(theta)
    _, axes = figures.figure_heatmaps(maps)
    assert list(axes) == ["B-F", "H-R", "H-U"]
    for name, ax in axes.items():
        assert f"({name})" in ax.get_title()
        (image,) = ax.images
        shown = np.asarray(image.get_array())
        heatmap = maps[ACTION_NAMES.index(name)]
        assert shown.shape == (len(heatmap.y), len(heatmap.x)) == (16, 17)
        np.testing.assert_array_equal(shown, heatmaps.log_window(heatmap, figures.HEATMAP_DYNAMIC_RANGE).relative)
        if theta.active[ACTION_NAMES.index(name)]:
            assert shown.max() == 0.0 and shown.min() >= -figures.HEATMAP_DYNAMIC_RANGE
            lv = heatmap.log_values  # log f − max log f, clipped at the dynamic range
            expected = np.clip(lv - lv.max(), -figures.HEATMAP_DYNAMIC_RANGE, 0.0)
            np.testing.assert_array_equal(shown, expected)
        else:  # an action no search chose (θ on the searched pairs): nothing to show
            assert np.isnan(shown).all()
    assert theta.active[ACTION_NAMES.index("B-F")]
    assert axes["B-F"].get_title().startswith("Body forward")


def test_social_rule_has_one_green_bar_at_the_argmax(eye_contact):
    values = social_rule_log_affordances(eye_contact)
    _, axes = figures.figure_social_rule(values, eye_contact.action_names)
    green = to_rgba(figures.MAX_COLOUR)
    for key, attention in (("no_eye_contact", False), ("eye_contact", True)):
        ax = axes[key]
        (bars,) = ax.containers
        assert len(bars) == len(ACTION_NAMES) == 27
        is_green = [bar.get_facecolor() == green for bar in bars]
        assert sum(is_green) == 1
        best = int(np.argmax(values[attention]))
        assert is_green.index(True) == best
        tops = np.array([bar.get_y() + bar.get_height() for bar in bars])
        assert tops[best] == tops.max()  # the tallest (θ on the mirror images ties mirror actions at Δ's centre)
        assert ACTION_NAMES[best] in ax.get_title()
    assert [t.get_text() for t in axes["eye_contact"].get_xticklabels()] == list(ACTION_NAMES)


def test_eye_contact_prior_keeps_arm_and_hand_actions_below_head_and_null_without_attention(eye_contact):
    """Without eye contact the prior's D0 labels only head rotations and B-N, so one of them is the maximum."""
    values = social_rule_log_affordances(eye_contact)
    assert ACTION_NAMES[int(np.argmax(values[False]))] in ("H-L", "H-R", "H-U", "H-D", "B-N")


def test_relative_heatmaps_mark_exactly_the_affordance_legal_cells(experiment):
    _, exp = experiment
    theta = exp.runs["pistam"].theta
    maps = affordance_heatmaps(theta)
    _, axes = figures.figure_heatmaps(maps, relative=True)
    stack = np.stack([m.log_values for m in maps])
    for name, ax in axes.items():
        a = ACTION_NAMES.index(name)
        (image,) = ax.images
        shown = np.asarray(image.get_array())
        np.testing.assert_array_equal(shown, heatmaps.relative_log_maps(maps, figures.RELATIVE_DYNAMIC_RANGE)[a])
        legal = stack[a] > stack.max(axis=0) - np.log(2.0)  # Eq. 2 with ε = 0, cell by cell
        np.testing.assert_array_equal(shown > -np.log(2.0), legal)
    best = np.argmax(stack, axis=0)
    assert np.array_equal(heatmaps.relative_log_maps(maps)[int(best[0, 0]), 0, 0], 0.0)


def test_write_figures_draws_given_maps_without_fitting_anything(experiment, tmp_path, monkeypatch):
    config, exp = experiment
    maps = heatmaps.paper_maps(exp.runs["pistam"].theta, config)

    def refuse(*args, **kwargs):
        raise AssertionError("write_figures fitted a model although it was given the maps")

    monkeypatch.setattr(heatmaps, "fit_models", refuse)
    out_dir = Path(exp.figures["rewards"]).parent.parent
    statements = pd.read_parquet(out_dir / "heatmap_statements.parquet").to_dict("records")  # with the world's
    written = figures.write_figures(
        tmp_path, tables=exp.tables, runs={}, config=config, ladder=exp.ladder, maps=maps, statements=statements
    )
    for name in figures.FIGURES:  # the same pixels as the figures reproduce wrote from θ_N and config
        np.testing.assert_array_equal(plt_image.imread(written[name]), plt_image.imread(exp.figures[name]))
    with pytest.raises(ValueError, match="runs is empty"):
        figures.write_figures(tmp_path, tables=exp.tables, runs={}, config=config)


def test_the_statements_under_the_heat_maps_say_where_the_world_makes_them_true():
    from pistam.figures.maps import _statement_text

    row = dict(statement="head_right_left", action="H-R", cells=72, holds=20)
    assert _statement_text(row) == "head right left: 20/72 cells"
    row.update(world_cells=50, holds_where_world=18)
    assert _statement_text(row) == "head right left: 20/72 cells (18/50 where true of the world)"
