"""``pistam heldout``: the headline on seeds no setting was chosen on, clean and under the reality gap.

The defaults were chosen on the development seeds (``pistam.seeds.DEVELOPMENT_SEEDS``, trials from
``Config.trial_seed``). This trains each algorithm once per held-out training seed (``HELD_OUT_SEEDS``), without
recordings, and runs its final π greedily for ``trials`` trials from the held-out trial seeds
(``HELD_OUT_TRIAL_SEED`` + k) under every condition of ``pistam.evaluation.reality_gap.conditions``: clean, each
factor alone at each chosen level, all factors at the realistic level together. One task per (seed, algorithm),
longest first; each depends only on its seed, so the tables are the same for any number of workers.

    table, iterations = heldout(Config(), workers=2, out_dir="data/runs/heldout")

writes ``heldout.parquet`` (``COLUMNS``: one row per seed, algorithm, condition and trial),
``heldout_iterations.parquet`` (``ITERATION_COLUMNS``), ``heldout.json`` (the config's hash, the seeds, trials
and conditions) and ``heldout.md`` (``report``: interquartile means with 95 % stratified-bootstrap intervals over
seeds × trials, the probability that π-STAM's reward beats the baseline's, ties counting half, and each target of
the reality gap). The iteration table's rewards are the loop's own evaluation after every iteration, on the
config's trials (``Config.trial_seed``); only ``heldout.parquet`` holds held-out trials. The tables are written
once every task is done: a killed command leaves nothing behind and starts over.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from pistam import artifacts
from pistam.algorithm.evaluate import greedy
from pistam.algorithm.loop import run
from pistam.config import Config
from pistam.config_checks import ALGORITHMS
from pistam.env.perturbations import FACTORS
from pistam.evaluation.reality_gap import condition_value, conditions, perturbed_trials
from pistam.evaluation.statistics import (
    Estimate,
    probability_of_improvement_ci,
    ratio_of_means_ci,
    stratified_bootstrap_ci,
)
from pistam.experiments.runfolder import config_hash
from pistam.parallel import engine
from pistam.seeds import DEVELOPMENT_SEEDS, HELD_OUT_SEEDS, HELD_OUT_TRIAL_SEED

TRIALS = 20
"""Held-out trials per seed, algorithm and condition."""
BOOTSTRAP_SEED = 31
"""Seed of the report's bootstrap intervals (the same table gives the same report)."""
COLUMNS = ("seed", "algorithm", "factor", "level", "value", "trial", "trial_seed", "reward", "success", "steps")
ITERATION_COLUMNS = ("seed", "algorithm", "iteration", "reward_mean", "success_rate", "expanded", "iteration_seconds")
CONDITION_COLUMNS = ("algorithm", "factor", "level", "reward_iqm", "reward_low", "reward_high", "reward_mean",
                     "of_clean", "handovers", "seeds", "trials", "target_met")  # fmt: skip
KEEP, HANDOVERS = 0.9, 0.7
"""The reality gap's targets: under each realistic condition π-STAM keeps ≥ 0.9× its clean reward and
completes ≥ 70 % of the handovers (averaged over the seeds)."""
CLEAN_REWARD, CLEAN_HANDOVERS, EXPANSIONS = 0.75, 0.8, 0.35
"""The clean targets: π-STAM's π_N ≥ 0.75 with ≥ 80 % handovers, at ≤ 0.35× the baseline's expansions at
iteration N."""


def _task(config: Config, algorithm: str, suite: list, trials: int, trial_seed: int) -> tuple[list, list]:
    """Train ``algorithm`` on ``config`` in this process, then its π_N under every condition of ``suite``."""
    result = run(config, algorithm, progress=False, workers=1)
    iterations = [
        (config.seed, algorithm, int(r.iteration), float(r.reward_mean), float(r.success_rate), int(r.expanded),
         float(r.iteration_seconds))
        for r in result.iterations.itertuples()
    ]  # fmt: skip
    act, rows = greedy(result.policy), []
    for factor, level, perturbation in suite:
        value = condition_value(factor, perturbation)
        outcome = perturbed_trials(config, perturbation, lambda env, k: act, trials, trial_seed)
        for k, (reward, success, steps) in enumerate(outcome):
            rows.append((config.seed, algorithm, factor, level, value, k, trial_seed + k, float(reward),
                         bool(success), int(steps)))  # fmt: skip
    return iterations, rows


def heldout(
    config: Config,
    seeds: Sequence[int] = HELD_OUT_SEEDS,
    *,
    algorithms: Sequence[str] = ALGORITHMS,
    factors: tuple[str, ...] = FACTORS,
    levels: tuple[str, ...] = ("realistic",),
    trials: int = TRIALS,
    trial_seed: int = HELD_OUT_TRIAL_SEED,
    workers: int | None = None,
    dask: str | None = None,
    out_dir: str | Path | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The trial table (``COLUMNS``) and the iteration table (``ITERATION_COLUMNS``) of every (seed, algorithm)
    (module docstring), trials from Δ seeds ``trial_seed`` + k; with ``out_dir``, both tables and the report are
    written there, each atomically."""
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"heldout needs distinct seeds, got {list(seeds)}")
    unknown = [a for a in algorithms if a not in ALGORITHMS]
    if unknown or not algorithms:
        raise ValueError(f"algorithms must be names from {ALGORITHMS}, got {list(algorithms)}")
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials must be an int ≥ 1, got {trials!r}")
    suite = conditions(factors, levels)
    order = sorted(algorithms, key=lambda a: a != "baseline")  # the baseline's searches take longest: first
    tasks = [(config.replace(seed=s, record=False), a, suite, trials, trial_seed) for a in order for s in seeds]
    with engine(workers, dask) as pool:
        parts = pool.map(_task, tasks)
    iterations = pd.DataFrame([r for part, _ in parts for r in part], columns=list(ITERATION_COLUMNS))
    table = pd.DataFrame([r for _, part in parts for r in part], columns=list(COLUMNS))
    iterations = iterations.sort_values(["algorithm", "seed", "iteration"], kind="stable").reset_index(drop=True)
    table = table.sort_values(["algorithm", "seed"], kind="stable").reset_index(drop=True)
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        artifacts.write_parquet(table, out / "heldout.parquet")
        artifacts.write_parquet(iterations, out / "heldout_iterations.parquet")
        artifacts.write_text(report(table, iterations), out / "heldout.md")
        source = dict(config_hash=config_hash(config), seeds=list(seeds), trial_seed=trial_seed, trials=trials,
                      algorithms=list(algorithms), factors=list(factors), levels=list(levels))  # fmt: skip
        artifacts.write_text(json.dumps(source, indent=1) + "\n", out / "heldout.json")
    return table, iterations


def by_seed(table: pd.DataFrame, algorithm: str, factor: str, level: str) -> list[np.ndarray]:
    """The rewards of one algorithm under one condition, one array per seed (the bootstrap's strata)."""
    rows = table[(table["algorithm"] == algorithm) & (table["factor"] == factor) & (table["level"] == level)]
    return [g["reward"].to_numpy() for _, g in rows.groupby("seed", sort=True)]


def conditions_table(table: pd.DataFrame, *, rng: np.random.Generator | None = None) -> pd.DataFrame:
    """One row per algorithm and condition: the IQM of the rewards with its 95 % stratified-bootstrap interval
    (strata: seeds), the mean reward and its ratio to the clean mean, the handover rate, and whether π-STAM's
    realistic conditions meet ``KEEP`` and ``HANDOVERS``."""
    rng = np.random.default_rng(BOOTSTRAP_SEED) if rng is None else rng
    rows = []
    for (algorithm, factor, level), group in table.groupby(["algorithm", "factor", "level"], sort=False):
        estimate = stratified_bootstrap_ci(by_seed(table, algorithm, factor, level), rng=rng)
        clean = table[(table["algorithm"] == algorithm) & (table["factor"] == "clean")]["reward"].mean()
        mean, rate = float(group["reward"].mean()), float(group["success"].mean())
        met = (factor == "clean") or (mean >= KEEP * clean and rate >= HANDOVERS)
        rows.append((algorithm, factor, level, estimate.value, estimate.low, estimate.high, mean, mean / clean, rate,
                     group["seed"].nunique(), len(group), bool(met)))  # fmt: skip
    return pd.DataFrame(rows, columns=list(CONDITION_COLUMNS))


def headline(table: pd.DataFrame, iterations: pd.DataFrame, *, rng: np.random.Generator | None = None) -> dict:
    """The clean numbers of each algorithm (IQM [interval], mean, handovers, expansions at iteration N per search
    summed over seeds), P(π-STAM ≥ baseline) with its interval, and whether the clean targets are met."""
    rng = np.random.default_rng(BOOTSTRAP_SEED) if rng is None else rng
    last = iterations["iteration"].max()
    out: dict = {"iteration": int(last), "seeds": sorted(int(s) for s in table["seed"].unique())}
    for algorithm in dict.fromkeys(table["algorithm"]):
        clean = table[(table["algorithm"] == algorithm) & (table["factor"] == "clean")]
        final = iterations[(iterations["algorithm"] == algorithm) & (iterations["iteration"] == last)]
        out[algorithm] = dict(
            iqm=stratified_bootstrap_ci(by_seed(table, algorithm, "clean", "clean"), rng=rng),
            mean=float(clean["reward"].mean()),
            handovers=float(clean["success"].mean()),
            expanded=int(final["expanded"].sum()),
        )
    if "pistam" in out and "baseline" in out:
        x, y = by_seed(table, "pistam", "clean", "clean"), by_seed(table, "baseline", "clean", "clean")
        out["p_improvement"] = probability_of_improvement_ci(x, y, rng=rng)
        out["expansion_ratio"] = out["pistam"]["expanded"] / max(out["baseline"]["expanded"], 1)
        p = out["pistam"]
        out["clean_target_met"] = bool(p["mean"] >= CLEAN_REWARD and p["handovers"] >= CLEAN_HANDOVERS
                                       and out["expansion_ratio"] <= EXPANSIONS)  # fmt: skip
    return out


def of_clean_ci(table: pd.DataFrame, algorithm: str, factor: str, level: str, *,
                rng: np.random.Generator | None = None) -> Estimate:  # fmt: skip
    """A condition's mean reward over the clean mean with its 95 % stratified-bootstrap interval (strata: seeds),
    each trial paired with the same trial clean (``ratio_of_means_ci``)."""
    rng = np.random.default_rng(BOOTSTRAP_SEED) if rng is None else rng
    mine = table[table["algorithm"] == algorithm]
    perturbed = mine[(mine["factor"] == factor) & (mine["level"] == level)]
    clean = mine[mine["factor"] == "clean"]
    pairs = perturbed.merge(clean, on=["seed", "trial"], suffixes=("", "_clean"), validate="one_to_one")
    if len(pairs) != len(perturbed) or len(pairs) != len(clean):
        raise ValueError(f"{algorithm} {factor} {level}: its trials are not the clean trials of the same seeds")
    groups = [g.sort_values("trial") for _, g in pairs.groupby("seed", sort=True)]
    return ratio_of_means_ci([g["reward"].to_numpy() for g in groups],
                             [g["reward_clean"].to_numpy() for g in groups], rng=rng)  # fmt: skip


def misses(rows: pd.DataFrame, algorithm: str = "pistam", table: pd.DataFrame | None = None) -> str:
    """One line: how many of ``algorithm``'s perturbed conditions of ``rows`` (``conditions_table``) meet the
    targets, and each miss with its numbers, or when none is missed the one kept at the lowest × clean ratio (with
    ``table``, the trials: the × clean ratio's interval too)."""
    rows = rows[(rows["algorithm"] == algorithm) & (rows["factor"] != "clean")]
    missed = rows[~rows["target_met"]]

    def ratio(r) -> str:
        if table is None:
            return f"{r.of_clean:.3f}×"
        interval = of_clean_ci(table, algorithm, r.factor, r.level)
        return f"{r.of_clean:.3f}× [{interval.low:.3f}, {interval.high:.3f}]"

    named = "; ".join(f"{r.factor} {ratio(r)} and {r.handovers:.0%}" for r in missed.itertuples())
    met = f"{len(rows) - len(missed)} of {len(rows)} perturbed conditions"
    if named:
        tail = f"; missed: {named}."
    elif len(rows):
        closest = rows.loc[rows["of_clean"].idxmin()]
        tail = f"; the closest: {closest.factor} {ratio(closest)} and {closest.handovers:.0%}."
    else:
        tail = "."
    return f"{algorithm} meets ≥ {KEEP}× its clean reward with ≥ {HANDOVERS:.0%} handovers in {met}{tail}"


def report(table: pd.DataFrame, iterations: pd.DataFrame, *, conditions: bool = True) -> str:
    """The held-out results as markdown: the clean headline and the targets, then (``conditions``) every condition
    per algorithm."""
    head = headline(table, iterations)
    n, seeds = head["iteration"], ", ".join(str(s) for s in head["seeds"])
    trials = int(table.groupby(["algorithm", "seed", "factor", "level"]).size().max())
    first = int(table["trial_seed"].min())
    held = set(head["seeds"]) <= set(HELD_OUT_SEEDS) and first == HELD_OUT_TRIAL_SEED
    kind = "held-out " if held else "development " if set(head["seeds"]) <= set(DEVELOPMENT_SEEDS) else ""
    lines = [f"{(kind + 'training seeds').capitalize()} {seeds}; {trials} trials each from {kind}Δ seeds {first} on. "
             "IQM: interquartile mean of the trials' rewards, [95 % stratified-bootstrap interval, strata = seeds].",
             "", f"| algorithm | π_{n} reward IQM [95 % CI] | mean | handovers | states expanded at iteration {n}, "
             "summed over the seeds |",
             "|---|---|---|---|---|"]  # fmt: skip
    for algorithm in dict.fromkeys(table["algorithm"]):
        a = head[algorithm]
        lines.append(f"| {algorithm} | {a['iqm']} | {a['mean']:.3f} | {a['handovers']:.0%} | {a['expanded']} |")
    if "p_improvement" in head:
        lines += ["", f"P(π-STAM's reward > the baseline's, ties ½) = {head['p_improvement']}; π-STAM expands "
                  f"{head['expansion_ratio']:.2f}× the baseline's states at iteration {n}. Clean targets "
                  f"(≥ {CLEAN_REWARD}, ≥ {CLEAN_HANDOVERS:.0%}, ≤ {EXPANSIONS}×): "
                  f"{'met' if head['clean_target_met'] else 'missed'}."]  # fmt: skip
    perturbed = (table["factor"] != "clean").any()
    rows = conditions_table(table) if perturbed or conditions else None
    if perturbed:
        lines += ["", misses(rows, table=table)]
    if not conditions:
        return "\n".join(lines) + "\n"
    lines += ["", f"| algorithm | condition | level | reward IQM [95 % CI] | mean | × clean | handovers | "
              f"≥ {KEEP}× and ≥ {HANDOVERS:.0%} |", "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in rows.itertuples():
        met = "" if r.factor == "clean" else ("yes" if r.target_met else "**no**")
        interval = f"{r.reward_iqm:.3f} [{r.reward_low:.3f}, {r.reward_high:.3f}]"
        lines.append(f"| {r.algorithm} | {r.factor} | {r.level} | {interval} | {r.reward_mean:.3f} | "
                     f"{r.of_clean:.2f} | {r.handovers:.0%} | {met} |")  # fmt: skip
    return "\n".join(lines) + "\n"
