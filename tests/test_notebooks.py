"""The notebooks: paired with their py:percent scripts, thin (no algorithm), they run top to bottom, and each shows
what its text says: the values a notebook leaves behind are read back from its kernel (``CLAIMS``) and checked."""

import ast
import json
import math
import os
import shutil
from pathlib import Path

import jupytext
import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
SCRIPTS = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))
REFERENCE = ROOT / "data" / "reference"
"""Committed models the notebooks load (``theta_3.npz``, the default run's θ_3), linked into the scratch tree."""
MARK = "NOTEBOOK CLAIMS "
CLAIMS = {
    "01_handover_world": "{'success': bool(trial.success), 'steps': int(trial.steps_taken)}",
    "02_affordances": (
        "{'cells': afforded['cells'].to_dict(), 'distance': afforded['mean distance (m)'].to_dict(),"
        " 'n_samples': theta_3.n_samples.tolist()}"
    ),
    "03_uct_search": (
        "{'first': [first_pistam.expanded, first_baseline.expanded],"
        " 'expanded': expanded, 'by_reason': pistam.expanded, 'epsilon': epsilon_at(config, ITERATION),"
        " 'n_samples': theta_3.n_samples.tolist()}"
    ),
    "04_aggregation": "{'conflicts': int((near & (labels[:, None] != labels)).sum() // 2), 'log': log}",
    "05_pistam_loop": "{'iterations': iterations.to_dict('records'), 'rollin_expert': config.rollin_expert}",
    "06_paper_figures": "{'trials': len(tables['trials']), 'maps': len(maps.heatmaps)}",
    "07_eye_contact": "{'outside': outside, 'top': config.afforded_top}",
}
"""Per notebook, an expression of the names it leaves in its kernel: run in a cell appended to a copy of the
notebook, its value comes back as JSON on a line that starts with ``MARK``."""
_EXECUTED: dict[str, tuple[list, dict]] = {}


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


def _execute(script: Path, tmp_path: Path, monkeypatch) -> tuple[list, dict]:
    """Run a copy of ``script``'s notebook in fast mode inside a scratch tree shaped like the repo (outputs land
    in ``tmp_path``), with ``CLAIMS[stem]`` appended; returns (error outputs, the claims' values)."""
    work = tmp_path / "notebooks"
    work.mkdir()
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "reference").symlink_to(REFERENCE, target_is_directory=True)
    notebook = shutil.copy(script.with_suffix(".ipynb"), work)
    monkeypatch.setenv("PISTAM_FAST", "1")
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))
    monkeypatch.setenv("RERUN_NOTEBOOK_ASSET", "inline")
    nb = nbformat.read(notebook, as_version=4)
    claim = f"import json as _json\nprint({MARK!r} + _json.dumps({CLAIMS[script.stem]}, default=str))"
    nb.cells.append(nbformat.v4.new_code_cell(claim))
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(work)}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    lines = [
        line[len(MARK) :]
        for o in nb.cells[-1].get("outputs", [])
        if o.output_type == "stream"
        for line in o.text.splitlines()
        if line.startswith(MARK)
    ]
    return errors, (json.loads(lines[0]) if lines else {})


@pytest.fixture
def executed(request, tmp_path, monkeypatch):
    """The notebook ``request.param`` (a script path) executed once per session: (errors, claims)."""
    script = request.param
    if script.stem not in _EXECUTED:
        _EXECUTED[script.stem] = (*_execute(script, tmp_path, monkeypatch), tmp_path)
    return _EXECUTED[script.stem]


def _script(stem: str) -> Path:
    return NOTEBOOKS / f"{stem}.py"


@pytest.mark.parametrize("executed", SCRIPTS, ids=lambda p: p.stem, indirect=True)
def test_notebook_runs_top_to_bottom_in_fast_mode(executed):
    errors, claims, _ = executed
    assert errors == []
    assert claims, "the notebook's claims cell printed nothing"


@pytest.mark.parametrize("executed", [s for s in SCRIPTS if s.stem not in ("04_aggregation", "06_paper_figures")],
                         ids=lambda p: p.stem, indirect=True)  # fmt: skip
def test_notebook_writes_a_recording(executed):
    tmp_path = executed[2]
    written = list((tmp_path / "recordings").rglob("*.rrd")) if (tmp_path / "recordings").exists() else []
    assert written, "the notebook wrote no recording"


def test_every_notebook_has_a_claim():
    assert sorted(CLAIMS) == [s.stem for s in SCRIPTS]


@pytest.mark.parametrize("executed", [_script("01_handover_world")], ids=lambda p: p.stem, indirect=True)
def test_01_the_scripted_handover_completes(executed):
    claims = executed[1]
    assert claims["success"] is True
    assert 0 < claims["steps"] < 100


@pytest.mark.parametrize("executed", [_script("02_affordances")], ids=lambda p: p.stem, indirect=True)
def test_02_theta_3_affords_body_forward_away_from_the_ball_and_head_up_near_it(executed):
    from pistam.models.sta import Theta

    claims = executed[1]
    assert claims["n_samples"] == Theta.load(REFERENCE / "theta_3.npz").n_samples.tolist()  # the committed θ_3
    cells, distance = claims["cells"], claims["distance"]
    assert cells["θ_3"]["B-F"] >= 10 and cells["θ_3"]["H-U"] >= 10  # what the text says θ_3 has learnt
    assert distance["θ_3"]["B-F"] > distance["θ_3"]["H-U"] + 0.05
    # θ0, fitted on the default's demonstrations (not on random labels), affords head-up already: once near the
    # ball the example centres its head on it (pistam.env.scripted.reach_action)
    assert cells["θ0"]["H-U"] > 0 and not math.isnan(distance["θ0"]["H-U"])


@pytest.mark.parametrize("executed", [_script("02_affordances")], ids=lambda p: p.stem, indirect=True)
def test_02_the_recording_holds_both_thetas_and_a_posed_scene(executed):
    from pistam.recording.files import read_entities

    entities = read_entities(executed[2] / "recordings" / "notebooks" / "02_affordances.rrd")

    def rows(entity: str, column: str) -> dict[str, list]:
        out: dict[str, list] = {}
        for batch in entities[entity]:
            if column in batch.schema.names:
                for name in batch.schema.names:
                    out.setdefault(name, []).extend(batch.column(name).to_pylist())
        return out

    assert rows("/heatmaps/B-F", "log_f")["iteration"] == [0, 3]  # θ0's maps and θ_3's, side by side
    base = rows("/world/bodies/base", "Transform3D:translation")
    ball = rows("/world/bodies/ball", "Transform3D:translation")
    assert base["iteration"] == [0, 3]
    (bx, by, _), (cx, cy, cz) = base["Transform3D:translation"][0][0], ball["Transform3D:translation"][0][0]
    assert 0.4 < cx - bx < 0.7 and abs(by - cy) < 0.1 and cz > 0.4  # the robot at Δ in front of the held ball


@pytest.mark.parametrize("executed", [_script("03_uct_search")], ids=lambda p: p.stem, indirect=True)
def test_03_pistam_expands_fewer_states_than_the_baseline_at_the_same_state(executed):
    from pistam.models.sta import Theta

    claims = executed[1]
    first_pistam, first_baseline = claims["first"]
    # θ0 of the default's demonstrations prunes at iteration 1 already (ε_1 = ε; with a random D0 it would be the
    # baseline's search, ε_1 = 1: tests/test_loop.py)
    assert first_pistam["all"] == 0 and first_pistam["affordance"] > 0 and first_baseline["affordance"] == 0
    assert sum(first_pistam.values()) < first_baseline["all"]
    assert 0 < claims["epsilon"] < 1
    assert claims["n_samples"] == Theta.load(REFERENCE / "theta_3.npz").n_samples.tolist()  # the committed θ_3
    assert claims["by_reason"]["all"] == 0 and claims["by_reason"]["affordance"] > 0
    assert 0 < claims["expanded"]["pistam"] < claims["expanded"]["baseline"]


@pytest.mark.parametrize("executed", [_script("04_aggregation")], ids=lambda p: p.stem, indirect=True)
def test_04_no_two_states_within_rho_carry_different_labels(executed):
    claims = executed[1]
    assert claims["conflicts"] == 0
    assert all(row["D_new"] > 0 for row in claims["log"])
    assert sum(row["removed from D"] for row in claims["log"]) > 0  # consecutive searches overlap: rows replaced


@pytest.mark.parametrize("executed", [_script("05_pistam_loop")], ids=lambda p: p.stem, indirect=True)
def test_05_pistam_prunes_from_the_first_iteration_on(executed):
    claims = executed[1]
    rows = {(r["algorithm"], r["iteration"]): r for r in claims["iterations"]}
    for i in (1, 2):  # θ_0 of the default's demonstrations: ε_1 = ε
        assert rows["pistam", i]["expanded_all"] == 0 and rows["pistam", i]["expanded_affordance"] > 0
        assert rows["pistam", i]["expanded"] < rows["baseline", i]["expanded"]
    assert claims["rollin_expert"] > 0  # the text's roll-in: the search's a*_1 with probability β


@pytest.mark.parametrize("executed", [_script("06_paper_figures")], ids=lambda p: p.stem, indirect=True)
def test_06_figures_come_from_a_run(executed):
    claims = executed[1]
    assert claims["trials"] > 0 and claims["maps"] == 27


@pytest.mark.parametrize("executed", [_script("07_eye_contact")], ids=lambda p: p.stem, indirect=True)
def test_07_without_eye_contact_fewer_arm_and_hand_actions_are_legal(executed):
    outside, top = executed[1]["outside"], executed[1]["top"]
    assert outside["top 0, no eye contact"] == 0 and outside["top 0, eye contact"] > 0  # Eq. 2 alone
    assert top > 0 and outside[f"top {top}, no eye contact"] < outside[f"top {top}, eye contact"]


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_notebooks_are_committed_without_outputs(script):
    # an executed notebook carries the inline viewer's ~23 MB of assets, and its viewers are empty until re-run
    nb = nbformat.read(script.with_suffix(".ipynb"), as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert [c.get("outputs") for c in code if c.get("outputs")] == []
    assert [c.get("execution_count") for c in code if c.get("execution_count") is not None] == []
