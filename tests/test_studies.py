"""The studies: every page of ``docs/studies/`` is what its data files give, every data file says what produced it,
every deviation of the default from the paper has a page, and every moved script still answers ``--help``."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ROOT / "studies"
sys.path.insert(0, str(STUDIES))

import pages  # noqa: E402  (studies/ holds scripts, not a package)
from _table import DATA, META_FIELDS, PAGES, TABLE_FIELDS, read_table  # noqa: E402
from transcribe import MOVED  # noqa: E402  (the scripts moved from benchmarks/)

DEVIATIONS = (
    "epsilon-schedule",
    "afforded-top",
    "rollin-expert",
    "rollins",
    "rollins-wide",
    "rollins-near",
    "theta-data",
    "theta-shrinkage",
    "mirror",
    "policy-data",
    "rollout",
    "present-reach",
    "epsilon-inactive",
    "policy-classifier",
    "search-budget",
    "physics",
)
METAS = pages.studies()


def test_every_page_is_what_its_data_files_give(tmp_path):
    written = pages.write(DATA, tmp_path)
    committed = sorted(p.name for p in PAGES.glob("*.md"))
    assert committed == sorted(p.name for p in written)
    for path in written:
        assert (PAGES / path.name).read_bytes() == path.read_bytes(), path.name


def test_a_changed_number_changes_its_page(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    for file in DATA.iterdir():
        (data / file.name).write_bytes(file.read_bytes())
    meta = next(m for m in METAS if m["study"] == "mirror")
    entry = next(t for t in meta["tables"] if t.get("layout") == "table" and t["transcribed"])
    csv = data / entry["file"]
    text = csv.read_text()
    assert "0.676 ± 0.051" in text
    csv.write_text(text.replace("0.676 ± 0.051", "0.777 ± 0.051"))
    page = pages.page(meta, data)
    assert "0.777 ± 0.051" in page
    assert page != (PAGES / "mirror.md").read_text()


@pytest.mark.parametrize("meta", METAS, ids=[m["study"] for m in METAS])
def test_every_data_file_says_what_produced_it(meta):
    assert set(META_FIELDS) <= set(meta)
    assert meta["kind"] in ("study", "deviation")
    assert re.fullmatch(r"[0-9a-f]{7,}", meta["code_version"])
    assert not re.search(r"\d+\.\d+|\d+/\d+|\d\s?%", meta["conclusion"]), "numbers belong in the tables"
    assert meta["tables"]
    for entry in meta["tables"]:
        assert set(TABLE_FIELDS) <= set(entry)
        frame = read_table(entry)
        assert len(frame) > 0
        assert "code_version" in frame.columns
        assert all(re.fullmatch(r"[0-9a-f]{7,}", v) for v in frame["code_version"])
        if entry["transcribed"]:
            assert set(frame["code_version"]) <= set(entry.get("code_versions") or [entry["code_version"]])


def test_transcribed_pages_say_they_were_not_rerun():
    for meta in METAS:
        text = (PAGES / f"{meta['study']}.md").read_text()
        for entry in meta["tables"]:
            assert pages.provenance(entry) in text
        assert ("not rerun on the current code" in text) == any(t["transcribed"] for t in meta["tables"])


def test_transcribed_cells_are_the_readme_s():
    """Every cell of a transcribed README table is a cell of that README's table text, verbatim."""
    source = next(t["source"] for m in METAS for t in m["tables"] if t.get("source", "").startswith("README"))
    commit = source.split()[-1]
    readme = subprocess.run(["git", "show", f"{commit}:README.md"], cwd=ROOT, capture_output=True, text=True)
    if readme.returncode:
        pytest.skip(f"README.md at {commit} is not in this clone")
    cells = {c.strip() for line in readme.stdout.splitlines() if line.strip().startswith("|") for c in line.split("|")}
    for meta in METAS:
        for entry in meta["tables"]:
            if entry["transcribed"] and entry.get("layout") == "table" and entry["source"].startswith("README"):
                frame = read_table(entry)
                for column in frame.columns[1:]:
                    assert set(frame[column]) <= cells | {""}, (meta["study"], entry["file"], column)


def test_every_deviation_and_study_has_a_page():
    names = {m["study"]: m["kind"] for m in METAS}
    assert {d: "deviation" for d in DEVIATIONS}.items() <= names.items()
    assert {s: "study" for s in MOVED}.items() <= names.items()
    index = (PAGES / "index.md").read_text()
    assert all(f"]({name}.md)" in index for name in names)


def test_the_data_files_stay_small():
    assert sum(p.stat().st_size for p in DATA.iterdir()) < 3_000_000


def test_every_moved_script_answers_help():
    """Each moved script parses its options (all at once: each start imports pistam)."""
    runs = {
        script: subprocess.Popen(
            [sys.executable, str(STUDIES / f"{script}.py"), "--help"],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for script in MOVED
    }
    for script, run in runs.items():
        out, err = run.communicate(timeout=300)
        assert run.returncode == 0, (script, err)
        assert out.startswith("usage: "), script
        assert not (ROOT / "benchmarks" / f"{script}.py").exists()


def test_code_version_counts_changed_code_but_not_the_studies_own_tables_and_pages(tmp_path, monkeypatch):
    import _table

    repo = tmp_path / "repo"
    for path in ("data/studies/s.csv", "docs/studies/s.md", "studies/s.py"):
        (repo / path).parent.mkdir(parents=True, exist_ok=True)
        (repo / path).write_text("first\n")
    git = ["git", "-c", "user.email=t@t", "-c", "user.name=t", "-C", str(repo)]
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    subprocess.run([*git, "add", "."], check=True)
    subprocess.run([*git, "commit", "-qm", "first"], check=True)
    monkeypatch.setattr(_table, "ROOT", repo)
    monkeypatch.setattr(_table, "DATA", repo / "data" / "studies")
    monkeypatch.setattr(_table, "PAGES", repo / "docs" / "studies")
    assert _table.code_version()[1] is False
    (repo / "data/studies/s.csv").write_text("a table saved\n")
    (repo / "docs/studies/s.md").write_text("its page\n")
    assert _table.code_version()[1] is False
    (repo / "studies/s.py").write_text("changed code\n")
    assert _table.code_version()[1] is True
