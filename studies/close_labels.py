"""Why does π-STAM's π_N close the hand less often than the baseline's, with the same classifier?

Clean handovers are where π-STAM trails the baseline on the held-out seeds, and its failed trials end with a hand next
to the ball, open. This trains both algorithms with the gradient-boosting π (``_table.BOOSTING_POLICY``: the classifier
with the highest reward on the held-out seeds, where π-STAM's handovers trail the baseline's most) on development
training seeds and measures two things:

- ``labels``: the searched pairs of D at states where closing a hand could complete the handover (a grasp point
  within ``GRASP_RADIUS`` of the ball, both hands open, the partner looking), per algorithm and iteration: how many
  are labelled with a close, and, for π-STAM, at how many the nearer hand's close was legal by affordance under
  θ_{i-1} (Eq. 2 with ``afforded_top``, no ε) or θ_{i-1} had no mixture for it at all;
- ``trials``: π_N from the development trial seeds, at every visited state of that kind where closing the nearer
  hand does complete the handover (tried from a snapshot, then restored): how often π_N closes it.

    python studies/close_labels.py [--seeds 4] [--trials 20] [--workers 2] [--runs DIR] [--save]
        # --runs: each run under DIR/seed<S>/<algorithm>/ (read back when it was made by the same config)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from _table import BOOSTING_POLICY, development_seeds, save  # the same folder

from pistam.algorithm.evaluate import greedy
from pistam.algorithm.loop import run
from pistam.algorithm.results import read_iterations
from pistam.config import Config
from pistam.env.actions import action_index
from pistam.env.features import FEATURE_INDEX, FEATURE_NAMES
from pistam.env.reward import GRASP_RADIUS
from pistam.experiments.runfolder import config_hash
from pistam.models.sta import Theta, legal_actions, log_affordances
from pistam.uct.legal import REASON_AFFORDANCE

TITLE = "Closing the hand at the ball"
QUESTION = (
    "Why does π-STAM's π_N close the hand next to the ball less often than the baseline's, with the same classifier?"
)
CONCLUSION = (
    "Because its searches seldom could. At the searched states where a close could complete the handover, the"
    " baseline labels most with a close and π-STAM a minority; π-STAM labels a close almost wherever θ_{i-1} affords"
    " it and seldom elsewhere, and θ_{i-1} affords it at few of them: no state searched in iteration 1 is one of"
    " them, so θ_1 has no mixture for either close, and θ_2 ranks the nearer hand's close below the afforded set at"
    " most. π_N learns that majority: at trial states where closing would complete the handover, the baseline's"
    " π_N closes at most and π-STAM's at a minority, moving the arm instead."
)
CAPTION = "Searched pairs where a close could complete the handover, per algorithm and iteration, and their labels"
TRIALS_CAPTION = "π_N's trials: states where closing the nearer hand completes the handover, and what π_N does there"
CLOSE = {"l": action_index("LH-C"), "r": action_index("RH-C")}
"""The close action of each hand."""


def closable(states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(mask, close)`` for states ``(n, D)``: a grasp point within ``GRASP_RADIUS`` of the ball, both hands open and
    the partner looking; the nearer hand's close action at each."""
    left = states[:, FEATURE_INDEX["lhand_ball_dist"]]
    right = states[:, FEATURE_INDEX["rhand_ball_dist"]]
    open_hands = (states[:, FEATURE_INDEX["lhand_closed"]] < 0.5) & (states[:, FEATURE_INDEX["rhand_closed"]] < 0.5)
    mask = (np.minimum(left, right) < GRASP_RADIUS) & open_hands & (states[:, FEATURE_INDEX["attention"]] > 0.5)
    return mask, np.where(left < right, CLOSE["l"], CLOSE["r"])


def afforded(theta: Theta, states: np.ndarray, actions: np.ndarray, top: int) -> tuple[np.ndarray, np.ndarray]:
    """``(legal, inactive)``: whether each ``actions[k]`` is legal by affordance at ``states[k]`` (Eq. 2 with ``top``,
    no ε) and whether θ has no mixture for it."""
    if not len(states):
        return np.zeros(0, dtype=bool), np.zeros(0, dtype=bool)
    log_f = log_affordances(theta, states)
    rng = np.random.default_rng(0)  # ε = 0 draws nothing that matters
    legal = [legal_actions(row, epsilon=0.0, rng=rng, top=top).reason[a] == REASON_AFFORDANCE
             for row, a in zip(log_f, actions, strict=True)]  # fmt: skip
    return np.array(legal, dtype=bool), np.isneginf(log_f[np.arange(len(actions)), actions])


def trained(config: Config, algorithm: str, folder: Path | None, workers: int) -> Path:
    """The run folder of ``algorithm`` on ``config`` (trained there unless a run of the same config is)."""
    stamp = None if folder is None else folder / "config_hash"
    if stamp is not None and stamp.exists() and stamp.read_text() == config_hash(config):
        last = folder / algorithm / f"iteration_{config.iterations:02d}"
        if (last / "dataset.parquet").exists():
            return folder
    if folder is None:
        raise ValueError("--runs is needed: the labels are read from each iteration's files")
    run(config, algorithm, out_dir=folder, progress=False, workers=workers)
    stamp.write_text(config_hash(config))
    return folder


def label_rows(config: Config, folder: Path, algorithm: str) -> list[dict]:
    """One row per searched iteration: the closable states of D it labelled, and how."""
    dataset = pd.read_parquet(folder / algorithm / f"iteration_{config.iterations:02d}" / "dataset.parquet")
    searched = dataset[dataset["source"] == "uct"]
    rows = []
    for i in range(1, config.iterations + 1):
        part = searched[searched["iteration"] == i]
        states = part.loc[:, list(FEATURE_NAMES)].to_numpy(dtype=np.float64)
        mask, close = closable(states)
        labels = part["action"].to_numpy()[mask]
        closes = np.isin(labels, list(CLOSE.values()))
        row = dict(algorithm=algorithm, seed=config.seed, iteration=i, closable=int(mask.sum()),
                   labelled_close=int(closes.sum()))  # fmt: skip
        if algorithm == "pistam":
            theta = Theta.load(folder / algorithm / f"iteration_{i - 1:02d}" / "theta.npz")
            legal, inactive = afforded(theta, states[mask], close[mask], config.afforded_top)
            row.update(close_afforded=int(legal.sum()), close_inactive=int(inactive.sum()),
                       close_when_afforded=int((closes & legal).sum()),
                       close_when_not=int((closes & ~legal).sum()))  # fmt: skip
        rows.append(row)
    return rows


def trial_row(config: Config, folder: Path, algorithm: str, trials: int) -> dict:
    """π_N's trials: handovers, the states where closing the nearer hand completes the handover, π_N's closes there."""
    _, policy, _, _ = read_iterations(folder / algorithm, config.iterations + 1)
    act, env = greedy(policy), config.make_env()
    counts = dict(handovers=0, closing_completes=0, pi_closes=0)
    for k in range(trials):
        obs, _ = env.reset(seed=config.trial_seed + k)
        for _ in range(config.trial_steps):
            action = act(obs)
            mask, close = closable(obs[None, :])
            if mask[0]:
                snapshot = env.get_state()
                completes = env.step(int(close[0]))[4]["success"]
                env.set_state(snapshot)
                counts["closing_completes"] += int(completes)
                counts["pi_closes"] += int(completes and action == close[0])
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                counts["handovers"] += int(info["success"])
                break
    env.close()
    return dict(algorithm=algorithm, seed=config.seed, trials=trials, **counts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="4", help="development training seeds")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--runs", required=True, help="the run folders: DIR/seed<S>/<algorithm>/")
    parser.add_argument("--save", action="store_true", help="write data/studies/close_labels.*")
    args = parser.parse_args()
    labels, trials = [], []
    for seed in (int(s) for s in args.seeds.split(",")):
        config = Config(**BOOSTING_POLICY, seed=seed, record=False)
        folder = Path(args.runs) / f"seed{seed}"
        folder.mkdir(parents=True, exist_ok=True)
        for algorithm in ("pistam", "baseline"):
            trained(config, algorithm, folder, args.workers)
            labels += label_rows(config, folder, algorithm)
            trials.append(trial_row(config, folder, algorithm, args.trials))
    labels, trials = pd.DataFrame(labels).convert_dtypes(), pd.DataFrame(trials)  # the baseline's θ columns: <NA>
    print(labels.to_string(index=False), trials.to_string(index=False), sep="\n\n")
    if args.save:
        seeds = development_seeds(args.seeds, args.trials)
        common = dict(title=TITLE, question=QUESTION, conclusion=CONCLUSION, seeds=seeds)
        save("close_labels", labels, caption=CAPTION, **common)
        save("close_labels", trials, caption=TRIALS_CAPTION, table="trials", **common)


if __name__ == "__main__":
    main()
