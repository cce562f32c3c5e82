"""The run folder's overwrite: it removes what a run (and its evaluation) wrote, and only that."""

from __future__ import annotations

import json

import pytest

from pistam.config import Config
from pistam.experiments.runfolder import MANIFEST, OWNED, config_hash, open_run


@pytest.fixture
def held(tmp_path):
    """A folder holding an earlier run of another config, its reality-gap table, and a file of the user's."""
    out = tmp_path / "run"
    open_run(out, Config.quick(seed=1))
    (out / "pistam").mkdir()
    (out / "pistam" / "iteration_00").mkdir()
    for name in ("trials.parquet", "reality_gap.parquet", "reality_gap.png", "ladder.parquet"):
        (out / name).write_bytes(b"earlier run")
    (out / "notes.txt").write_text("mine")
    return out


def test_overwrite_removes_every_table_of_the_earlier_run_and_keeps_the_rest(held):
    config = Config.quick(seed=2)
    open_run(held, config, overwrite=True)
    left = sorted(p.name for p in held.iterdir())
    assert left == sorted(["notes.txt", MANIFEST])
    assert (held / "notes.txt").read_text() == "mine"
    assert json.loads((held / MANIFEST).read_text())["config_hash"] == config_hash(config)


def test_the_reality_gap_suites_default_outputs_are_owned_by_the_run():
    assert {"reality_gap.parquet", "reality_gap.png", "ladder.parquet", MANIFEST} <= set(OWNED)


def test_without_overwrite_a_folder_of_another_run_is_refused_and_untouched(held):
    before = {p.name: p.read_bytes() for p in held.iterdir() if p.is_file()}
    with pytest.raises(ValueError, match="--overwrite"):
        open_run(held, Config.quick(seed=2))
    assert {p.name: p.read_bytes() for p in held.iterdir() if p.is_file()} == before
