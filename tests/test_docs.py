"""The README and the documentation site: the README's length and links, the generated blocks (results of
``make reproduce``, the deviations from the paper) equal to what ``docs/gen_readme_report.py`` writes, the
paper-to-code map naming code that exists, and ``mkdocs build --strict`` passing."""

import dataclasses
import importlib
import importlib.util
import inspect
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pistam.cli import main
from pistam.config import Config
from pistam.experiments.reproduce import results_markdown

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
RUN = ROOT / "data" / "runs" / "reproduce"
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
CODE_REF = re.compile(r"`(pistam/[^`]+\.py)` `([A-Za-z_][\w.]*)`")


def _generator():
    spec = importlib.util.spec_from_file_location("gen_readme_report", ROOT / "docs" / "gen_readme_report.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


gen = _generator()


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("docs") / "quick"
    assert main(["reproduce", "--quick", "--no-record", "--no-figures", "--no-progress", "--out", str(out)]) == 0
    return out


def test_the_readme_is_at_most_250_lines():
    lines = README.read_text().splitlines()
    assert len(lines) <= 250, len(lines)


def test_every_relative_link_in_the_readme_points_to_an_existing_file():
    targets = [t for t in LINK.findall(README.read_text()) if not re.match(r"[a-z]+:", t) and not t.startswith("#")]
    assert len(targets) >= 10, targets  # the figure, the site's pages, the studies
    missing = [t for t in targets if not (ROOT / t.split("#")[0]).exists()]
    assert not missing, missing


def test_the_readme_keeps_the_two_commands():
    text = README.read_text()
    assert "make reproduce   # the main job" in text and "make test        # the test suite" in text
    makefile = (ROOT / "Makefile").read_text()
    assert re.search(r"^reproduce:", makefile, re.M) and re.search(r"^test:", makefile, re.M)
    assert "mkdocs build --strict" in makefile


def test_replace_block_changes_only_the_text_between_the_markers():
    text = "head\n<!-- x:start -->\nold\n<!-- x:end -->\ntail\n"
    new = gen.replace_block(text, "x", "new\nlines")
    assert new == "head\n<!-- x:start -->\nnew\nlines\n<!-- x:end -->\ntail\n"
    assert gen.block(new, "x") == "new\nlines"
    assert gen.replace_block(new, "x", "new\nlines") == new
    with pytest.raises(ValueError, match="one <!-- y:start -->"):
        gen.block(text, "y")
    with pytest.raises(ValueError, match="in that order"):
        gen.block("<!-- x:end --> <!-- x:start -->", "x")


def test_the_report_block_is_pistam_reports_tables_under_the_line_that_names_run_and_commit(quick_run):
    body = gen.report_block(quick_run, "abc1234", "data/runs/quick")
    head, tables = body.split("\n\n", 1)
    assert tables == results_markdown(quick_run)
    assert "`pistam report data/runs/quick`" in head and "at commit `abc1234`" in head
    assert "config hash `" in head and "status complete" in head
    assert gen.recorded_commit(body) == "abc1234"
    assert tables.startswith("| iteration | π-STAM reward (± std) |")
    assert "| 2 |" in tables and "| 3 |" not in tables  # Config.quick(): N = 2


def test_the_generator_writes_and_then_checks_the_files(quick_run, tmp_path, monkeypatch, capsys):
    readme, results = tmp_path / "README.md", tmp_path / "results.md"
    readme.write_text("intro\n<!-- report:start -->\n<!-- report:end -->\nrest\n")
    results.write_text("# results\n<!-- report:start -->\nstale\n<!-- report:end -->\n")
    monkeypatch.setattr(gen, "ROOT", tmp_path)
    monkeypatch.setattr(gen, "README", readme)
    monkeypatch.setattr(gen, "RESULTS", results)
    monkeypatch.setattr(gen, "DEVIATIONS", tmp_path / "absent.md")
    assert gen.main(["--run", str(quick_run), "--check"]) == 1
    assert "stale" in results.read_text()  # --check writes nothing
    assert gen.main(["--run", str(quick_run), "--commit", "abc1234"]) == 0
    want = gen.report_block(quick_run, "abc1234")
    assert gen.block(readme.read_text(), "report") == want == gen.block(results.read_text(), "report")
    assert readme.read_text().startswith("intro\n") and readme.read_text().endswith("\nrest\n")
    assert gen.main(["--run", str(quick_run), "--check"]) == 0  # the commit is read back from the block
    results.write_text(results.read_text().replace("| 1 |", "| one |"))
    assert gen.main(["--run", str(quick_run), "--check"]) == 1
    assert "out of date: results.md" in capsys.readouterr().out


@pytest.mark.skipif(not (RUN / "run.json").exists(), reason="no make reproduce run in data/runs/reproduce")
def test_the_results_blocks_are_what_the_generator_writes_from_the_reproduce_run():
    for path in (README, ROOT / "docs" / "results.md"):
        text = path.read_text()
        commit = gen.recorded_commit(gen.block(text, "report"))
        assert commit, f"{path.name}: the report block names no commit"
        assert gen.block(text, "report") == gen.report_block(RUN, commit, "data/runs/reproduce"), path.name


@pytest.mark.parametrize("name", list(gen.HELDOUT_BLOCKS))
def test_the_heldout_blocks_are_what_the_generator_writes_from_their_tables(name):
    folder, command = gen.HELDOUT_BLOCKS[name]
    if not (folder / "heldout.json").exists():
        pytest.skip(f"no held-out tables in {folder}")
    shown = ((README, False),) if name in gen.README_HELDOUT else ()
    for path, conditions in (*shown, (ROOT / "docs" / "results.md", True)):
        text = path.read_text()
        commit = gen.recorded_commit(gen.block(text, name))
        assert commit, f"{path.name}: the {name} block names no commit"
        expected = gen.heldout_block(folder, commit, conditions=conditions, command=command)
        assert gen.block(text, name) == expected, path.name
    assert "| pistam | all | realistic |" in gen.block((ROOT / "docs" / "results.md").read_text(), name)


def test_the_results_blocks_of_the_readme_and_the_site_are_the_same():
    blocks = [gen.block(p.read_text(), "report") for p in (README, ROOT / "docs" / "results.md")]
    assert blocks[0] == blocks[1]
    assert blocks[0].startswith("Generated by `pistam report data/runs/reproduce`"), blocks[0][:80]


def _table_fields(block: str) -> list[str]:
    return re.findall(r"^\| `(\w+)` \|", block, re.M)


def test_the_deviations_tables_list_every_field_where_paper_and_default_differ():
    paper, default = Config.paper(), Config()
    differ = [f.name for f in dataclasses.fields(Config) if getattr(paper, f.name) != getattr(default, f.name)]
    assert len(differ) >= 10, differ
    readme = gen.block(README.read_text(), "deviations")
    site = gen.block((ROOT / "docs" / "deviations.md").read_text(), "deviations")
    assert _table_fields(readme) == differ == _table_fields(site)
    assert readme == gen.deviations_block("")
    assert site == gen.deviations_block("docs")
    assert "](docs/studies/" in readme and "](studies/" in site and "](docs/" not in site


def test_every_function_the_paper_map_names_exists():
    refs = sorted(set(CODE_REF.findall((ROOT / "docs" / "paper.md").read_text())))
    assert len(refs) >= 40, len(refs)
    missing = []
    for path, name in refs:
        assert (ROOT / path).exists(), path
        found = importlib.import_module(path[: -len(".py")].replace("/", "."))
        for part in name.split("."):
            found = getattr(found, part, None)
        defined = getattr(found, "__module__", None) if inspect.isfunction(found) or inspect.isclass(found) else None
        if found is None or defined not in (None, path[: -len(".py")].replace("/", ".")):
            missing.append(f"{path} {name}" + (f" (defined in {defined})" if found is not None else ""))
    assert not missing, missing  # each names the file that defines it, not one that re-exports it


def test_the_paper_map_covers_every_equation_every_line_of_algorithm_1_and_the_figures():
    text = (ROOT / "docs" / "paper.md").read_text()
    for item in ("Eq. 1", "Eq. 2", "Eq. 3", "Def. 1", "φ", "Fig. rewards", "Fig. visited states", "Fig. time",
                 "Fig. heat-maps", "Fig. social rule", "Fig. UCT"):  # fmt: skip
        assert item in text, item
    algorithm = text.split("## Algorithm 1")[1].split("## ")[0]
    for line in ("Train classifier π_0", "θ(j)_0", "D ← D_0", "for i = 1 to N", "s_0 ← random state from Δ",
                 "executing π̃_{i−1}", "D_new ← UCT", "D ← D ∪ D_new", "Train classifier π_i", "θ(j)_i",
                 "return π_N"):  # fmt: skip
        assert line in algorithm, line


@pytest.mark.skipif(shutil.which("mkdocs", path=str(Path(sys.executable).parent)) is None, reason="mkdocs missing")
def test_the_site_builds_with_warnings_as_errors(tmp_path):
    site = tmp_path / "site"
    done = subprocess.run(
        [str(Path(sys.executable).parent / "mkdocs"), "build", "--strict", "--site-dir", str(site)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={"PATH": "/usr/bin:/bin", "NO_MKDOCS_2_WARNING": "1", "HOME": str(tmp_path)},
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    for page in ("index.html", "paper.html", "results.html", "deviations.html", "studies/index.html"):
        assert (site / page).exists(), page
    notebook = (site / "notebooks" / "01_handover_world.html").read_text()
    assert "The handover world" in notebook and "scripted_action" in notebook  # rendered from the .py source
    assert not (site / "gen_readme_report.py").exists()


def _nav_pages(entries) -> list[str]:
    pages = []
    for entry in entries:
        value = next(iter(entry.values())) if isinstance(entry, dict) else entry
        pages += _nav_pages(value) if isinstance(value, list) else [value]
    return pages


def test_every_page_of_the_site_is_in_the_nav_or_linked_from_the_studies_index():
    import yaml

    nav = _nav_pages(yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"])
    docs = ROOT / "docs"
    assert all((docs / page).exists() for page in nav), [p for p in nav if not (docs / p).exists()]
    studies = docs / "studies" / "index.md"
    linked = {f"studies/{t.split('#')[0]}" for t in LINK.findall(studies.read_text())} if studies.exists() else set()
    pages = {p.relative_to(docs).as_posix() for p in docs.rglob("*.md") if "notebooks" not in p.parts}
    assert pages - set(nav) - linked == set()
    notebooks = {f"notebooks/{p.name}" for p in (ROOT / "notebooks").glob("*.py")}
    assert notebooks <= set(nav), notebooks - set(nav)
