"""Atomic artifact writing: every file is written to a temporary sibling and renamed into place.

Nothing is ever pickled: datasets and tables are parquet, θ and the policy plain-array ``.npz`` (loaded with
``allow_pickle=False``), configs JSON.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it replaces ``path``, on error it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the permissions of a plain open()
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def save_npz_atomic(path: str | os.PathLike, arrays: dict[str, np.ndarray]) -> None:
    """Write plain (non-object) arrays to ``path`` as .npz, atomically; object arrays are refused."""
    for key, arr in arrays.items():
        if np.asarray(arr).dtype == object:
            raise ValueError(f"array {key!r} has dtype object; store strings as a fixed-width str array")
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, **arrays)


def write_parquet(frame: pd.DataFrame, path: str | os.PathLike) -> None:
    with atomic_path(path) as tmp:
        frame.to_parquet(tmp, index=False)


def write_text(text: str, path: str | os.PathLike) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_iteration(folder: Path, *, dataset: pd.DataFrame, theta, policy) -> None:
    """One iteration's dataset (parquet), θ (npz) and policy (npz for the GMM, skops otherwise) under ``folder``."""
    from pistam.policy import policy_file, save

    write_parquet(dataset, folder / "dataset.parquet")
    theta.save(folder / "theta.npz")
    save(policy, folder / policy_file(policy))
