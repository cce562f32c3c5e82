"""Which factors make all realistic factors together cost what they cost?

Every factor alone at its realistic level leaves π-STAM's π_3 nearly its clean reward; all of them together take
more. This runs a trained run's last π of each algorithm and the scripted controller from the development trial
seeds (``Config.trial_seed`` + k) under all realistic factors, under all of them but one (for each factor), all but
one group (``pistam.env.perturbations.GROUPS``: sensing, acting, partner, start) and each group alone. A factor
whose removal gives back most of the loss is where training should look; a loss that no removal gives back is
spread over the factors. Nothing is trained: the run folder is read as it is (the held-out seeds are not touched).

    python studies/reality_gap_factors.py [RUN] [--trials 20] [--workers 2] [--save]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from _table import development_trials, save  # the same folder

from pistam.config import Config
from pistam.env.perturbations import FACTORS, GROUPS, Perturbation
from pistam.evaluation.reality_gap import reality_gap
from pistam.experiments.heldout import COLUMNS, conditions_table

TITLE = "Where all factors together lose their reward"
QUESTION = (
    "Under all realistic factors together, how much of the clean reward does each factor, and each group of"
    " factors, take: what comes back when it alone is left out?"
)
CONCLUSION = (
    "On the default run's trials π-STAM's π_3 keeps nearly its clean reward under all factors together, and"
    " leaving out a factor or a group raises it nowhere beyond the trials' spread; leaving out the turned start"
    " even lowers it, since each removal changes the trials themselves. The baseline's π_3 and the scripted"
    " controller lose more there, and leaving the sensing factors out gives back most of it; of single factors,"
    " latency gives back the most to the baseline's π_3, and the hand's drift, then latency, to the scripted"
    " controller. For those two each group alone costs less than all of them together. One training seed and"
    " twenty trials: the held-out seeds (docs/results.md) are where the reward under all factors together is"
    " measured."
)
CAPTION = "The run's last π of each algorithm and the scripted controller: IQM [95 % CI], mean, × clean, handovers"


def suite() -> list[tuple[str, str, Perturbation]]:
    """(condition, level, perturbation): clean, all, all but each factor, all but each group, each group alone."""

    def realistic(name: str, factors: tuple[str, ...]) -> tuple[str, str, Perturbation]:
        return (name, "realistic", Perturbation.at("realistic", factors))

    found = [("clean", "clean", Perturbation()), realistic("all", FACTORS)]
    found += [realistic(f"all but {f}", tuple(x for x in FACTORS if x != f)) for f in FACTORS]
    found += [realistic(f"all but {g}", tuple(x for x in FACTORS if x not in m)) for g, m in GROUPS.items()]
    found += [realistic(f"{g} alone", m) for g, m in GROUPS.items()]
    return found


def measure(run: Path, trials: int, workers: int) -> pd.DataFrame:
    """One row per controller, condition and trial (``heldout.COLUMNS``, the controller as the algorithm)."""
    config = Config.load(run / "config.json")
    table = reality_gap(config, run, references=("scripted",), suite=suite(), trials=trials, workers=workers)
    table = table.rename(columns={"seed": "trial_seed"}).assign(seed=config.seed, algorithm=table["controller"])
    return table[list(COLUMNS)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", nargs="?", default="data/runs/reproduce", type=Path, help="a trained run folder")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--save", action="store_true", help="write data/studies/reality_gap_factors.*")
    args = parser.parse_args()
    table = conditions_table(measure(args.run, args.trials, args.workers))
    out = table.rename(columns={"algorithm": "controller", "factor": "condition"}).drop(
        columns=["level", "seeds", "target_met"]
    )
    all_mean = out[out["condition"] == "all"].set_index("controller")["reward_mean"]
    out["given_back"] = out["reward_mean"] - out["controller"].map(all_mean)
    print(out.to_string(index=False))
    if args.save:
        seeds = f"the run's training seed ({args.run}/config.json), {development_trials(args.trials)}"
        save("reality_gap_factors", out, title=TITLE, question=QUESTION, conclusion=CONCLUSION, caption=CAPTION,
             seeds=seeds)  # fmt: skip


if __name__ == "__main__":
    main()
