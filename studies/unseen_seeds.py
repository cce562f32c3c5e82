"""Which setting lets π-STAM complete the handover on training seeds it was not tuned on? Clean trials only.

The defaults were chosen on training seed 0 (and 0–5 for a few fields); on other seeds π-STAM's π_3 completes fewer
handovers. Each variant is ``Config()`` with the GMM π (``_table.GMM_POLICY``) and a few fields changed; it trains
π-STAM on development training seeds other than 0 and runs its π_N from the development trial seeds
(``Config.trial_seed`` + k), without perturbations (``pistam.experiments.heldout``). The held-out seeds are not touched
here.

    python studies/unseen_seeds.py [--seeds 1,2,3,4,5] [--trials 20] [--variants gmm,balanced] [--save]
        [--table NAME]  # a table beside the main one (variants added later)
        [--out DIR]     # each variant's tables under DIR/<variant>; a variant whose tables are there already,
                        # made by the same config, seeds and trials, is read back instead of run again
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import pandas as pd
from _table import BOOSTING_POLICY, GMM_POLICY, KAPPA_2_POLICY, development_seeds, save  # the same folder

from pistam.config import Config
from pistam.experiments.heldout import headline, heldout
from pistam.experiments.runfolder import config_hash

TITLE = "Handovers on unseen training seeds"
QUESTION = ("Which setting makes π-STAM's π_3 complete ≥ 80 % of the clean handovers, at a mean reward ≥ 0.75, "
            "on development training seeds other than seed 0?")  # fmt: skip
CONCLUSION = (
    "Three of them: gradient boosting (θ on the mirror images, π on D alone) with θ's shrinkage κ = 2 or 1 instead of"
    " 10 meets both at the same expansions, and so do scripted demonstrations as D0 on top of κ = 2, with the"
    " highest IQM of any variant (the default since); their intervals lie clear of the GMM's. κ = 1 completes the"
    " most handovers of any variant. With κ = 10 gradient boosting lifts the reward at the GMM's handover rate."
    " Partner-randomised roll-ins on top of the demonstrations complete fewer handovers. Making the actions θ has no"
    " mixture for always legal completes a few more handovers than κ = 10 at a lower mean and expands more states"
    " per search; eight afforded actions instead of six expand more and complete fewer; learning π from the near"
    " roll-ins lifts the IQM a little and completes fewer handovers; balanced label weights lower both. With every"
    " variant the rate swings from seed to seed."
)
CAPTION = "π-STAM's π_3 of each variant, clean: IQM [95 % stratified-bootstrap CI], mean, handovers, per seed"
VARIANTS = {
    "gmm": {},
    "balanced": {"class_weight": "balanced"},
    "hist_gradient_boosting": BOOSTING_POLICY,
    "delta_near": {"policy_data": "delta_near"},
    "hgb_inactive_legal": {**BOOSTING_POLICY, "epsilon_inactive": 1.0},
    "hgb_shrinkage_2": KAPPA_2_POLICY,
    "hgb_top_8": {**BOOSTING_POLICY, "afforded_top": 8},
    "hgb_shrinkage_1": {**BOOSTING_POLICY, "theta_shrinkage": 1.0},
    "hgb_demonstrations_partner": {**KAPPA_2_POLICY, "prior": "demonstrations", "rollin_world": "partner"},
    "hgb_demonstrations": {**KAPPA_2_POLICY, "prior": "demonstrations"},
}
"""Each variant's changes to ``Config(**GMM_POLICY)``."""


def _reused(folder: Path, config: Config, seeds: tuple[int, ...], trials: int) -> pd.DataFrame | None:
    """The trial and iteration tables under ``folder`` if they were made by this config, seeds and trials."""
    try:
        source = json.loads((folder / "heldout.json").read_text())
    except FileNotFoundError:
        return None
    same = dict(config_hash=config_hash(config), seeds=list(seeds), trial_seed=config.trial_seed, trials=trials,
                factors=[])  # fmt: skip
    if any(source.get(k) != v for k, v in same.items()):
        return None
    return pd.read_parquet(folder / "heldout.parquet"), pd.read_parquet(folder / "heldout_iterations.parquet")


def row(name: str, table: pd.DataFrame, iterations: pd.DataFrame) -> dict:
    """One variant's line: the clean headline of π-STAM and its handover rate per seed."""
    head = headline(table, iterations)["pistam"]
    per_seed = table.groupby("seed")["success"].mean()
    return dict(variant=name, iqm=head["iqm"].value, iqm_low=head["iqm"].low, iqm_high=head["iqm"].high,
                mean=head["mean"], handovers=head["handovers"], expanded=head["expanded"],
                per_seed=" ".join(f"{s}:{r:.0%}" for s, r in per_seed.items()),
                met=bool(head["mean"] >= 0.75 and head["handovers"] >= 0.8))  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1,2,3,4,5", help="development training seeds")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--variants", default=",".join(VARIANTS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", help="each variant's tables under OUT/<variant> (and read back from there)")
    parser.add_argument("--save", action="store_true", help="write data/studies/unseen_seeds.*")
    parser.add_argument("--table", default="main", help="the name of the table --save writes (default main)")
    args = parser.parse_args()
    seeds = tuple(int(s) for s in args.seeds.split(","))
    rows = []
    for name in args.variants.split(","):
        config = Config(**{**GMM_POLICY, **VARIANTS[name]})
        start = time.perf_counter()
        folder = None if args.out is None else Path(args.out) / name
        tables = None if folder is None else _reused(folder, config, seeds, args.trials)
        if tables is None:
            tables = heldout(config, seeds, algorithms=("pistam",), factors=(), trials=args.trials,
                             trial_seed=config.trial_seed, workers=args.workers, out_dir=folder)  # fmt: skip
        rows.append(row(name, *tables))
        print(f"{name}: {time.perf_counter() - start:.0f} s", rows[-1], flush=True)
    out = pd.DataFrame(rows)
    print(out.to_string(index=False))
    if args.save:
        seeds_text = development_seeds(args.seeds, args.trials)
        save("unseen_seeds", out, title=TITLE, question=QUESTION, conclusion=CONCLUSION, caption=CAPTION,
             table=args.table, seeds=seeds_text)  # fmt: skip


if __name__ == "__main__":
    main()
