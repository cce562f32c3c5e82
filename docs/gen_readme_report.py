"""Write the generated blocks of README.md and docs/results.md.

    python docs/gen_readme_report.py [--run data/runs/reproduce] [--commit REV] [--check]

Two blocks, each between HTML-comment markers that the script finds and replaces (everything else in the
files is left as it is):

- ``report``: the results of ``make reproduce`` as ``pistam report RUN`` prints them, under one line that
  names the command, the run folder, the commit of the code that made it, the package version and the
  config hash (from the run's ``run.json``). Written into README.md and docs/results.md.
- ``heldout``: the held-out headline (``pistam.experiments.heldout.report``) regenerated from the tables in
  ``data/heldout/`` that ``make heldout`` wrote, under one line naming the command, the commit and the config hash:
  the clean table and the targets in README.md, every condition as well in docs/results.md. ``heldout_gmm``:
  the same from ``data/heldout-gmm/`` (``make heldout-gmm``: the GMM π, docs/results.md alone),
  ``heldout_unfiltered`` from ``data/heldout-unfiltered/`` (no sensor filter, the default before; README.md too),
  ``heldout_nominal_world`` from ``data/heldout-nominal-world/`` (the roll-ins in the nominal world, the default
  before randomised worlds), ``heldout_theta_d0`` (docs/results.md alone) from ``data/heldout-theta-d0/`` (π
  without D0's pairs, the default before ``policy_prior``), ``heldout_random_d0`` (docs/results.md alone) from
  ``data/heldout-random-d0/`` (a random D0, the default before the scripted demonstrations) and
  ``heldout_kappa10`` (docs/results.md alone) from ``data/heldout-kappa10/`` (gradient boosting with θ's κ = 10,
  the default before κ = 2).
- ``deviations``: one row per ``Config`` field whose default differs from ``Config.paper()``, with the
  paper's value, the default, the reason and the study page (``pistam.config.deviations()``).
  Written into README.md (links relative to the repository root) and docs/deviations.md (relative to docs/).

The run's rewards and relative heat-map figures are copied to ``docs/results_rewards.png`` and
``docs/results_heatmaps_relative.png`` beside the tables they belong to.

``--check`` writes nothing and exits 1 when a file's block differs from what would be written. Run it after
``make reproduce`` on the commit that made the run (the default ``--commit`` is ``git rev-parse --short HEAD``).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RUN = Path("data/runs/reproduce")
HELDOUT = ROOT / "data" / "heldout"
HELDOUT_BLOCKS = {
    "heldout": (HELDOUT, "`make heldout` (`pistam heldout --out data/heldout`)"),
    "heldout_gmm": (
        ROOT / "data" / "heldout-gmm",
        "`make heldout-gmm` (`pistam heldout --policy gmm --mirror both --theta-shrinkage 10 --prior random "
        "--rollin-world nominal --sensor-filter none --out data/heldout-gmm`)",
    ),
    "heldout_unfiltered": (
        ROOT / "data" / "heldout-unfiltered",
        "`make heldout` before the sensor filter (now `pistam heldout --sensor-filter none`)",
    ),
    "heldout_nominal_world": (
        ROOT / "data" / "heldout-nominal-world",
        "`make heldout` when the roll-ins ran in the nominal world (now `pistam heldout --rollin-world nominal "
        "--sensor-filter none`)",
    ),
    "heldout_theta_d0": (
        ROOT / "data" / "heldout-theta-d0",
        "`make heldout` when π left D0's pairs to θ (now `pistam heldout --no-policy-prior --rollin-world "
        "nominal --sensor-filter none`)",
    ),
    "heldout_random_d0": (
        ROOT / "data" / "heldout-random-d0",
        "`make heldout` when D0 was random by default (now `pistam heldout --prior random --rollin-world "
        "nominal --sensor-filter none`)",
    ),
    "heldout_kappa10": (
        ROOT / "data" / "heldout-kappa10",
        "`pistam heldout --theta-shrinkage 10 --prior random --out data/heldout-kappa10` "
        "(gradient boosting, θ's κ = 10; the roll-ins then in the nominal world and no sensor filter, now "
        "`--rollin-world nominal --sensor-filter none`)",
    ),
}
"""Each held-out block: the folder its tables are read from and the command that wrote them."""
README_HELDOUT = ("heldout", "heldout_unfiltered")
"""The held-out blocks README.md shows (docs/results.md shows every one)."""
README = ROOT / "README.md"
RESULTS = ROOT / "docs" / "results.md"
DEVIATIONS = ROOT / "docs" / "deviations.md"
FIGURES = {"rewards.png": "results_rewards.png", "heatmaps_relative.png": "results_heatmaps_relative.png"}
"""The run's figures (``RUN/figures/``) that the README and docs/results.md show, and their names in docs/."""
COMMIT_RE = re.compile(r"at commit `([0-9a-f]{4,40}|[^`]+)`")


def markers(name: str) -> tuple[str, str]:
    """The start and end markers of block ``name``."""
    return f"<!-- {name}:start -->", f"<!-- {name}:end -->"


def block(text: str, name: str) -> str:
    """The text between block ``name``'s markers (without the newlines next to them)."""
    start, end = markers(name)
    if text.count(start) != 1 or text.count(end) != 1 or text.index(start) > text.index(end):
        raise ValueError(f"expected one {start} … {end} pair, in that order")
    return text[text.index(start) + len(start) : text.index(end)].strip("\n")


def replace_block(text: str, name: str, body: str) -> str:
    """``text`` with block ``name``'s content replaced by ``body``."""
    block(text, name)  # checks the markers
    start, end = markers(name)
    head, rest = text.split(start)
    _, tail = rest.split(end)
    return f"{head}{start}\n{body.strip(chr(10))}\n{end}{tail}"


def head_commit() -> str:
    """The short hash of the checkout's HEAD, or "unknown" outside a git checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    except OSError:
        return "unknown"
    return out.stdout.strip() if out.returncode == 0 else "unknown"


def recorded_commit(text: str) -> str | None:
    """The commit named in a report block, or None if it names none."""
    found = COMMIT_RE.search(text)
    return found.group(1) if found else None


def report_block(run: Path, commit: str, shown: str | None = None) -> str:
    """The ``report`` block: a line naming where the tables come from, then ``pistam report``'s tables."""
    from pistam.experiments.reproduce import results_markdown

    manifest = json.loads((run / "run.json").read_text())
    shown = shown or run.as_posix()
    source = (
        f"Generated by `pistam report {shown}` (written here by `python docs/gen_readme_report.py`) from the "
        f"run of `make reproduce` at commit `{commit}` (package {manifest['version']}, config hash "
        f"`{manifest['config_hash']}`, status {manifest['status']})."
    )
    return source + "\n\n" + results_markdown(run)


def heldout_block(folder: Path, commit: str, *, conditions: bool, command: str = HELDOUT_BLOCKS["heldout"][1]) -> str:
    """A held-out block: where the numbers come from (``command``), then the report of ``folder``'s tables."""
    import pandas as pd

    from pistam.experiments.heldout import report

    source = json.loads((folder / "heldout.json").read_text())
    shown = folder.relative_to(ROOT).as_posix() if folder.is_relative_to(ROOT) else folder.as_posix()
    line = (
        f"Generated from the tables in `{shown}/`, written by {command} at commit `{commit}` (config hash "
        f"`{source['config_hash']}`); put here by `python docs/gen_readme_report.py`."
    )
    table = pd.read_parquet(folder / "heldout.parquet")
    iterations = pd.read_parquet(folder / "heldout_iterations.parquet")
    return (line + "\n\n" + report(table, iterations, conditions=conditions)).rstrip("\n")


def deviations_block(relative_to: str) -> str:
    """The ``deviations`` table from ``pistam.config.deviations()``; study links relative to ``relative_to``, the
    folder of the file it goes into, as a path from the repository root ("" for the root, "docs" for docs/)."""
    from pistam.config import deviations
    from pistam.presets import paper_text

    lines = ["| field | paper | default | why | study |", "|---|---|---|---|---|"]
    for row in deviations():
        page = Path(row.study)
        if row.study and relative_to:
            page = page.relative_to(relative_to)
        link = f"[{page.stem}]({page.as_posix()})" if row.study else "—"
        cells = (f"`{row.field}`", paper_text(row.paper), paper_text(row.default), row.reason or "—", link)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def render(
    run: Path | None, commit: str | None, heldout_commit: str | None = None, gmm_commit: str | None = None
) -> dict[Path, str]:
    """The files as they should read: each existing file with its blocks regenerated.

    Without ``run`` (or when its folder is absent) the report blocks are left as they are; without ``commit`` the
    report block keeps the commit it names (so the same run gives the same block).
    """
    wanted = {}
    files = (
        (README, ("report", *README_HELDOUT, "deviations")),
        (RESULTS, ("report", *HELDOUT_BLOCKS)),
        (DEVIATIONS, ("deviations",)),
    )
    for path, names in files:
        if not path.exists():
            continue
        text = path.read_text()
        for name in names:
            if markers(name)[0] not in text:
                continue
            if name == "report":
                if run is None or not (run / "run.json").exists():
                    continue
                rev = commit or recorded_commit(block(text, "report")) or head_commit()
                shown = run.relative_to(ROOT).as_posix() if run.is_relative_to(ROOT) else run.as_posix()
                text = replace_block(text, name, report_block(run, rev, shown))
            elif name in HELDOUT_BLOCKS:
                folder, command = HELDOUT_BLOCKS[name]
                if not (folder / "heldout.json").exists():
                    continue
                given = {"heldout": heldout_commit, "heldout_gmm": gmm_commit}.get(name)
                rev = given or recorded_commit(block(text, name)) or head_commit()
                body = heldout_block(folder, rev, conditions=path == RESULTS, command=command)
                text = replace_block(text, name, body)
            else:
                folder = path.parent.relative_to(ROOT).as_posix()
                text = replace_block(text, name, deviations_block("" if folder == "." else folder))
        wanted[path] = text
    return wanted


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, default=ROOT / RUN, help="the reproduce run folder (data/runs/reproduce)")
    parser.add_argument("--commit", help="the commit that made the run (default: git's HEAD)")
    parser.add_argument("--heldout-commit", help="the commit that wrote data/heldout/ (default: the block's)")
    parser.add_argument("--gmm-commit", help="the commit that wrote data/heldout-gmm/ (default: the block's)")
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 if a block is out of date")
    args = parser.parse_args(argv)
    run = args.run.resolve()
    if not (run / "run.json").exists():
        print(f"{run}: no run.json (run `make reproduce` first); the report blocks are left as they are")
    commit = args.commit or (None if args.check else head_commit())
    stale = []
    for path, text in render(run, commit, args.heldout_commit, args.gmm_commit).items():
        if path.read_text() != text:
            stale.append(path)
            if not args.check:
                path.write_text(text)
    if not args.check and (run / "run.json").exists():
        for name, shown in FIGURES.items():
            if (run / "figures" / name).exists():
                shutil.copyfile(run / "figures" / name, ROOT / "docs" / shown)
                print(f"copied: docs/{shown}")
    for path in stale:
        print(f"{'out of date' if args.check else 'written'}: {path.relative_to(ROOT)}")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
