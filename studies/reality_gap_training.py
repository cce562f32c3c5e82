"""Which training closes the reality gap? π-STAM trained with each robustness lever, on development seeds.

Each variant is ``Config()`` with the GMM π (``_table.GMM_POLICY``) and one setting changed (or all of them): DART-style
noise in the roll-ins (``rollin_noise``), randomised worlds per roll-in (``rollin_world``), noisy copies of π's pairs
(``augment_noise``) and latency pairs (``augment_latency``). Every variant trains π-STAM on the development training
seeds and runs its π_N from the development trial seeds (``Config.trial_seed`` + k) clean, under each factor alone at
its realistic level and under all of them together (``pistam.experiments.heldout``). The held-out seeds are not touched
here: the default is chosen on these numbers, and reported on those.

    python studies/reality_gap_training.py [--seeds 0,1] [--trials 20] [--variants default,augment_noise] [--save]
        [--table NAME]   # a table beside the main one (variants added later)
    python studies/reality_gap_training.py --references stand_still,scripted --trials 100 --save --table references
    python studies/reality_gap_training.py --references uct --clean-and-all --save --table references_uct

``--references`` runs controllers that need no training instead (``pistam.evaluation.reality_gap.REFERENCES``),
``--trials`` trials from the development trial seeds under the same conditions: how much of its clean reward a
controller that was never trained keeps, beside the variants.
"""

from __future__ import annotations

import argparse
import time

import pandas as pd
from _table import (  # the same folder
    BOOSTING_POLICY,
    GMM_POLICY,
    KAPPA_2_POLICY,
    development_seeds,
    development_trials,
    save,
)

from pistam.config import Config
from pistam.env.perturbations import FACTORS
from pistam.evaluation.reality_gap import reality_gap
from pistam.experiments.heldout import conditions_table, heldout

TITLE = "Which training closes the reality gap?"
QUESTION = ("Which of DART-style roll-in noise, randomised worlds and augmented training pairs keeps π-STAM's π_3 "
            "at ≥ 0.9× its clean reward with ≥ 70 % handovers at each realistic perturbation?")  # fmt: skip
CONCLUSION = (
    "With the GMM π no lever alone, nor the four together, meets the targets on the development seeds. DART-style"
    " roll-in noise makes π robust to the sensing noises, late commands and most start factors, but lowers its clean"
    " reward; randomised worlds, whole or the partner's alone, make it robust to the ball's height but collapse its"
    " clean handovers; noisy and latency-shifted copies of π's pairs lower both. A gradient-boosting π keeps more"
    " reward than the GMM under every factor but the angle noise and meets as many conditions. Those variants were"
    " measured without latency compensation, the later ones with it (the default), which meets one step of latency."
    " With gradient boosting and κ = 2, the ball held higher or lower and all factors together stay missed; scripted"
    " demonstrations as D0 meet every condition on seeds 2 to 5 and miss those two narrowly on seeds 0 and 1, and"
    " complete more clean handovers than with a random D0. Partner-randomised roll-ins on top of them meet every"
    " condition on all six seeds but complete fewer clean handovers, and with three roll-ins in four in that world"
    " they miss all factors together; without the demonstrations the partner's world"
    " (in every roll-in or in half of them) and the ball's height alone lower the clean handovers, and π on all of D"
    " lowers them everywhere. So the default takes the demonstrations and keeps the nominal world. DART-style roll-in"
    " noise on top of the demonstrations completed fewer clean handovers and missed all factors together. π learning"
    " from the demonstrations' pairs beside its searched ones (``policy_prior``), as θ does, completed more clean"
    " handovers than any other variant and met every condition, all factors together among them, on all six seeds;"
    " the default takes that too. The partner's world on top of it kept about the same reward under all factors"
    " together and completed fewer clean handovers. All factors together cost the scripted controller, which nobody"
    " trained, as much: it keeps nearly all of its clean reward under every factor alone and well under the target"
    " share with them all, completing fewer handovers than under any factor alone. UCT as the controller, searching"
    " the world it acts in from its true state, meets the target there: the reward is there for a controller that"
    " plans. The whole randomised world in the roll-ins on top of the demonstrations' pairs raised the reward under"
    " all factors together, with more handovers there, at about the same clean reward; the default takes that too."
    " Twelve roll-ins from Δ in the randomised worlds instead of six completed far fewer clean handovers, with a"
    " long tail of failed trials, and lowered the reward under all factors together. On top of the randomised"
    " worlds, DART-style roll-in noise lowered the clean reward and handovers and the reward under all factors"
    " together. Noisy copies of π's pairs made the gradient-boosting π fail outright: with unregularised leaves"
    " (``policy_l2`` at zero) pairs that repeat let a leaf's score grow without bound, π forgot its own pairs and"
    " nearly stood still. With its leaves regularised the copies kept the share of the clean reward under the ball's"
    " noise, but completed fewer clean handovers and lowered the reward under all factors together; regularised"
    " leaves alone kept the clean reward and lowered the reward and handovers under all factors together. Worlds"
    " drawn wider than the suite's (``rollin_world_scale`` above one) completed fewer clean handovers and lowered"
    " the reward and handovers under all factors together. Randomised worlds in half of the roll-ins, the nominal"
    " world in the others, completed fewer clean handovers and lowered the reward and handovers under all factors"
    " together. The default takes none of the five."
)
RANDOMISED = {**KAPPA_2_POLICY, "prior": "demonstrations", "policy_prior": True, "rollin_world": "randomised"}
"""``Config()``'s training (demonstrations as D0, π keeping their pairs, randomised roll-in worlds) on the
studies' base: what the later variants add one change to."""
CAPTION = "π-STAM's π_3 of each variant: clean, each factor alone at its realistic level, all together"
VARIANTS = {
    "default": {},
    "augment_noise": {"augment_noise": 2},
    "augment_latency": {"augment_latency": 1},
    "rollin_noise": {"rollin_noise": "realistic"},
    "rollin_world": {"rollin_world": "randomised"},
    "rollin_partner": {"rollin_world": "partner"},
    "all": {"augment_noise": 2, "augment_latency": 1, "rollin_noise": "realistic", "rollin_world": "randomised"},
    "hist_gradient_boosting": BOOSTING_POLICY,
    "hgb_shrinkage_2": KAPPA_2_POLICY,
    "hgb_partner": {**KAPPA_2_POLICY, "rollin_world": "partner"},
    "hgb_policy_all": {**KAPPA_2_POLICY, "policy_data": "all"},
    "hgb_demonstrations": {**KAPPA_2_POLICY, "prior": "demonstrations"},
    "hgb_ball_height": {**KAPPA_2_POLICY, "rollin_world": "ball_height"},
    "hgb_partner_half": {**KAPPA_2_POLICY, "rollin_world": "partner", "rollin_world_share": 0.5},
    "hgb_demonstrations_partner": {**KAPPA_2_POLICY, "prior": "demonstrations", "rollin_world": "partner"},
    "hgb_demonstrations_partner_3_4": {
        **KAPPA_2_POLICY,
        "prior": "demonstrations",
        "rollin_world": "partner",
        "rollin_world_share": 0.75,
    },
    "hgb_demonstrations_rollin_noise": {**KAPPA_2_POLICY, "prior": "demonstrations", "rollin_noise": "realistic"},
    "hgb_demonstrations_policy_prior": {**KAPPA_2_POLICY, "prior": "demonstrations", "policy_prior": True},
    "hgb_demonstrations_rollins_22": {**KAPPA_2_POLICY, "prior": "demonstrations", "rollins": 22},  # 12 from Δ
    "hgb_demonstrations_policy_prior_partner": {
        **KAPPA_2_POLICY,
        "prior": "demonstrations",
        "policy_prior": True,
        "rollin_world": "partner",
    },
    "hgb_demonstrations_policy_prior_randomised": RANDOMISED,  # Config()
    "hgb_demonstrations_policy_prior_randomised_rollins_22": {**RANDOMISED, "rollins": 22},  # 12 roll-ins from Δ
    "hgb_demonstrations_policy_prior_randomised_augment_noise": {**RANDOMISED, "augment_noise": 2},
    "hgb_demonstrations_policy_prior_randomised_augment_noise_l2": {**RANDOMISED, "augment_noise": 2, "policy_l2": 1.0},
    "hgb_demonstrations_policy_prior_randomised_l2": {**RANDOMISED, "policy_l2": 1.0},
    "hgb_demonstrations_policy_prior_randomised_wider": {**RANDOMISED, "rollin_world_scale": 1.5},
    "hgb_demonstrations_policy_prior_randomised_half": {**RANDOMISED, "rollin_world_share": 0.5},
    "hgb_demonstrations_policy_prior_randomised_dart": {**RANDOMISED, "rollin_noise": "realistic"},
    "hgb_demonstrations_partner_half": {
        **KAPPA_2_POLICY,
        "prior": "demonstrations",
        "rollin_world": "partner",
        "rollin_world_share": 0.5,
    },
}
"""Each variant's changes to ``Config(**GMM_POLICY)``."""


def references(names: tuple[str, ...], trials: int, workers: int, *, alone: bool = True) -> pd.DataFrame:
    """The variants' rows for controllers that are not trained (``names``), one "seed" each: clean, each factor
    alone (unless ``alone`` is False) and all together."""
    table = reality_gap(Config(), None, references=names, factors=FACTORS, levels=("realistic",) if alone else (),
                        trials=trials, workers=workers)  # fmt: skip
    rows = conditions_table(table.assign(algorithm=table["controller"], seed=0))
    return rows.rename(columns={"algorithm": "variant"}).assign(variant=lambda f: "reference " + f["variant"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0,1", help="development training seeds")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--variants", default=",".join(VARIANTS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", help="also write each variant's tables under OUT/<variant>")
    parser.add_argument("--save", action="store_true", help="write data/studies/reality_gap_training.*")
    parser.add_argument("--table", default="main", help="the name of the table --save writes (default main)")
    parser.add_argument("--references", help="comma-separated controllers that need no training, instead")
    parser.add_argument("--clean-and-all", action="store_true", help="with --references: no factor alone")
    args = parser.parse_args()
    if args.references:
        out = references(tuple(args.references.split(",")), args.trials, args.workers, alone=not args.clean_and_all)
        print(out.to_string(index=False), flush=True)
        seeds_text = f"{development_trials(args.trials)} (controllers not trained)"
    else:
        out = variants(args)
        seeds_text = development_seeds(args.seeds, args.trials)
    if args.save:
        save("reality_gap_training", out, title=TITLE, question=QUESTION, conclusion=CONCLUSION, caption=CAPTION,
             table=args.table, seeds=seeds_text)  # fmt: skip


def variants(args: argparse.Namespace) -> pd.DataFrame:
    """Each variant of ``args.variants`` trained on ``args.seeds`` and its π_N under every condition."""
    seeds = tuple(int(s) for s in args.seeds.split(","))
    frames = []
    for name in args.variants.split(","):
        config = Config(**{**GMM_POLICY, **VARIANTS[name]})
        start = time.perf_counter()
        table, _ = heldout(config, seeds, algorithms=("pistam",), trials=args.trials,
                                    trial_seed=config.trial_seed, workers=args.workers,
                                    out_dir=None if args.out is None else f"{args.out}/{name}")  # fmt: skip
        rows = conditions_table(table).drop(columns=["algorithm"])
        rows.insert(0, "variant", name)
        frames.append(rows)
        print(f"{name}: {time.perf_counter() - start:.0f} s", flush=True)
        print(rows.to_string(index=False), flush=True)
    return pd.concat(frames, ignore_index=True)


if __name__ == "__main__":
    main()
