"""A run folder and its manifest ``run.json``: which config, which version, which iterations are complete.

Every iteration's artifacts land atomically (``pistam.artifacts``) before the manifest records them, so the
manifest never names an iteration whose files are not all there. ``open_run`` decides, before anything is
written, whether a folder may be used: a new or empty folder starts a run; a folder holding a run of the same
config (hash) is continued with ``resume``; a folder holding anything (that run, another config's run, or files
without a manifest) is replaced only with ``overwrite`` and otherwise refused, so nothing is deleted unasked.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from pistam import __version__, artifacts
from pistam.config import Config

MANIFEST = "run.json"
OWNED = (
    MANIFEST,
    "config.json",
    "d0.parquet",
    "trials.parquet",
    "searches.parquet",
    "iterations.parquet",
    "ladder.parquet",
    "heatmap_statements.parquet",
    "reality_gap.parquet",
    "reality_gap.png",
    "figures",
    "pistam",
    "baseline",
    "recordings",
)
"""What a run writes directly under its folder, and what ``pistam evaluate --suite reality-gap`` writes there by
default: what ``overwrite`` removes (nothing else is touched), so that no table of an earlier run is left beside
the new one."""
STATUSES = ("running", "interrupted", "failed", "complete")
"""A run's states: under way (or killed), stopped on request, ended by an error, done."""


def config_hash(config: Config) -> str:
    """A short hash of everything that determines a run's results (its JSON config)."""
    return hashlib.sha256(config.to_json().encode()).hexdigest()[:16]


@dataclass
class RunFolder:
    """An open run folder: ``path`` and the manifest fields (``status``, ``completed`` per algorithm)."""

    path: Path
    config: Config
    completed: dict[str, int] = field(default_factory=dict)
    """Per algorithm, how many iterations (0, 1, …) are complete on disk."""
    status: str = "running"

    def mark(self, algorithm: str, iteration: int) -> None:
        """Record that ``algorithm``'s iteration ``iteration`` is complete (its files are written)."""
        if iteration != self.completed.get(algorithm, 0):
            raise ValueError(f"iteration {iteration} of {algorithm} completed out of order ({self.completed})")
        self.completed[algorithm] = iteration + 1
        self.write()

    def finish(self, status: str) -> None:
        if status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {status!r}")
        self.status = status
        self.write()

    def write(self) -> None:
        manifest = dict(
            config_hash=config_hash(self.config),
            version=__version__,
            status=self.status,
            iterations=self.config.iterations,
            completed=dict(self.completed),
        )
        artifacts.write_text(json.dumps(manifest, indent=2, sort_keys=True), self.path / MANIFEST)


def read_manifest(path: str | Path) -> dict | None:
    """The manifest of run folder ``path``, or None if it has none; a damaged one raises ValueError."""
    file = Path(path) / MANIFEST
    if not file.exists():
        return None
    try:
        manifest = json.loads(file.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{file} is not a readable run manifest: {error}") from None
    keys = {"config_hash", "status", "completed"}
    if not isinstance(manifest, dict) or not keys <= set(manifest):
        raise ValueError(f"{file} is not a run manifest: it needs the fields {sorted(keys)}")
    return manifest


def open_run(out_dir: str | Path, config: Config, *, resume: bool = False, overwrite: bool = False) -> RunFolder:
    """Check that ``out_dir`` may hold this run, prepare it, and return it with its completed iterations.

    Refused (ValueError, nothing written) when ``out_dir`` is a file, when it holds files and neither
    ``resume`` (with a matching manifest) nor ``overwrite`` is given, or when there is nothing to resume. The
    temporary files of an interrupted atomic write (``.*.tmp``) do not count as files held.
    """
    out = Path(out_dir)
    if resume and overwrite:
        raise ValueError("--resume and --overwrite exclude each other: continue a run or replace it")
    if out.exists() and not out.is_dir():
        raise ValueError(f"run folder {out} is a file; pass a folder (new, empty, or one holding a run)")
    held = sorted(p.name for p in out.iterdir() if not _temporary(p)) if out.is_dir() else []
    manifest = read_manifest(out) if held else None
    if resume:
        if manifest is None:
            raise ValueError(f"nothing to resume in {out}: it holds no run manifest ({MANIFEST})")
        if manifest["config_hash"] != config_hash(config):
            raise ValueError(
                f"cannot resume {out}: it holds a run of another config (hash {manifest['config_hash']}, "
                f"this config {config_hash(config)}); pass the same config or --overwrite"
            )
        completed = {str(k): int(v) for k, v in manifest["completed"].items() if k in config.algorithms}
        folder = RunFolder(out, config, completed)
    elif held and not overwrite and manifest is not None and manifest["config_hash"] == config_hash(config):
        done = ", ".join(f"{k} {v}" for k, v in sorted(manifest["completed"].items())) or "none"
        raise ValueError(
            f"run folder {out} already holds a run of this config ({manifest['status']}; iterations complete: "
            f"{done}); pass --resume to continue it, --overwrite to replace it, or --out to choose another folder"
        )
    elif held and not overwrite:
        what = f"a run of another config (hash {manifest['config_hash']})" if manifest else "files but no run.json"
        raise ValueError(
            f"run folder {out} already holds {what}: {', '.join(held[:5])}; pass --overwrite to replace it "
            "or --out to choose another folder"
        )
    else:
        for name in OWNED:
            target = out / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()
        folder = RunFolder(out, config)
    remove_temporaries(out)
    folder.write()
    return folder


def _temporary(path: Path) -> bool:
    """Whether ``path`` is the temporary file of an atomic write (``pistam.artifacts.atomic_path``)."""
    return path.name.startswith(".") and path.name.endswith(".tmp") and path.is_file()


def remove_temporaries(folder: str | Path) -> int:
    """Delete the ``.*.tmp`` files an interrupted atomic write left under ``folder``; returns how many."""
    folder = Path(folder)
    if not folder.is_dir():
        return 0
    stale = [p for p in folder.rglob(".*.tmp") if _temporary(p)]
    for path in stale:
        path.unlink()
    return len(stale)
