"""The tables of the studies: each study's numbers in ``data/studies/<study>[.<table>].csv`` and what made them in
``data/studies/<study>.json``.

A study's metadata names its question, its conclusion in words and its tables; each table carries the command,
code version (``git rev-parse --short HEAD`` and whether the tree was dirty), seeds and date that produced it, and
whether its numbers were transcribed from notes written at an earlier commit rather than measured by this code.
``studies/pages.py`` writes the pages of ``docs/studies/`` from these files alone.
"""

from __future__ import annotations

import datetime
import json
import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "studies"
PAGES = ROOT / "docs" / "studies"
STUDIED = {"theta_shrinkage": 10.0, "prior": "random", "policy_prior": False, "rollin_world": "nominal",
           "sensor_filter": "none"}  # fmt: skip
"""Defaults the development studies were measured with that have changed since (κ is 2 by default, D0 the
scripted demonstrations, π keeps D0's pairs, the roll-ins run in randomised worlds, and the reality-gap suite
filters the sensors)."""
GMM_POLICY = {"policy": "gmm", "mirror": "both", **STUDIED}
"""The GMM π, θ and π both on the mirror images, κ = 10: the base the development studies' variants change (the
default π is gradient boosting, θ alone on the mirror images), so that each variant trains what its table was
measured with."""
BOOSTING_POLICY = {"policy": "hist_gradient_boosting", "mirror": "theta", **STUDIED}
"""The gradient-boosting π, θ alone on the mirror images (π on D alone), κ = 10: the classifier variants of those
studies."""
KAPPA_2_POLICY = {**BOOSTING_POLICY, "theta_shrinkage": 2.0}
"""``Config()``'s π and κ with the random D0 of ``STUDIED``: the base of the later variants."""
META_FIELDS = ("study", "kind", "title", "question", "command", "code_version", "dirty", "seeds", "date", "conclusion")
"""Every metadata file has these keys (its first measured table's command, version, seeds and date stand for the
study)."""
TABLE_FIELDS = ("name", "file", "caption", "command", "code_version", "dirty", "seeds", "date", "transcribed")
"""Every entry of a metadata file's ``tables`` has these keys."""


def code_version() -> tuple[str, bool]:
    """``(short commit of HEAD, whether the working tree differs from it)`` of the repository; the studies' own
    tables and pages do not count, so that a study saving a second table is not marked as changed code."""
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True)
    outputs = [f":(exclude){DATA.relative_to(ROOT).as_posix()}", f":(exclude){PAGES.relative_to(ROOT).as_posix()}"]
    status = subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=no", "--", ".", *outputs],
        cwd=ROOT, capture_output=True, text=True, check=True,
    )  # fmt: skip
    return head.stdout.strip(), bool(status.stdout.strip())


def development_trials(trials: int) -> str:
    """``trials`` trials from the development trial seeds (``Config.trial_seed``), as a study's seeds line says."""
    from pistam.config import Config

    first = f"{Config().trial_seed:,}".replace(",", " ")
    return f"{trials} trials from Δ seed {first} on"


def development_seeds(seeds: str, trials: int) -> str:
    """A study's seeds line for development training ``seeds`` (as typed, comma-separated) and ``trials`` trials
    from the development trial seeds (``development_trials``)."""
    return f"development training seeds {seeds}, {development_trials(trials)}"


def table_file(study: str, name: str) -> str:
    """The file name of a study's table: ``<study>.csv`` for its ``main`` table, ``<study>.<name>.csv`` otherwise."""
    return f"{study}.csv" if name == "main" else f"{study}.{name}.csv"


def read_meta(study: str, data: Path = DATA) -> dict:
    """A study's metadata (``<study>.json``)."""
    return json.loads((data / f"{study}.json").read_text())


def read_table(entry: dict, data: Path = DATA) -> pd.DataFrame:
    """A table of a study as the strings its file holds (no type guessing: a page shows what the file says)."""
    raw = pd.read_csv(data / entry["file"], dtype=str, keep_default_na=False, header=None)
    return pd.DataFrame(raw.iloc[1:].to_numpy(), columns=list(raw.iloc[0]))  # repeated column names kept


def write_meta(meta: dict, data: Path = DATA) -> None:
    """Write a study's metadata; its first measured table's command, version, seeds and date become the study's."""
    measured = [t for t in meta["tables"] if t["name"] not in ("fields", "docstrings")]
    first = (measured or meta["tables"])[0]
    meta = {**meta, **{k: first[k] for k in ("command", "code_version", "dirty", "seeds", "date")}}
    ordered = {k: meta[k] for k in META_FIELDS} | {k: v for k, v in meta.items() if k not in META_FIELDS}
    data.mkdir(parents=True, exist_ok=True)
    (data / f"{meta['study']}.json").write_text(json.dumps(ordered, indent=1, ensure_ascii=False) + "\n")


def write_table(
    meta: dict,
    name: str,
    frame: pd.DataFrame,
    *,
    caption: str,
    command: str,
    seeds: str,
    code: tuple[str, bool],
    date: str,
    transcribed: bool,
    data: Path = DATA,
    **extra,
) -> dict:
    """Write ``frame`` as the table ``name`` of ``meta`` (replacing a table of that name, else appended)."""
    file = table_file(meta["study"], name)
    data.mkdir(parents=True, exist_ok=True)
    frame.to_csv(data / file, index=False, float_format="%.4g", lineterminator="\n")
    entry = dict(
        name=name,
        file=file,
        caption=caption,
        command=command,
        code_version=code[0],
        dirty=code[1],
        seeds=seeds,
        date=date,
        transcribed=transcribed,
        **extra,
    )
    tables = [t for t in meta.get("tables", []) if t["name"] != name]
    meta["tables"] = [entry, *tables] if name == "main" else [*tables, entry]
    return meta


def save(
    study: str,
    frame: pd.DataFrame,
    *,
    title: str,
    question: str,
    conclusion: str,
    seeds: str,
    caption: str = "",
    table: str = "main",
    data: Path = DATA,
) -> Path:
    """A study script's measurement on the current code: its ``table`` (default ``main``) and metadata, keeping the
    study's other tables (those transcribed from earlier notes, or measured by another command). The command is
    the script's own command line."""
    code = code_version()
    frame = frame.assign(code_version=code[0])
    path = data / f"{study}.json"
    meta = json.loads(path.read_text()) if path.exists() else dict(study=study, kind="study", tables=[])
    meta.update(study=study, title=title, question=question, conclusion=conclusion)
    meta.setdefault("kind", "study")
    command = "python " + " ".join([str(Path(sys.argv[0]).resolve().relative_to(ROOT)), *sys.argv[1:]])
    today = datetime.date.today().isoformat()
    meta = write_table(
        meta,
        table,
        frame,
        caption=caption,
        command=command,
        seeds=seeds,
        code=code,
        date=today,
        transcribed=False,
        data=data,
    )
    write_meta(meta, data)
    print(f"table: {data / table_file(study, table)}", file=sys.stderr)
    return path
