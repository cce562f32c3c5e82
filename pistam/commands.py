"""What each ``pistam`` subcommand does with its parsed arguments (``pistam.cli`` builds the parser and runs
them): the config from a preset, a file and flags, where a run writes, the engine, and one function per command."""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path


def cmd_demo(args: argparse.Namespace) -> int:
    import gymnasium as gym

    import pistam  # noqa: F401  (registers the environment)
    from pistam.env.scripted import scripted_action

    env = gym.make("pistam/Handover-v0").unwrapped
    obs, _ = env.reset(seed=args.seed)
    rewards = []
    while True:
        obs, reward, terminated, truncated, info = env.step(scripted_action(obs))
        rewards.append(reward)
        if terminated or truncated:
            break
    steps, total = len(rewards), sum(rewards)
    print(
        f"scripted handover, seed {args.seed}: {steps} steps, success={info['success']}, "
        f"mean reward {total / steps:.3f}"
    )
    return 0 if info["success"] else 1


def base_config(args: argparse.Namespace):
    """The config a run starts from: ``--config``'s file, or ``--preset``'s (shrunk by ``--quick``)."""
    from pistam.config import Config

    if args.config and args.preset:
        raise ValueError("--config and --preset both name the base config; give one of them")
    if args.config:
        return Config.load(args.config)
    return Config.preset(args.preset or "default", quick=args.quick)


def config_from_args(args: argparse.Namespace):
    """``base_config`` with the explicit flags applied on top."""
    config = base_config(args)
    changes = {}
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.no_record:
        changes["record"] = False
    if getattr(args, "prior", None):
        changes["prior"] = args.prior
    if getattr(args, "policy", None):
        changes["policy"] = args.policy
    if getattr(args, "theta_data", None):
        changes["theta_data"] = args.theta_data
    if getattr(args, "epsilon_inactive", None) is not None:
        changes["epsilon_inactive"] = args.epsilon_inactive
    if getattr(args, "theta_shrinkage", None) is not None:
        changes["theta_shrinkage"] = args.theta_shrinkage
    if getattr(args, "mirror", None):
        changes["mirror"] = args.mirror
    if getattr(args, "epsilon_schedule", None):
        changes["epsilon_schedule"] = args.epsilon_schedule
    if getattr(args, "rollins_near", None) is not None:
        changes["rollins_near"] = args.rollins_near
    if getattr(args, "algorithm", None):
        changes["algorithms"] = (args.algorithm,)
    return config.replace(**changes) if changes else config


def engine_from_args(args: argparse.Namespace) -> tuple[int | None, str | None]:
    """``--workers`` and ``--dask``, checked: a number of processes ≥ 1, and "local" or tcp://HOST:PORT."""
    from pistam.parallel import check_dask, check_workers

    if args.workers is not None:
        check_workers(args.workers, name="--workers")
    check_dask(args.dask, name="--dask")
    if args.workers is not None and args.dask not in (None, "local"):
        raise ValueError(
            f"--workers sizes this machine's pool or --dask local; with --dask {args.dask} the cluster's workers "
            "run the tasks (drop --workers)"
        )
    return args.workers, args.dask


def run_name(args: argparse.Namespace, name: str) -> str:
    """A command's folder name: ``name``, then ``-<preset>`` for a preset other than the default, then ``-quick``."""
    name = name if args.preset in (None, "default") else f"{name}-{args.preset}"
    return name if not args.quick else f"{name}-quick"


def out_folder(args: argparse.Namespace, name: str) -> Path:
    """``--out``, or ``data/runs/<run_name>``."""
    return Path(args.out) if args.out else Path("data") / "runs" / run_name(args, name)


def run_paths(args: argparse.Namespace, name: str) -> tuple[Path, Path]:
    recordings = Path(args.recordings) if args.recordings else Path("recordings") / run_name(args, name)
    return out_folder(args, name), recordings


class StopOnSignal:
    """SIGTERM and SIGINT ask the run to stop at its next safe point (after the search in progress)."""

    def __init__(self) -> None:
        self.signal: int | None = None

    def __enter__(self):
        self._previous = {sig: signal.signal(sig, self._handle) for sig in (signal.SIGTERM, signal.SIGINT)}
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)

    def _handle(self, signum, frame) -> None:
        if self.signal is not None:  # a second signal: stop now
            raise KeyboardInterrupt
        self.signal = signum

    def __call__(self) -> bool:
        return self.signal is not None


def cmd_reproduce(args: argparse.Namespace) -> int:
    from pistam.algorithm.loop import RunStopped
    from pistam.experiments.reproduce import reproduce

    workers, dask = engine_from_args(args)
    config = config_from_args(args)
    out, recordings = run_paths(args, "reproduce" if len(config.algorithms) > 1 else config.algorithms[0])
    started = time.perf_counter()
    with StopOnSignal() as stop:
        try:
            experiment = reproduce(
                config,
                out,
                recordings_dir=recordings,
                figures=not args.no_figures,
                progress=not args.no_progress,
                ladder=not args.no_ladder,
                workers=workers,
                dask=dask,
                resume=args.resume,
                overwrite=args.overwrite,
                should_stop=stop,
            )
        except RunStopped as stopped:
            name = signal.Signals(stop.signal).name if stop.signal else "a stop request"
            print(
                f"pistam: stopped by {name} at {stopped.algorithm} iteration {stopped.iteration} (not complete); "
                f"the completed iterations are in {out}/ (recordings marked partial). "
                f"Continue with the same command and --resume.",
                file=sys.stderr,
            )
            return 128 + (stop.signal or 0)
    iterations = experiment.tables["iterations"]
    print(
        iterations[
            ["algorithm", "iteration", "reward_mean", "reward_std", "success_rate", "expanded", "iteration_seconds"]
        ].to_string(index=False)
    )
    statements = out / "heatmap_statements.parquet"
    if statements.exists():
        import pandas as pd

        print("paper Sec. V-B heat-map statements on θ_N (cells where each holds):")
        print(pd.read_parquet(statements).to_string(index=False, float_format="%.2f"))
    if experiment.ladder is not None:
        from pistam.evaluation.ladder import format_ladder

        print("reference ladder (mean reward per step, handovers):")
        print(format_ladder(experiment.ladder))
    print(f"tables, datasets, θ, policies: {out}/")
    for name, path in experiment.figures.items():
        print(f"figure {name}: {path}")
    for name, path in experiment.recordings.items():
        print(f"recording {name}: {path}  (open with: rerun {path})")
    print(f"done in {time.perf_counter() - started:.0f} s")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from pistam import artifacts
    from pistam.config import Config
    from pistam.evaluation.ladder import REFERENCES, format_ladder, ladder

    workers, dask = engine_from_args(args)
    run = Path(args.run) if args.run else None
    if run is not None and not (run / "config.json").is_file():
        raise ValueError(f"{run} is not a run folder (no config.json); run `pistam reproduce` first")
    config = Config.load(run / "config.json") if run is not None else Config()
    if args.suite == "reality-gap":
        return evaluate_reality_gap(args, config, run, workers, dask)
    if args.trials is not None:
        config = config.replace(trials=args.trials)
    references = tuple(args.references.split(",")) if args.references else REFERENCES
    table = ladder(config, run, references=references, workers=workers, dask=dask)
    out = Path(args.out) if args.out else (run / "ladder.parquet" if run is not None else Path("ladder.parquet"))
    artifacts.write_parquet(table, out)
    print(format_ladder(table))
    print(f"ladder: {out}")
    return 0


def evaluate_reality_gap(args: argparse.Namespace, config, run: Path | None, workers, dask) -> int:
    from pistam import artifacts
    from pistam.env.perturbations import FACTORS
    from pistam.evaluation.reality_gap import REFERENCES, TRIALS, format_summary, reality_gap, summary
    from pistam.figures.reality_gap import write_reality_gap_figure

    references = tuple(r for r in args.references.split(",") if r) if args.references is not None else REFERENCES
    factors = tuple(args.factors.split(",")) if args.factors else FACTORS
    started = time.perf_counter()
    table = reality_gap(config, run, references=references, factors=factors, trials=args.trials or TRIALS,
                        workers=workers, dask=dask)  # fmt: skip
    default = run / "reality_gap.parquet" if run is not None else Path("reality_gap.parquet")
    out = Path(args.out) if args.out else default
    artifacts.write_parquet(table, out)
    reduced = summary(table)
    figure = write_reality_gap_figure(reduced, out.with_suffix(".png"))
    print("reality gap (mean reward per step, handovers), each factor alone and all realistic factors together:")
    print(format_summary(reduced))
    print(f"table: {out}")
    print(f"figure: {figure}")
    print(f"done in {time.perf_counter() - started:.0f} s")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from pistam.experiments.sweep import summary, sweep

    workers, dask = engine_from_args(args)
    config = base_config(args)
    seeds = ([0, 1] if args.quick else [0, 1, 2]) if args.seeds is None else parse_seeds(args.seeds)
    out = out_folder(args, "sweep")
    started = time.perf_counter()
    table = sweep(config, seeds, workers=workers, dask=dask, out_dir=out)
    print(f"final reward (π_{config.iterations}), handover rate and states expanded per setting, over seeds {seeds}:")
    print(summary(table).to_string(index=False, float_format="%.3f"))
    print(f"table: {out / 'sweep.parquet'}")
    print(f"figure: {out / 'sweep.png'}")
    print(f"done in {time.perf_counter() - started:.0f} s")
    return 0


def parse_seeds(text: str) -> list[int]:
    """``--seeds``: comma-separated whole numbers ≥ 0."""
    words = text.split(",")
    if not all(w.strip().isdigit() for w in words):
        raise ValueError(f"--seeds must be comma-separated whole numbers ≥ 0, e.g. 0,1,2; got {text!r}")
    return [int(w) for w in words]


def cmd_heldout(args: argparse.Namespace) -> int:
    from pistam.env.perturbations import FACTORS
    from pistam.experiments.heldout import TRIALS, heldout, report
    from pistam.seeds import DEVELOPMENT_SEEDS, HELD_OUT_SEEDS, HELD_OUT_TRIAL_SEED

    workers, dask = engine_from_args(args)
    config = base_config(args)
    flags = ("policy", "mirror", "latency_compensation", "sensor_filter", "theta_shrinkage", "prior", "policy_prior",
             "rollin_world")  # fmt: skip
    config = config.replace(**{k: getattr(args, k) for k in flags if getattr(args, k) is not None})
    default_seeds = DEVELOPMENT_SEEDS[:2] if args.development else HELD_OUT_SEEDS
    seeds = parse_seeds(args.seeds) if args.seeds else list(default_seeds)
    out = out_folder(args, "heldout-development" if args.development else "heldout")
    started = time.perf_counter()
    table, iterations = heldout(
        config,
        seeds,
        algorithms=tuple(args.algorithms.split(",")),
        factors=tuple(f for f in args.factors.split(",") if f) if args.factors is not None else FACTORS,
        levels=tuple(args.levels.split(",")),
        trials=args.trials or (2 if args.quick else TRIALS),
        trial_seed=config.trial_seed if args.development else HELD_OUT_TRIAL_SEED,
        workers=workers,
        dask=dask,
        out_dir=out,
    )
    print(report(table, iterations))
    print(f"tables: {out / 'heldout.parquet'}, {out / 'heldout_iterations.parquet'}; report: {out / 'heldout.md'}")
    print(f"done in {time.perf_counter() - started:.0f} s")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from pistam.experiments.reproduce import results_markdown

    print(results_markdown(args.run))
    return 0


def cmd_screenshot(args: argparse.Namespace) -> int:
    from pistam.recording.viewer import parse_time, screenshot

    time_point = parse_time(args.time) if args.time else None
    out = screenshot(args.recording, args.out, view=args.view, time_point=time_point, window=args.window)
    print(f"screenshot: {out}")
    return 0
