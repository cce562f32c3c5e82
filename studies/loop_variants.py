"""Algorithm 1 under named settings, side by side: reward, handovers and expansions per iteration.

Each variant is ``Config`` with the GMM π (``_table.GMM_POLICY``, the π these variants were measured with) and a
few fields changed (``VARIANTS``, or ``--set k=v,...`` for one more); "default" is ``Config()`` itself. Each runs
π-STAM and the baseline (no recordings, figures or ladder) in its own process, under ``--out/<variant>/``, and the
table of every variant's ``iterations.parquet`` is printed and written to ``--out/variants.parquet``. The numbers
quoted in the README come from this script.

    python studies/loop_variants.py --variants default,paper --workers 2 [--seeds 0,1,2] [--out data/runs/variants]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd
from _table import GMM_POLICY  # the same folder
from joblib import Parallel, delayed

from pistam.config import Config, deviations
from pistam.experiments.reproduce import reproduce

THETA_WIDE = dict(
    rollin_lateral=0.25, rollins=12, rollins_wide=6, wide_steps=10, policy_data="delta", rollins_near=0, mirror="policy"
)
"""Six short roll-ins (10 steps) from ±25 cm beside the six from Δ, their pairs for θ alone, none from near the
ball, π alone on the mirror images (with "all-first": the previous defaults)."""
PREVIOUS_DEFAULT = dict(THETA_WIDE, epsilon_schedule="all-first")
"""The defaults before the near roll-ins and θ on the mirror images (named twice below: the README cites both)."""
NO_WIDE = dict(rollin_lateral=None)
"""Every roll-in from Δ: the settings measured before the wide roll-ins for θ existed."""

PAPER = {name: getattr(Config.paper(), name) for name in (*GMM_POLICY, *(row.field for row in deviations()))}
"""Every paper-literal choice at once: the fields where ``Config.paper()`` departs from ``Config()``, and those of
``GMM_POLICY`` (where the paper is silent, ``Config.paper()`` keeps the default)."""

VARIANTS: dict[str, dict] = {
    "default": {name: getattr(Config(), name) for name in GMM_POLICY},
    "gmm": {},
    "paper": PAPER,
    "ml-theta": dict(theta_shrinkage=0.0),
    "ml-theta-inactive-hgb": dict(theta_shrinkage=0.0, epsilon_inactive=1.0, policy="hist_gradient_boosting"),
    "eq2": dict(afforded_top=0, epsilon_schedule="constant"),
    "pi-rollin": dict(rollin_expert=0.0),
    "earlier": dict(rollin_expert=0.0, theta_data="all"),
    "earlier-hgb": dict(rollin_expert=0.0, theta_data="all", policy="hist_gradient_boosting"),
    "theta-all": dict(theta_data="all"),
    "theta-all-hgb": dict(theta_data="all", policy="hist_gradient_boosting"),
    "pi-rollin-hgb": dict(rollin_expert=0.0, policy="hist_gradient_boosting"),
    "policy-reg-0.1": dict(policy_reg_covar=0.1),
    "wide-0.15": dict(rollin_lateral=0.15),
    "wide-0.25": dict(rollin_lateral=0.25),
    "wide-0.15-hgb": dict(rollin_lateral=0.15, policy="hist_gradient_boosting"),
    "wide-0.25-hgb": dict(rollin_lateral=0.25, policy="hist_gradient_boosting"),
    "wide-2of6": dict(rollins_near=0, rollin_lateral=0.25, rollins=6, rollins_wide=2),
    "wide-2of8": dict(rollins_near=0, rollin_lateral=0.25, rollins=8, rollins_wide=2),
    "wide-4of8": dict(rollins_near=0, rollin_lateral=0.25, rollins=8, rollins_wide=4),
    "wide-2of8-both": dict(rollins_near=0, rollin_lateral=0.25, rollins=8, rollins_wide=2, mirror="both"),
    "wide-4of8-both": dict(rollins_near=0, rollin_lateral=0.25, rollins=8, rollins_wide=4, mirror="both"),
    "wide-0.25-both": dict(rollin_lateral=0.25, mirror="both"),
    "theta-wide-6x10": THETA_WIDE,
    "theta-wide-6x10-both": dict(THETA_WIDE, mirror="both"),
    "all-first": dict(epsilon_schedule="all-first"),
    "all-first-theta-wide": PREVIOUS_DEFAULT,
    "previous-default": PREVIOUS_DEFAULT,
    "near-2": dict(rollins=14, rollins_wide=8, rollins_near=2),
    "near-4": dict(rollins=16, rollins_wide=10, rollins_near=4),
    "near-4-both": dict(rollins=16, rollins_wide=10, rollins_near=4, mirror="both"),
    "near-4-wide-8": dict(rollins=18, rollins_wide=12, rollins_near=4),
    "hgb-mirror-theta": dict(policy="hist_gradient_boosting", mirror="theta"),
    "hgb-mirror-theta-inactive": dict(policy="hist_gradient_boosting", mirror="theta", epsilon_inactive=1.0),
    "all-first-hgb": dict(
        epsilon_schedule="all-first", policy="hist_gradient_boosting", epsilon_inactive=1.0, mirror="none"
    ),
    "rollins-10": dict(**NO_WIDE, rollins=10),
    "shrink-10-inactive": dict(theta_shrinkage=10.0, epsilon_inactive=1.0),
    "shrink-3": dict(theta_shrinkage=3.0),
    "shrink-30": dict(theta_shrinkage=30.0),
    "mirror-both": dict(mirror="both"),
    "mirror-theta": dict(mirror="theta"),
    "mirror-policy": dict(mirror="policy"),
    "no-mirror": dict(mirror="none"),
    "eq2-hgb": dict(afforded_top=0, epsilon_schedule="constant", policy="hist_gradient_boosting"),
    "paper-world": dict(present_reach=0.0),
    "random-rollouts": dict(rollout="random"),
    "final-average": dict(backup="final", value="average"),
    "raw-gmm": dict(policy="gmm-raw", theta_encoding="raw"),
    "all-data": dict(policy_data="all"),
    "one-rollin": dict(**NO_WIDE, rollins=1),
    "random_forest": dict(policy="random_forest"),
    "hist_gradient_boosting": dict(policy="hist_gradient_boosting"),
    "theta-searched": dict(theta_data="searched"),
    "theta-searched-rf": dict(theta_data="searched", policy="random_forest"),
    "theta-searched-hgb": dict(theta_data="searched", policy="hist_gradient_boosting"),
    "demonstrations": dict(prior="demonstrations"),
    "demonstrations-rf": dict(prior="demonstrations", policy="random_forest"),
    "balanced": dict(class_weight="balanced"),
    "balanced-rf": dict(class_weight="balanced", policy="random_forest"),
    "tolerance": dict(label_tolerance=0.01),
    "tolerance-rf": dict(label_tolerance=0.01, policy="random_forest"),
    "mixed": dict(rollin_expert=0.5),
    "mixed-rf": dict(rollin_expert=0.5, policy="random_forest"),
    "hgb-mixed": dict(policy="hist_gradient_boosting", rollin_expert=0.5),
    "mixed-balanced": dict(rollin_expert=0.5, class_weight="balanced"),
    "mixed-long": dict(**NO_WIDE, rollin_expert=0.5, rollins=3, rollin_steps=60),
    "expert-long": dict(**NO_WIDE, rollin_expert=1.0, rollins=3, rollin_steps=60),
    "top6": dict(afforded_top=6, epsilon=0.1),
    "top6-decay": dict(afforded_top=6, epsilon_schedule="decay"),
    "top4": dict(afforded_top=4, epsilon=0.15),
    "top8": dict(afforded_top=8),
    "top6-hgb": dict(afforded_top=6, epsilon=0.1, policy="hist_gradient_boosting"),
    "top6-decay-hgb": dict(afforded_top=6, epsilon_schedule="decay", policy="hist_gradient_boosting"),
    "decay-hgb": dict(epsilon_schedule="decay", policy="hist_gradient_boosting"),
    "decay-active": dict(epsilon_inactive=0.3),
    "decay-active-hgb": dict(epsilon_inactive=0.3, policy="hist_gradient_boosting"),
    "inactive-legal": dict(epsilon_inactive=1.0),
    "inactive-legal-hgb": dict(epsilon_inactive=1.0, policy="hist_gradient_boosting"),
    "joint": dict(affordance="joint"),
    "joint-rf": dict(affordance="joint", policy="random_forest"),
    "joint-hgb": dict(affordance="joint", policy="hist_gradient_boosting"),
    "joint-long": dict(**NO_WIDE, affordance="joint", rollins=3, rollin_steps=60),
    "long-rollins": dict(**NO_WIDE, rollins=3, rollin_steps=60),
    "long-rollins-rf": dict(**NO_WIDE, rollins=3, rollin_steps=60, policy="random_forest"),
}
"""The settings compared, each the changes to ``Config(**GMM_POLICY)``; "paper" is every paper-literal choice at
once (the README's previous results)."""


def run_variant(
    name: str, overrides: dict, out: Path, algorithms: tuple[str, ...], seed: int, workers: int | None = None
) -> pd.DataFrame:
    """One variant with one seed, its searches on ``workers`` processes (None: every core)."""
    config = Config(**GMM_POLICY, record=False, algorithms=algorithms, seed=seed).replace(**overrides)
    folder = out / (name if seed == 0 else f"{name}-seed{seed}")
    experiment = reproduce(config, folder, figures=False, progress=False, ladder=False, overwrite=True, workers=workers)
    trials = experiment.tables["trials"].groupby(["algorithm", "iteration"])["success"].sum().rename("handovers")
    table = experiment.tables["iterations"].join(trials, on=["algorithm", "iteration"])
    return table.assign(variant=name, seed=seed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", default="default,paper", help=f"comma-separated, from {list(VARIANTS)}")
    parser.add_argument("--set", help="one more variant 'custom': comma-separated field=JSON value pairs")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--algorithms", default="pistam,baseline", help="comma-separated: pistam and/or baseline")
    parser.add_argument("--seeds", default="0", help="comma-separated root seeds; each variant runs with each")
    parser.add_argument("--out", default="data/runs/variants")
    args = parser.parse_args()
    chosen = {name: VARIANTS[name] for name in args.variants.split(",") if name}
    if args.set:
        chosen["custom"] = {k: json.loads(v) for k, v in (pair.split("=", 1) for pair in args.set.split(","))}
    out = Path(args.out)
    algorithms = tuple(args.algorithms.split(","))
    seeds = [int(s) for s in args.seeds.split(",")]
    inner = 1 if args.workers > 1 else None  # several runs at once: each on one core, not a pool over all of them
    jobs = [delayed(run_variant)(n, o, out, algorithms, seed, inner) for seed in seeds for n, o in chosen.items()]
    frames = Parallel(n_jobs=args.workers)(jobs)
    table = pd.concat(frames, ignore_index=True)
    out.mkdir(parents=True, exist_ok=True)
    table.to_parquet(out / "variants.parquet", index=False)
    columns = ["variant", "seed", "algorithm", "iteration", "reward_mean", "handovers", "expanded", "iteration_seconds"]
    print(table[columns].to_string(index=False, float_format="%.3f"))
    last = table[table["iteration"] == table["iteration"].max()]
    summary = last.groupby(["variant", "algorithm"]).agg(
        seeds=("seed", "nunique"),
        reward_mean=("reward_mean", "mean"),
        reward_sd=("reward_mean", "std"),
        handovers_mean=("handovers", "mean"),
        handovers_min=("handovers", "min"),
    )
    print("final iteration over seeds:")
    print(summary.to_string(float_format="%.3f"))


if __name__ == "__main__":
    main()
