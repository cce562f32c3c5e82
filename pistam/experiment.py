"""``pistam reproduce``: π-STAM and the baseline on one shared D0, the results tables, figures, recordings."""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from pistam import artifacts
from pistam.config import Config
from pistam.datasets import config_dataset
from pistam.events import Observer
from pistam.parallel import check_dask, check_workers, engine
from pistam.runfolder import open_run, remove_temporaries

if TYPE_CHECKING:
    from pistam.loop import Iteration
    from pistam.sta import Theta
    from pistam.uct import SearchResult

TABLES = ("trials", "searches", "iterations")

SEARCH_STATISTICS = {
    "expanded_affordance": "expanded_affordance",
    "expanded_random": "expanded_random",
    "expanded_all": "expanded_all",
    "expanded": "n_expanded",
    "rollout_steps": "rollout_steps",
    "simulations": "simulations",
    "levels": "n_levels",
    "seconds": "seconds",
}
"""The searches table's statistics columns and the ``SearchResult`` attribute each is read from."""
SEARCH_COLUMNS = ["algorithm", "iteration", "t", *SEARCH_STATISTICS]

WALL_CLOCK_COLUMNS = ("seconds", "rollin_search_seconds", "fit_seconds", "iteration_seconds", "eval_seconds")
"""The columns of the search and iteration tables that hold wall-clock seconds: every other column is the same
for the same seed, whatever the number of workers and whether the run was resumed."""

REASONS = ("affordance", "random", "all")


def search_row(algorithm: str, iteration: int, t: int, result: SearchResult) -> dict:
    """The searches table's row of the search at roll-in step ``t`` of ``iteration`` (``SEARCH_COLUMNS``)."""
    return dict(
        algorithm=algorithm,
        iteration=iteration,
        t=t,
        **{column: getattr(result, name) for column, name in SEARCH_STATISTICS.items()},
    )


def trial_rows(algorithm: str, iteration: int, trials: list) -> list[dict]:
    """The trials table's rows of π_i's evaluation trials (``pistam.evaluate.Trial``)."""
    return [
        dict(
            algorithm=algorithm,
            iteration=iteration,
            trial=k,
            seed=r.seed,
            mean_reward=r.mean_reward,
            success=r.success,
            steps_taken=r.steps_taken,
        )
        for k, r in enumerate(trials)
    ]


def summary_row(algorithm: str, done: Iteration, searches: list[dict]) -> dict:
    """The iterations table's row of iteration ``done``: D's size, seconds, π_i's rewards and the totals of its
    searches' rows."""
    rewards = np.array([r.mean_reward for r in done.trials])
    searched, fitted, evaluated = done.seconds
    return dict(
        algorithm=algorithm,
        iteration=done.iteration,
        dataset_size=len(done.dataset),
        rollin_search_seconds=searched,
        fit_seconds=fitted,
        iteration_seconds=searched + fitted,
        eval_seconds=evaluated,
        reward_mean=float(rewards.mean()),
        reward_std=float(rewards.std()),
        success_rate=float(np.mean([r.success for r in done.trials])),
        **{f"expanded_{k}": int(sum(s[f"expanded_{k}"] for s in searches)) for k in REASONS},
        expanded=int(sum(s["expanded"] for s in searches)),
        rollout_steps=int(sum(s["rollout_steps"] for s in searches)),
    )


@dataclass(frozen=True)
class RunResult:
    """What one algorithm's run leaves behind (the tables are also written to disk when asked)."""

    algorithm: str
    policy: object
    """π_N: a ``GMMPolicy`` or a scikit-learn pipeline (``pistam.policy.make_policy``)."""
    theta: Theta
    dataset: pd.DataFrame
    trials: pd.DataFrame
    """algorithm, iteration, trial, seed, mean_reward, success, steps_taken."""
    searches: pd.DataFrame
    """``SEARCH_COLUMNS``: algorithm, iteration, t, expanded_affordance, expanded_random, expanded_all, expanded,
    rollout_steps, simulations, levels, seconds."""
    iterations: pd.DataFrame
    """algorithm, iteration, dataset_size, rollin_search_seconds, fit_seconds, iteration_seconds,
    eval_seconds, reward_mean, reward_std, success_rate, expanded_* totals."""


@dataclass
class RunTables:
    """The rows of one algorithm's three tables, iteration by iteration."""

    algorithm: str
    trials: list[dict] = field(default_factory=list)
    searches: list[dict] = field(default_factory=list)
    iterations: list[dict] = field(default_factory=list)

    @classmethod
    def read(cls, algorithm: str, done: dict[str, pd.DataFrame]) -> RunTables:
        """The rows of the iterations written so far (``artifacts.read_iterations``'s tables)."""
        return cls(algorithm, *(done[name].to_dict("records") for name in ("trials", "searches", "summary")))

    def add(self, done: Iteration) -> dict[str, pd.DataFrame]:
        """Add iteration ``done``'s rows; returns its own tables (as written beside its dataset and models)."""
        searches = [search_row(self.algorithm, done.iteration, t, r) for t, r in done.searches]
        trials = trial_rows(self.algorithm, done.iteration, done.trials)
        summary = summary_row(self.algorithm, done, searches)
        self.trials += trials
        self.searches += searches
        self.iterations.append(summary)
        return {
            "trials": pd.DataFrame(trials),
            "searches": pd.DataFrame(searches, columns=SEARCH_COLUMNS),
            "summary": pd.DataFrame([summary]),
        }

    def result(self, dataset: pd.DataFrame, policy, theta) -> RunResult:
        """The run's result with π_N, θ_N and D."""
        return RunResult(
            algorithm=self.algorithm,
            policy=policy,
            theta=theta,
            dataset=dataset,
            trials=pd.DataFrame(self.trials),
            searches=pd.DataFrame(self.searches, columns=SEARCH_COLUMNS),
            iterations=pd.DataFrame(self.iterations),
        )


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
            completed = folder.completed.get(algorithm, 0)
            observer, path = _observer(config, algorithm, recordings_dir, completed)
            recordings.update({} if path is None else {algorithm: path})
            runs[algorithm] = _run(config, algorithm, folder, d0=d0, out_dir=out_dir, observer=observer,
                                   progress=progress, completed=completed, should_stop=should_stop, workers=workers,
                                   dask=dask)  # fmt: skip
        tables, table, written = _write_results(config, out_dir, runs, figures, ladder, workers, dask)
        folder.finish("complete")
        return Experiment(
            out_dir=out_dir, runs=runs, tables=tables, recordings=recordings, figures=written, ladder=table
        )


def _observer(config: Config, algorithm: str, recordings_dir: Path, completed: int) -> tuple[Observer, Path | None]:
    """The observer of ``algorithm``'s run and its recording (none when ``config.record`` is off); the parts of
    an earlier run in the recordings folder are removed unless this run continues it."""
    if not config.record:
        return Observer(), None
    from pistam.record import RerunObserver

    path = recordings_dir / f"{algorithm}.rrd"
    observer = RerunObserver(path)
    if completed == 0 and observer.parts.exists():
        shutil.rmtree(observer.parts)  # parts of an earlier run in this recordings folder
    return observer, path


def _run(config: Config, algorithm: str, folder, **kwargs) -> RunResult:
    """``loop.run`` of ``algorithm`` into the run folder, each iteration marked in its manifest when saved; a
    stopped run marks the folder "interrupted". A run the folder holds complete is read back instead."""
    from pistam.loop import RunStopped, run

    if kwargs["completed"] == config.iterations + 1:
        return finished_run(config, Path(kwargs["out_dir"]), algorithm)
    try:
        return run(config, algorithm, saved=lambda i: folder.mark(algorithm, i), **kwargs)
    except RunStopped:
        folder.finish("interrupted")
        raise


def _write_results(config: Config, out_dir: Path, runs: dict, figures: bool, ladder: bool, workers, dask):
    """The runs' tables, the heat-map statements, the reference ladder and the figures, written under
    ``out_dir``; returns (tables, ladder table or None, figures written)."""
    tables = {name: pd.concat([getattr(r, name) for r in runs.values()], ignore_index=True) for name in TABLES}
    for name, frame in tables.items():
        artifacts.write_parquet(frame, out_dir / f"{name}.parquet")
    statement_rows = None
    if "pistam" in runs:
        from pistam.env import ACTION_NAMES
        from pistam.heatmaps import affordance_heatmaps, config_world_gains, paper_statements

        world = config_world_gains(config)
        statement_rows = paper_statements(affordance_heatmaps(runs["pistam"].theta), ACTION_NAMES, world)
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
    return tables, table, written


def run_recorded(
    config: Config, recordings_dir: str | Path, *, d0: pd.DataFrame | None = None, prefix: str = "", **kwargs
) -> dict[str, RunResult]:
    """``loop.run`` of every algorithm of ``config`` on one shared D0, each recorded to
    ``recordings_dir/<prefix><algorithm>.rrd`` (``pistam.record.RerunObserver``); ``kwargs`` go to ``run``."""
    from pistam.loop import run
    from pistam.record import RerunObserver

    d0 = config_dataset(config) if d0 is None else d0
    runs = {}
    for algorithm in config.algorithms:
        observer = RerunObserver(Path(recordings_dir) / f"{prefix}{algorithm}.rrd")
        runs[algorithm] = run(config, algorithm, d0=d0, observer=observer, **kwargs)
    return runs


def finished_run(config: Config, out_dir: Path, algorithm: str) -> RunResult:
    """The result of ``algorithm``'s complete run in ``out_dir``, read back from its iteration folders."""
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
    iteration), then the heat-map statements and the reference ladder (best first) when the run has them.
    """
    out_dir = Path(out_dir)
    text = _iterations_markdown(out_dir)
    if (out_dir / "heatmap_statements.parquet").exists():
        text += "\n\n" + _statements_markdown(pd.read_parquet(out_dir / "heatmap_statements.parquet"))
    if (out_dir / "ladder.parquet").exists():
        text += "\n\n" + _ladder_markdown(pd.read_parquet(out_dir / "ladder.parquet"))
    return text


_NAMES = {"pistam": "π-STAM", "baseline": "baseline"}


def _iterations_markdown(out_dir: Path) -> str:
    """One row per iteration: reward ± std and handovers, expansions per search, seconds per iteration."""
    iterations = pd.read_parquet(out_dir / "iterations.parquet")
    trials = pd.read_parquet(out_dir / "trials.parquet")
    searches = pd.read_parquet(out_dir / "searches.parquet")
    handovers = trials.groupby(["algorithm", "iteration"])["success"].sum()
    n_trials = trials.groupby(["algorithm", "iteration"]).size()
    counts = ["expanded", "expanded_affordance", "expanded_random", "expanded_all"]
    per_search = searches.groupby(["algorithm", "iteration"])[counts]
    per_search = per_search.mean()
    algorithms = [a for a in ("pistam", "baseline") if a in set(iterations["algorithm"])]
    header = ["iteration"]
    for a in algorithms:
        header += [f"{_NAMES[a]} reward (± std)", f"{_NAMES[a]} handovers"]
    header += [f"{_NAMES[a]} expanded / search" for a in algorithms]
    header += [f"{_NAMES[a]} s / iteration" for a in algorithms]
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
                why = f"{s.expanded_affordance:.0f} by affordance, {s.expanded_random:.0f} by ε"
                cells.append(f"{s.expanded:.0f} ({why}{f', {s.expanded_all:.0f} all legal' if s.expanded_all else ''})")
            else:
                cells.append(f"{per_search.loc[(a, i)].expanded:.0f}")
        cells += ["—" if i == 0 else f"{rows.loc[(a, i)].iteration_seconds:.1f}" for a in algorithms]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _statements_markdown(statements: pd.DataFrame) -> str:
    """The paper's heat-map statements on θ_N of π-STAM and the cells where each holds; with the world's own
    answer (``pistam.heatmaps.world_gains``) when the table has it."""
    world = "world_cells" in statements
    columns = ["heat-map statement (θ_N of π-STAM)", "action", "cells where it holds"]
    columns += ["true of the world (one step)", "θ holds it there"] if world else []
    rows = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in statements.itertuples():
        line = f"| {r.statement} | {r.action} | {r.holds}/{r.cells} ({r.fraction:.0%}) |"
        if world:
            line += f" {r.world_cells}/{r.cells} | {r.holds_where_world}/{r.world_cells} |"
        rows.append(line)
    return "\n".join(rows)


def _ladder_markdown(ladder: pd.DataFrame) -> str:
    """The reference ladder, best first."""
    ladder = ladder.sort_values("reward_mean", ascending=False)
    rows = ["| controller | reward (± std) | handovers | mean steps to handover |", "|---|---|---|---|"]
    for r in ladder.itertuples():
        name = r.controller if r.controller != "pi" else f"π_{r.iteration} ({_NAMES.get(r.algorithm, r.algorithm)})"
        if r.controller == "uct_theta":
            name = f"uct_theta (θ_{r.iteration} of π-STAM)"
        steps = "—" if pd.isna(r.steps_to_handover) else f"{r.steps_to_handover:.1f}"
        rows.append(f"| {name} | {r.reward_mean:.3f} ± {r.reward_std:.3f} | {r.handovers}/{r.trials} | {steps} |")
    return "\n".join(rows)
