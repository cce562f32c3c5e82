"""pistam: π-STAM (policy improvement with spatio-temporal affordances) and its all-legal baseline.

commands:
  reproduce   π-STAM and the baseline on a preset (default, or the paper's with --preset paper):
              tables, figures, recordings
  train       one algorithm (π-STAM or the baseline) on a preset or a config file
  evaluate    the reference ladder (random, stand-still, scripted, UCT as the controller) and every saved
              π_i of a run folder, on the run's trial seeds; writes ladder.parquet
  sweep       π-STAM over seeds and settings of ε (and a decaying ε), the baseline beside; writes
              sweep.parquet and sweep.png
  report      a run's results as the README's markdown tables
  screenshot  a recording in a headless Rerun viewer, saved as a PNG
  demo        one scripted handover episode

Run "pistam COMMAND --help" for a command's options.
"""

from __future__ import annotations

import argparse
import sys

from pistam import commands

DASK_HELP = (
    "run the tasks on Dask distributed: 'local' (a LocalCluster of --workers processes) or a scheduler's "
    "tcp://HOST:PORT"
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pistam", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--debug", action="store_true", help="show the full traceback of an error")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_run_commands(sub)
    _add_other_commands(sub)
    return parser


PRESET_HELP = (
    "the base config: default (the default run) or paper (every value the paper gives, pistam.config.Config.paper); "
    "--quick shrinks it, the flags below override it"
)


def _add_run_commands(sub) -> None:
    """The parsers of reproduce and train: the same flags (train adds --algorithm)."""
    from pistam.config import PRESETS
    from pistam.config_checks import ALGORITHMS, DATA_CHOICES, EPSILON_SCHEDULES, MIRRORS, POLICIES, PRIORS

    for name, helptext in (
        ("reproduce", "run π-STAM and the baseline on a preset; write tables, figures, recordings"),
        ("train", "run one algorithm (--algorithm) and write its tables, figures and recording"),
    ):
        p = sub.add_parser(name, help=helptext, description=helptext)
        p.add_argument("--preset", choices=PRESETS, help=PRESET_HELP + " (default: default)")
        p.add_argument("--quick", action="store_true", help="the preset shrunk to a few seconds per algorithm")
        p.add_argument("--config", help="a config JSON file (see pistam/config.py) instead of a preset")
        p.add_argument("--seed", type=int, help="root seed (default: the base config's, 0)")
        p.add_argument("--out", help="run folder (default data/runs/<name>)")
        p.add_argument("--recordings", help="folder for the .rrd files (default recordings/<name>)")
        p.add_argument("--prior", choices=PRIORS, help="the D0 prior")
        p.add_argument("--policy", choices=POLICIES, help="the classifier π (default: the base config's)")
        p.add_argument("--theta-data", choices=DATA_CHOICES, help="what θ is fitted on (default: the base config's)")
        p.add_argument(
            "--epsilon-inactive",
            type=float,
            metavar="P",
            help="ε for the actions θ has no mixture for (default: the base config's; none: the iteration's ε)",
        )
        p.add_argument(
            "--theta-shrinkage",
            type=float,
            metavar="K",
            help="pseudo-samples pulling θ's Gaussians to unit variance (default: the base config's; 0: Eq. 3)",
        )
        p.add_argument("--mirror", choices=MIRRORS, help="which models also learn D's mirror image")
        p.add_argument(
            "--epsilon-schedule", choices=EPSILON_SCHEDULES, help="ε over the iterations (constant is the paper's)"
        )
        p.add_argument(
            "--rollins-near",
            type=int,
            metavar="K",
            help="how many of θ's short roll-ins start near the ball (default: the base config's; 0: none)",
        )
        p.add_argument("--no-record", action="store_true", help="do not write Rerun recordings")
        p.add_argument("--no-figures", action="store_true", help="do not draw the figures")
        p.add_argument("--no-progress", action="store_true", help="no progress bars")
        p.add_argument("--no-ladder", action="store_true", help="do not evaluate the reference ladder")
        p.add_argument("--workers", type=int, help="processes for the searches and the ladder (default: all cores)")
        p.add_argument("--dask", metavar="ADDRESS", help=DASK_HELP)
        p.add_argument("--resume", action="store_true", help="continue the run in --out where it stopped")
        p.add_argument("--overwrite", action="store_true", help="replace whatever run --out holds")
        if name == "train":
            p.add_argument("--algorithm", choices=ALGORITHMS, default="pistam", help="which algorithm to run")
        p.set_defaults(func=commands.cmd_reproduce)


def _add_other_commands(sub) -> None:
    """The parsers of evaluate, sweep, heldout, report, screenshot and demo."""
    from pistam.config import PRESETS

    ev = sub.add_parser("evaluate", help="the reference ladder and every saved π_i of a run; writes ladder.parquet")
    ev.add_argument("--run", help="a run folder (default: references only, on the default config)")
    ev.add_argument(
        "--suite",
        choices=("ladder", "reality-gap"),
        default="ladder",
        help="the reference ladder, or the reality gap (the final π and references under perturbations)",
    )
    ev.add_argument(
        "--references",
        help="comma-separated subset of random,stand_still,scripted,uct,uct_theta "
        "(reality-gap: of random,stand_still,scripted,uct; default stand_still,scripted,uct; '' for none)",
    )
    ev.add_argument("--factors", help="reality-gap: comma-separated perturbation factors (default: all)")
    ev.add_argument("--trials", type=int, help="number of trials (default: the run's; reality-gap: 20)")
    ev.add_argument("--workers", type=int, help="processes for the trials (default: all cores)")
    ev.add_argument("--dask", metavar="ADDRESS", help=DASK_HELP)
    ev.add_argument(
        "--out",
        help="where to write the table (default RUN/ladder.parquet or RUN/reality_gap.parquet; "
        "the reality-gap figure goes beside it as .png)",
    )
    ev.set_defaults(func=commands.cmd_evaluate)
    sw = sub.add_parser("sweep", help="π-STAM over seeds × settings of ε, the baseline beside; table and figure")
    sw.add_argument("--preset", choices=PRESETS, help=PRESET_HELP + " (default: default)")
    sw.add_argument("--quick", action="store_true", help="the preset shrunk, two seeds (seconds per run)")
    sw.add_argument("--config", help="a config JSON file to sweep from (see pistam/config.py) instead of a preset")
    sw.add_argument("--seeds", help="comma-separated seeds (default 0,1,2; with --quick 0,1)")
    sw.add_argument("--out", help="folder for sweep.parquet and sweep.png (default data/runs/sweep[-quick])")
    sw.add_argument("--workers", type=int, help="processes, one run each (default: all cores)")
    sw.add_argument("--dask", metavar="ADDRESS", help=DASK_HELP)
    sw.set_defaults(func=commands.cmd_sweep)
    _add_heldout(sub, PRESETS)
    rep = sub.add_parser("report", help="print a reproduce run's results as the README's markdown tables")
    rep.add_argument("run", help="a run folder written by pistam reproduce")
    rep.set_defaults(func=commands.cmd_report)
    shot = sub.add_parser("screenshot", help="a PNG of a recording in a headless Rerun viewer (default blueprint)")
    shot.add_argument("recording", help="an .rrd file")
    shot.add_argument("out", help="the .png to write")
    shot.add_argument("--view", help="only this view of the blueprint (by name, e.g. scene or 'paper B-F')")
    shot.add_argument("--time", help="TIMELINE=VALUE, e.g. episode_step=20 (default: where the viewer opens)")
    shot.add_argument("--window", default="1920x1080", help="viewer window size, WIDTHxHEIGHT")
    shot.set_defaults(func=commands.cmd_screenshot)
    demo = sub.add_parser("demo", help="run one scripted handover episode and print its outcome")
    demo.add_argument("--seed", type=int, default=0)
    demo.set_defaults(func=commands.cmd_demo)


def _add_heldout(sub, presets) -> None:
    """The parser of heldout."""
    from pistam.config_checks import LATENCY_COMPENSATIONS, MIRRORS, POLICIES, PRIORS, ROLLIN_WORLDS, SENSOR_FILTERS

    ho = sub.add_parser("heldout", help="both algorithms on the held-out seeds, clean and under the realistic "
                        "perturbations; IQMs with bootstrap intervals")  # fmt: skip
    ho.add_argument("--preset", choices=presets, help=PRESET_HELP + " (default: default)")
    ho.add_argument("--quick", action="store_true", help="the preset shrunk, 2 trials (seconds per run)")
    ho.add_argument("--config", help="a config JSON file (see pistam/config.py) instead of a preset")
    ho.add_argument("--policy", choices=POLICIES, help="the classifier π (default: the base config's)")
    ho.add_argument("--mirror", choices=MIRRORS, help="which models also learn D's mirror image")
    ho.add_argument(
        "--theta-shrinkage",
        type=float,
        metavar="K",
        help="pseudo-samples pulling θ's Gaussians to unit variance (default: the base config's)",
    )
    ho.add_argument("--latency-compensation", choices=LATENCY_COMPENSATIONS,
                    help="how π meets late observations (pistam.env.odometry)")  # fmt: skip
    ho.add_argument("--sensor-filter", choices=SENSOR_FILTERS,
                    help="how π meets noisy sensors (pistam.env.estimator)")  # fmt: skip
    ho.add_argument("--prior", choices=PRIORS, help="D0 (default: the base config's)")
    ho.add_argument("--policy-prior", action=argparse.BooleanOptionalAction,
                    help="whether π keeps a prior D0's pairs (default: the base config's)")  # fmt: skip
    ho.add_argument("--rollin-world", choices=ROLLIN_WORLDS,
                    help="the world of the roll-ins and their searches (default: the base config's)")  # fmt: skip
    ho.add_argument("--seeds", help="comma-separated training seeds (default: pistam.seeds.HELD_OUT_SEEDS)")
    ho.add_argument("--development", action="store_true", help="the development seeds instead: training seeds 0,1 "
                    "and trials from the config's trial_seed (for choosing settings)")  # fmt: skip
    ho.add_argument("--algorithms", default="pistam,baseline", help="comma-separated (default pistam,baseline)")
    ho.add_argument("--factors", help="comma-separated perturbation factors (default: all; '' for clean only)")
    ho.add_argument("--levels", default="realistic", help="comma-separated of realistic,harsh (default realistic)")
    ho.add_argument("--trials", type=int, help="trials per seed and condition (default 20)")
    ho.add_argument("--out", help="folder for the tables and heldout.md (default data/runs/heldout)")
    ho.add_argument("--workers", type=int, help="processes, one (seed, algorithm) each (default: all cores)")
    ho.add_argument("--dask", metavar="ADDRESS", help=DASK_HELP)
    ho.set_defaults(func=commands.cmd_heldout)


USER_ERROR, INTERNAL_ERROR = 2, 3
"""Exit codes: a bad input or a machine that cannot do it (as argparse's own 2); an error inside pistam."""


def _user_errors() -> tuple[type[BaseException], ...]:
    """What a user's input or machine causes: a bad value (ValueError), a file or system error (OSError), and
    the project's own kinds, from the modules a command imported (others cannot have been raised)."""
    kinds = [ValueError, OSError]
    viewer = sys.modules.get("pistam.recording.viewer")
    if viewer is not None:
        kinds.append(viewer.ViewerUnavailable)
    return tuple(kinds)


def main(argv: list[str] | None = None) -> int:
    """Run a command. A user's error is one line ``pistam: error: …`` and exit code 2; an error inside pistam
    (any other exception) is one line ``pistam: internal error: …`` pointing to ``--debug`` and exit code 3.
    With ``--debug`` either is raised with its traceback."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except Exception as error:
        if args.debug:
            raise
        line = next(iter(str(error).splitlines()), "")
        if isinstance(error, _user_errors()):
            print(f"pistam: error: {line}", file=sys.stderr)
            return USER_ERROR
        print(f"pistam: internal error: {type(error).__name__}: {line} (a bug in pistam; run again with --debug "
              "for the traceback)", file=sys.stderr)  # fmt: skip
        return INTERNAL_ERROR


if __name__ == "__main__":
    sys.exit(main())
