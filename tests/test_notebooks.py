"""The notebooks: paired with their py:percent scripts, thin (no algorithm), and they run top to bottom."""

import ast
import os
import shutil
from pathlib import Path

import jupytext
import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
SCRIPTS = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))


def test_there_are_seven_notebooks_each_paired():
    assert len(SCRIPTS) == 7
    for script in SCRIPTS:
        assert script.with_suffix(".ipynb").exists(), f"{script.name} has no paired .ipynb"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_paired_files_are_in_sync(script):
    from_py = jupytext.read(script)
    from_ipynb = jupytext.read(script.with_suffix(".ipynb"))
    assert [(c.cell_type, c.source.strip()) for c in from_py.cells] == [
        (c.cell_type, c.source.strip()) for c in from_ipynb.cells
    ], f"{script.name} and its .ipynb differ: run `jupytext --sync {script}`"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_notebooks_define_no_functions_or_classes(script):
    tree = ast.parse(script.read_text())
    defined = [n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef)]
    assert defined == [], f"{script.name} defines {defined}; algorithms and helpers belong in pistam/"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_notebooks_start_with_a_parameters_cell(script):
    cells = [c for c in jupytext.read(script).cells if c.cell_type == "code"]
    assert "parameters" in cells[0].metadata.get("tags", [])
    assert "PISTAM_FAST" in cells[0].source


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_notebook_runs_top_to_bottom_in_fast_mode(script, tmp_path, monkeypatch):
    # Run a copy inside a scratch tree shaped like the repo, so outputs land in tmp_path.
    work = tmp_path / "notebooks"
    work.mkdir()
    notebook = shutil.copy(script.with_suffix(".ipynb"), work)
    monkeypatch.setenv("PISTAM_FAST", "1")
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))
    monkeypatch.setenv("RERUN_NOTEBOOK_ASSET", "inline")
    nb = nbformat.read(notebook, as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(work)}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert errors == []
    written = list((tmp_path / "recordings").rglob("*.rrd")) if (tmp_path / "recordings").exists() else []
    if script.stem not in ("04_aggregation", "06_paper_figures"):
        assert written, f"{script.name} wrote no recording"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_notebooks_are_committed_without_outputs(script):
    # an executed notebook carries the inline viewer's ~23 MB of assets, and its viewers are empty until re-run
    nb = nbformat.read(script.with_suffix(".ipynb"), as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert [c.get("outputs") for c in code if c.get("outputs")] == []
    assert [c.get("execution_count") for c in code if c.get("execution_count") is not None] == []
