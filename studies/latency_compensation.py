"""Does rolling a late observation forward with the robot's own commands close the latency gap?

One step of latency (the realistic level) costs every controller that acts on what it sees, the hand-written one
too; no training lever of ``reality_gap_training`` closed it. ``Config.latency_compensation = "odometry"``
(``pistam.env.odometry``) predicts the present from the late observation and the commands sent since. It changes
nothing where there is no latency, so training is the same: this trains π-STAM once per development training
seed and runs its π_N and the scripted controller from the development trial seeds (``Config.trial_seed`` + k)
clean, under latency at its realistic and harsh levels and under all realistic factors together, with each
compensation. The held-out seeds are not touched here.

    python studies/latency_compensation.py [--seeds 0,1] [--trials 20] [--save]
        [--trial-table FILE]   # the trial rows: read from FILE when it holds these seeds and trials, else written
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd
from _table import GMM_POLICY, development_seeds, save  # the same folder

from pistam.algorithm.evaluate import greedy
from pistam.algorithm.loop import run
from pistam.config import Config
from pistam.config_checks import LATENCY_COMPENSATIONS
from pistam.env.perturbations import FACTORS, Perturbation
from pistam.env.scripted import scripted_action
from pistam.evaluation.reality_gap import perturbed_trials
from pistam.experiments.heldout import COLUMNS, conditions_table

TITLE = "Latency compensation"
QUESTION = (
    "Does rolling a late observation forward with the commands sent since keep π-STAM's π_3 at ≥ 0.9× "
    "its clean reward with ≥ 70 % handovers under one step of latency, and under all realistic factors?"
)
CONCLUSION = (
    "Yes for one step of latency, the realistic level: rolling the late observation forward with the commands sent"
    " since brings π-STAM's π_3 and the scripted controller back to about their clean reward and handovers, and"
    " under three steps they keep most of their reward. Without latency it changes nothing, so it is the default"
    " (``Config.paper()`` keeps none). All realistic factors together stay missed: the compensation closes part"
    " of that gap, and what is left comes from the other factors acting at once."
)
CAPTION = "π-STAM's π_3 and the scripted controller with each latency compensation: IQM [95 % CI], mean, handovers"
SUITE = (
    ("clean", "clean", Perturbation()),
    ("latency", "realistic", Perturbation.at("realistic", ("latency",))),
    ("latency", "harsh", Perturbation.at("harsh", ("latency",))),
    ("all", "realistic", Perturbation.at("realistic", FACTORS)),
)
"""The conditions: clean, latency alone at both levels, every factor at its realistic level."""


def trial_rows(config: Config, seed: int, controllers: dict, trials: int, field: str = "latency_compensation",
               values: tuple = LATENCY_COMPENSATIONS, suite: tuple = SUITE) -> list[tuple]:  # fmt: skip
    """One row per controller, setting of ``field``, condition of ``suite`` and trial (``heldout.COLUMNS``,
    "controller/setting" as the algorithm)."""
    rows = []
    for name, act in controllers.items():
        for value in values:
            setting = config.replace(**{field: value})
            for factor, level, perturbation in suite:
                act_for = lambda env, k, act=act: act  # noqa: E731 (the same controller every trial)
                outcome = perturbed_trials(setting, perturbation, act_for, trials, config.trial_seed)
                rows += [(seed, f"{name}/{value}", factor, level, float("nan"), k, config.trial_seed + k,
                          float(reward), bool(success), int(steps))
                         for k, (reward, success, steps) in enumerate(outcome)]  # fmt: skip
    return rows


def measure(seeds: list[int], trials: int, base: dict = GMM_POLICY, **settings) -> list[tuple]:
    """Train π-STAM on each seed (the config ``base``), then the trial rows (``trial_rows`` with ``settings``)
    of its π_N and of the scripted controller."""
    rows = []
    for seed in seeds:
        start = time.perf_counter()
        config = Config(**base, seed=seed, record=False)
        policy = run(config, "pistam", progress=False, workers=1).policy
        controllers = {"pistam π_3": greedy(policy), "scripted": scripted_action}
        rows += trial_rows(config, seed, controllers, trials, **settings)
        print(f"seed {seed}: {time.perf_counter() - start:.0f} s", flush=True)
    return rows


def _read(path: Path | None, seeds: list[int], trials: int) -> pd.DataFrame | None:
    """The trial rows in ``path`` if they are of these seeds and this many trials."""
    if path is None or not path.exists():
        return None
    table = pd.read_parquet(path)
    fits = sorted(table["seed"].unique().tolist()) == sorted(seeds) and table["trial"].max() + 1 == trials
    return table if fits else None


def parser(doc: str, slug: str) -> argparse.ArgumentParser:
    """The command line of a study of a controller-side setting (this one and ``sensor_filter``)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--seeds", default="0,1", help="development training seeds")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--save", action="store_true", help=f"write data/studies/{slug}.*")
    parser.add_argument("--trial-table", type=Path, help="a parquet file of the trial rows (read back if it fits)")
    return parser


def settings_table(args: argparse.Namespace, column: str, **settings) -> pd.DataFrame:
    """The conditions table (``heldout.conditions_table``) of ``measure(seeds, trials, **settings)``, read back
    from ``--trial-table`` when it fits, the setting in its own ``column``."""
    seeds = [int(s) for s in args.seeds.split(",")]
    table = _read(args.trial_table, seeds, args.trials)
    if table is None:
        table = pd.DataFrame(measure(seeds, args.trials, **settings), columns=list(COLUMNS))
        if args.trial_table is not None:
            table.to_parquet(args.trial_table)
    out = conditions_table(table).rename(columns={"algorithm": "controller"})
    out.insert(1, column, out["controller"].str.split("/").str[1])
    out["controller"] = out["controller"].str.split("/").str[0]
    return out


def study_main(doc: str, slug: str, column: str, texts: dict[str, str], **settings) -> None:
    """A controller-side study's command: its rows measured (or read back), its table printed and, with
    ``--save``, written with ``texts`` (title, question, conclusion, caption) as ``data/studies/<slug>.*``."""
    args = parser(doc, slug).parse_args()
    out = settings_table(args, column, **settings)
    print(out.to_string(index=False))
    if args.save:
        save(slug, out, **texts, seeds=development_seeds(args.seeds, args.trials))


def main() -> None:
    texts = dict(title=TITLE, question=QUESTION, conclusion=CONCLUSION, caption=CAPTION)
    study_main(__doc__, "latency-compensation", "compensation", texts)


if __name__ == "__main__":
    main()
