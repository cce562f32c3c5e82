"""``pistam reproduce``: π-STAM and the baseline on one shared D0, the results tables, figures, recordings."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from pistam import artifacts
from pistam.config import Config
from pistam.datasets import config_dataset
from pistam.events import Observer
from pistam.loop import RunResult, RunStopped, run
from pistam.parallel import check_dask, check_workers, engine
from pistam.runfolder import open_run, remove_temporaries

TABLES = ("trials", "searches", "iterations")


@dataclass(frozen=True)
class Experiment:
    """The runs of one ``reproduce`` and where their files are."""

    out_dir: Path
    runs: dict[str, RunResult]
    tables: dict[str, pd.DataFrame]
    recordings: dict[str, Path]
    figures: dict[str, Path]
    ladder: pd.DataFrame | None = None
    """The reference ladder with every π_i (``pistam.ladder``), when it was evaluated."""


def reproduce(
    config: Config,
    out_dir: str | Path,
    *,
    recordings_dir: str | Path | None = None,
    figures: bool = True,
    progress: bool = True,
    ladder: bool = True,
    workers: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    overwrite: bool = False,
    should_stop=None,
) -> Experiment:
    """Run every algorithm of ``config`` and write ``config.json``, the tables (parquet), figures and ``.rrd``.

    ``workers`` processes (default: all cores) run each iteration's searches and, with ``ladder``, the
    reference ladder and every saved π_i (``pistam.ladder``, into ``ladder.parquet``; the rewards figure draws
    the references). With ``dask`` ("local": a ``LocalCluster`` of ``workers`` processes; or a scheduler's
    tcp://HOST:PORT) the same tasks run on Dask distributed (``pistam.parallel.engine``, opened once for the
    whole run). Every result but the wall-clock columns is the same for any number of workers and either
    backend.

    Layout under ``out_dir``: ``config.json``, ``{trials,searches,iterations,ladder}.parquet``, ``figures/*.png``,
    ``<algorithm>/iteration_XX/{dataset.parquet,theta.npz,policy.npz}``; recordings go to
    ``recordings_dir/<algorithm>.rrd`` (default ``out_dir/recordings``).

    The folder's manifest ``run.json`` (``pistam.runfolder``) records each completed iteration. A folder that
    already holds files is refused unless ``resume`` (continue the run it holds, same config: the result is
    that of an uninterrupted run) or ``overwrite`` (replace it). ``should_stop`` (asked after every search)
    stops the run at that point: the manifest says "interrupted", each recording holds the complete
    iterations marked partial, and ``RunStopped`` is raised.
    """
    workers, dask = check_workers(workers), check_dask(dask)
    out_dir = Path(out_dir)
    recordings_dir = Path(recordings_dir) if recordings_dir is not None else out_dir / "recordings"
    if recordings_dir.exists() and not recordings_dir.is_dir():
        raise ValueError(f"recordings folder {recordings_dir} is a file; pass a folder")
    with engine(workers, dask):  # one pool or cluster for every run and the ladder
        folder = open_run(out_dir, config, resume=resume, overwrite=overwrite)
        remove_temporaries(recordings_dir)
        artifacts.write_text(config.to_json(), out_dir / "config.json")
        d0 = config_dataset(config)
        artifacts.write_parquet(d0, out_dir / "d0.parquet")
        runs, recordings = {}, {}
        for algorithm in config.algorithms:
            observer: Observer = Observer()
            completed = folder.completed.get(algorithm, 0)
            if config.record:
                import shutil

                from pistam.record import RerunObserver

                recordings[algorithm] = recordings_dir / f"{algorithm}.rrd"
                observer = RerunObserver(recordings[algorithm])
                if completed == 0 and observer.parts.exists():
                    shutil.rmtree(observer.parts)  # parts of an earlier run in this recordings folder
            if completed == config.iterations + 1:
                runs[algorithm] = finished_run(config, out_dir, algorithm)
                continue
            try:
                runs[algorithm] = run(
                    config,
                    algorithm,
                    d0=d0,
                    out_dir=out_dir,
                    observer=observer,
                    progress=progress,
                    completed=completed,
                    saved=lambda i, a=algorithm: folder.mark(a, i),
                    should_stop=should_stop,
                    workers=workers,
                    dask=dask,
                )
            except RunStopped:
                folder.finish("interrupted")
                raise
        tables = {name: pd.concat([getattr(r, name) for r in runs.values()], ignore_index=True) for name in TABLES}
        for name, frame in tables.items():
            artifacts.write_parquet(frame, out_dir / f"{name}.parquet")
        statement_rows = None
        if "pistam" in runs:
            from pistam.env import ACTION_NAMES
            from pistam.heatmaps import affordance_heatmaps, paper_statements

            statement_rows = paper_statements(affordance_heatmaps(runs["pistam"].theta), ACTION_NAMES)
            artifacts.write_parquet(pd.DataFrame(statement_rows), out_dir / "heatmap_statements.parquet")
        table = None
        if ladder:
            from pistam.ladder import ladder as reference_ladder

            table = reference_ladder(config, out_dir, workers=workers, dask=dask)
            artifacts.write_parquet(table, out_dir / "ladder.parquet")
        written = {}
        if figures:
            from pistam.figures import write_figures

            written = write_figures(
                out_dir, tables=tables, runs=runs, config=config, ladder=table, statements=statement_rows
            )
        folder.finish("complete")
        return Experiment(
            out_dir=out_dir, runs=runs, tables=tables, recordings=recordings, figures=written, ladder=table
        )


def finished_run(config: Config, out_dir: Path, algorithm: str) -> RunResult:
    """The result of ``algorithm``'s complete run in ``out_dir``, read back from its iteration folders."""
    from pistam.loop import SEARCH_COLUMNS

    dataset, policy, theta, done = artifacts.read_iterations(out_dir / algorithm, config.iterations + 1)
    return RunResult(
        algorithm=algorithm,
        policy=policy,
        theta=theta,
        dataset=dataset,
        trials=done["trials"],
        searches=done["searches"].reindex(columns=SEARCH_COLUMNS),
        iterations=done["summary"],
    )


def results_markdown(out_dir: str | Path) -> str:
    """The README's results tables, from a ``reproduce`` run folder's parquet files.

    One row per iteration (reward ± std and handovers of both algorithms, expansions per search, seconds per
    iteration), then the reference ladder (best first).
    """
    out_dir = Path(out_dir)
    iterations = pd.read_parquet(out_dir / "iterations.parquet")
    trials = pd.read_parquet(out_dir / "trials.parquet")
    searches = pd.read_parquet(out_dir / "searches.parquet")
    handovers = trials.groupby(["algorithm", "iteration"])["success"].sum()
    n_trials = trials.groupby(["algorithm", "iteration"]).size()
    per_search = searches.groupby(["algorithm", "iteration"])[["expanded", "expanded_affordance", "expanded_random"]]
    per_search = per_search.mean()
    algorithms = [a for a in ("pistam", "baseline") if a in set(iterations["algorithm"])]
    names = {"pistam": "π-STAM", "baseline": "baseline"}
    header = ["iteration"]
    for a in algorithms:
        header += [f"{names[a]} reward (± std)", f"{names[a]} handovers"]
    for a in algorithms:
        header += [f"{names[a]} expanded / search"]
    for a in algorithms:
        header += [f"{names[a]} s / iteration"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    rows = iterations.set_index(["algorithm", "iteration"])
    for i in sorted(set(iterations["iteration"])):
        cells = [f"{i} (π0 on D0)" if i == 0 else str(i)]
        for a in algorithms:
            r = rows.loc[(a, i)]
            cells += [f"{r.reward_mean:.3f} ± {r.reward_std:.3f}", f"{handovers[(a, i)]}/{n_trials[(a, i)]}"]
        for a in algorithms:
            if i == 0:
                cells.append("—")
            elif a == "pistam":
                s = per_search.loc[(a, i)]
                cells.append(
                    f"{s.expanded:.0f} ({s.expanded_affordance:.0f} by affordance, {s.expanded_random:.0f} by ε)"
                )
            else:
                cells.append(f"{per_search.loc[(a, i)].expanded:.0f}")
        for a in algorithms:
            cells.append("—" if i == 0 else f"{rows.loc[(a, i)].iteration_seconds:.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    text = "\n".join(lines)
    if (out_dir / "heatmap_statements.parquet").exists():
        statements = pd.read_parquet(out_dir / "heatmap_statements.parquet")
        rows = ["| heat-map statement (θ_N of π-STAM) | action | cells where it holds |", "|---|---|---|"]
        for r in statements.itertuples():
            rows.append(f"| {r.statement} | {r.action} | {r.holds}/{r.cells} ({r.fraction:.0%}) |")
        text += "\n\n" + "\n".join(rows)
    if (out_dir / "ladder.parquet").exists():
        ladder = pd.read_parquet(out_dir / "ladder.parquet").sort_values("reward_mean", ascending=False)
        rows = ["| controller | reward (± std) | handovers | mean steps to handover |", "|---|---|---|---|"]
        for r in ladder.itertuples():
            name = r.controller if r.controller != "pi" else f"π_{r.iteration} ({names.get(r.algorithm, r.algorithm)})"
            if r.controller == "uct_theta":
                name = f"uct_theta (θ_{r.iteration} of π-STAM)"
            steps = "—" if pd.isna(r.steps_to_handover) else f"{r.steps_to_handover:.1f}"
            rows.append(f"| {name} | {r.reward_mean:.3f} ± {r.reward_std:.3f} | {r.handovers}/{r.trials} | {steps} |")
        text += "\n\n" + "\n".join(rows)
    return text
