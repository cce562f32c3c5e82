"""The presets (``Config.paper()``, ``Config.preset``), ``deviations()``, the field docstrings that state the
paper's values, ``pistam reproduce --preset``, and the plain-text help."""

from __future__ import annotations

import ast
import contextlib
import dataclasses
import io
import itertools
import json
import re
from pathlib import Path

import pytest

from pistam import cli, commands
from pistam.config import PRESETS, QUICK, Config, deviations
from pistam.presets import SETTINGS, SILENT, paper_text, study_page

ROOT = Path(__file__).resolve().parents[1]
SLUGS = {
    "epsilon-schedule", "afforded-top", "rollin-expert", "rollins", "rollins-wide", "rollins-near", "theta-data",
    "theta-shrinkage", "mirror", "policy-data", "rollout", "present-reach", "epsilon-inactive", "policy-classifier",
    "search-budget", "physics", "reality_gap_training", "latency-compensation", "sensor-filter", "unseen_seeds",
}  # fmt: skip
"""The study pages' names (``docs/studies/<slug>.md``)."""


def _field_docstrings() -> dict[str, str]:
    """Each ``Config`` field's docstring, read from pistam/config.py."""
    tree = ast.parse((ROOT / "pistam" / "config.py").read_text())
    body = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Config").body
    docs = {}
    for node, after in itertools.pairwise(body):
        if isinstance(node, ast.AnnAssign) and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant):
            docs[node.target.id] = after.value.value
    return docs


def test_the_table_holds_every_field_in_order():
    assert list(SETTINGS) == [f.name for f in dataclasses.fields(Config)]
    assert {s.study for s in SETTINGS.values()} - {""} <= SLUGS


def test_paper_differs_from_the_default_exactly_where_deviations_says():
    paper, default = Config.paper(), Config()
    changed = [f.name for f in dataclasses.fields(Config) if getattr(paper, f.name) != getattr(default, f.name)]
    rows = deviations()
    assert [row.field for row in rows] == changed
    assert len(rows) >= 10
    for row in rows:
        assert (row.paper, row.default) == (getattr(paper, row.field), getattr(default, row.field))
        assert row.reason and len(row.reason.split()) <= 12, row.field
        assert row.study == study_page(SETTINGS[row.field].study) and row.study, row.field
    silent = [name for name, s in SETTINGS.items() if s.paper is SILENT]
    assert all(getattr(paper, name) == getattr(default, name) for name in silent)
    assert Config.default() == default == Config.preset("default")


def test_paper_values_are_the_papers():
    """Sec. V and Algorithm 1: N = 3, H = 4, ε = 0.3 in every iteration, Eq. 2 alone, Eq. 3 on all of D, one
    roll-in of π_{i-1}, random rollouts and Eq. 1 for the final choice."""
    paper = Config.paper()
    assert (paper.iterations, paper.horizon, paper.epsilon, paper.trials) == (3, 4, 0.3, 10)
    assert (paper.epsilon_schedule, paper.afforded_top, paper.epsilon_inactive) == ("constant", 0, None)
    assert (paper.theta_data, paper.theta_shrinkage, paper.mirror, paper.policy_data) == ("all", 0.0, "none", "all")
    assert (paper.rollins, paper.rollin_expert, paper.rollin_lateral, paper.rollins_near) == (1, 0.0, None, 0)
    assert (paper.rollout, paper.backup, paper.value, paper.final_exploration) == ("random", "final", "average", None)
    assert (paper.policy, paper.theta_encoding, paper.prior, paper.class_weight) == ("gmm-raw", "raw", "random", "none")
    assert paper.present_reach == 0.0


def test_each_docstring_states_the_tables_paper_value_and_study_page_without_measurements():
    docs = _field_docstrings()
    assert set(docs) == set(SETTINGS)
    for name, setting in SETTINGS.items():
        doc = " ".join(docs[name].split())
        assert f"Paper: {paper_text(setting.paper)}" in doc, name
        if setting.study:
            assert f"Study: {study_page(setting.study)}." in doc, name
        else:
            assert "Study:" not in doc, name
        assert not re.search(r"\d ± \d|handovers|\d+/10|seeds? \d", doc), name
    config_doc = Config.__doc__ or ""
    assert "ε_1 = 1" in config_doc and "(N = 3, H = 4, ε = 0.3, 10 trials); the others" not in config_doc


def test_preset_quick_shrinks_the_picked_preset_and_overrides_win():
    assert Config.preset("default", quick=True) == Config.quick()
    quick_paper = Config.preset("paper", quick=True)
    for name in SETTINGS:
        expected = QUICK[name] if name in QUICK else getattr(Config.paper(), name)
        assert getattr(quick_paper, name) == expected, name
    assert Config.preset("paper", quick=True, mirror="both").mirror == "both"
    with pytest.raises(ValueError, match=r"preset must be one of \('default', 'paper'\), got 'fast'"):
        Config.preset("fast")
    assert PRESETS == ("default", "paper")


def test_cli_preset_then_quick_then_flags():
    parse = cli.build_parser().parse_args
    assert commands.config_from_args(parse(["reproduce"])) == Config()
    assert commands.config_from_args(parse(["reproduce", "--preset", "paper"])) == Config.paper()
    args = parse(["reproduce", "--preset", "paper", "--quick", "--mirror", "both", "--seed", "3"])
    assert commands.config_from_args(args) == Config.preset("paper", quick=True, mirror="both", seed=3)
    assert commands.run_paths(args, "reproduce")[0] == Path("data/runs/reproduce-paper-quick")
    assert commands.run_paths(parse(["reproduce", "--quick"]), "reproduce")[0] == Path("data/runs/reproduce-quick")
    train = parse(["train", "--preset", "paper", "--algorithm", "baseline"])
    assert commands.config_from_args(train) == Config.paper().replace(algorithms=("baseline",))
    with pytest.raises(ValueError, match="--config and --preset both name the base config"):
        commands.config_from_args(parse(["reproduce", "--preset", "paper", "--config", "x.json"]))


def test_reproduce_preset_paper_quick_runs_and_writes_its_config(tmp_path):
    out = tmp_path / "run"
    argv = ["reproduce", "--preset", "paper", "--quick", "--out", str(out), "--no-record", "--no-figures"]
    argv += ["--no-ladder", "--no-progress", "--workers", "1"]
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        assert cli.main(argv) == 0
    written = Config.from_json((out / "config.json").read_text())
    assert written == Config.preset("paper", quick=True, record=False)
    assert json.loads((out / "config.json").read_text())["epsilon_schedule"] == "constant"
    assert "pistam" in printed.getvalue() and (out / "iterations.parquet").is_file()


def test_readme_deviations_table_lists_exactly_the_deviations():
    readme = (ROOT / "README.md").read_text()
    start, end = "<!-- deviations:start -->", "<!-- deviations:end -->"
    if start not in readme or end not in readme:
        pytest.skip("README.md has no deviations table yet (markers <!-- deviations:start/end --> missing)")
    table = readme.split(start, 1)[1].split(end, 1)[0]
    fields = re.findall(r"^\|\s*`([a-z_]+)`", table, flags=re.MULTILINE)
    assert sorted(fields) == sorted(row.field for row in deviations())
    assert len(fields) == len(set(fields)), "a field is listed twice"


def _helps() -> dict[str, str]:
    """``pistam --help`` and every subcommand's ``--help``, as printed."""
    parser = cli.build_parser()
    helps = {"pistam": parser.format_help()}
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    helps.update({name: p.format_help() for name, p in sub.choices.items()})
    return helps


def test_help_is_plain_text():
    helps = _helps()
    assert {"pistam", "reproduce", "train", "evaluate", "sweep", "report", "screenshot", "demo"} <= set(helps)
    for name, text in helps.items():
        assert "``" not in text, name
    assert "--preset {default,paper}" in helps["reproduce"] and "--preset {default,paper}" in helps["sweep"]
    with contextlib.redirect_stdout(io.StringIO()) as printed, pytest.raises(SystemExit):
        cli.main(["--help"])
    assert "``" not in printed.getvalue() and "reproduce" in printed.getvalue()


def test_each_concept_has_one_definition():
    from pistam import config_checks as config
    from pistam.algorithm import loop, searches
    from pistam.models import policy, sta
    from pistam.uct import search as uct

    assert searches.ALGORITHMS is config.ALGORITHMS and loop.ALGORITHMS is config.ALGORITHMS
    assert uct.BACKUPS is config.BACKUPS and uct.VALUES is config.VALUES
    assert sta.ENCODINGS is config.ENCODINGS and policy.ENCODINGS is config.ENCODINGS
    assert policy.CLASS_WEIGHTS is config.CLASS_WEIGHTS == ("none", "balanced")
    assert config.ENCODINGS == ("raw", "handover") and config.GMM_ENCODINGS == {"gmm": "handover", "gmm-raw": "raw"}
