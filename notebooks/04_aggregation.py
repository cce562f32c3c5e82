# %% [markdown]
# # 4 · Aggregation with ρ de-duplication
#
# After each search, D ← D ∪ D_new (Sec. IV, step 3). The state space is continuous, so "previously seen"
# uses the ρ comparison: two states are the same when every feature differs by less than ρ action steps.
# Earlier rows that are the same state as a new one are removed, so no two near-identical states carry
# different labels — the newest label wins.

# %% tags=["parameters"]
import os

FAST = os.environ.get("PISTAM_FAST") == "1"
SEED = 0
SEARCHES = 3 if FAST else 10

# %%
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pandas as pd

from pistam.algorithm.aggregation import deduplicate
from pistam.algorithm.datasets import initial_dataset
from pistam.algorithm.loop import aggregate_search, epsilon_at, fit_models, search_state
from pistam.config import Config
from pistam.env import ACTION_NAMES, FEATURE_NAMES, FEATURE_SCALE, HandoverEnv
from pistam.env.simulator import HandoverSimulator
from pistam.uct.similarity import near_mask

config = Config.quick() if FAST else Config()
env = HandoverEnv()
d0 = initial_dataset(env, prior=config.prior, per_action=config.d0_per_action, walk=config.d0_walk, seed=SEED)
dataset = deduplicate(d0, feature_names=FEATURE_NAMES, scale=FEATURE_SCALE, rho=config.rho)
policy, theta = fit_models(dataset, config, 0)
print(f"D0: {len(d0)} pairs, {len(dataset)} after removing near-duplicates (ρ = {config.rho})")
print(f"ε_1 = {epsilon_at(config, 1)}")

# %% [markdown]
# ## Real search output, aggregated one search at a time
# The robot walks forward (`B-F`) between searches, so consecutive searches see overlapping states. The
# searches are iteration 1's, with θ0's legal actions (with a random D0, `prior = "random"`, ε_1 = 1 and every
# action is legal, as in the baseline's search; notebook 3 shows π-STAM's pruning). Which actions were legal does
# not matter here: aggregation sees only D_new.

# %%
sim = HandoverSimulator(env)
env.reset(seed=SEED)
log = []
for t in range(1, SEARCHES + 1):
    env.step(ACTION_NAMES.index("B-F") if t % 2 else ACTION_NAMES.index("B-N"))
    result = search_state(sim, config, "pistam", theta, iteration=1, t=t)
    before = len(dataset)
    dataset = aggregate_search(dataset, result, iteration=1, t=t, rho=config.rho)  # D ← aggregate(D, D_new, ρ)
    log.append(
        {
            "t": t,
            "D_new": len(result.actions),
            "labels": " ".join(ACTION_NAMES[a] for a in result.actions),
            "removed from D": before + len(result.actions) - len(dataset),
            "|D|": len(dataset),
        }
    )
pd.DataFrame(log)

# %% [markdown]
# ## The invariant: no two states within ρ carry different labels

# %%
x = dataset[list(FEATURE_NAMES)].to_numpy()
near = near_mask(x, x, scale=FEATURE_SCALE, rho=config.rho)
np.fill_diagonal(near, False)
labels = dataset["action"].to_numpy()
print(f"pairs within ρ: {near.sum() // 2}; with different labels: {(near & (labels[:, None] != labels)).sum() // 2}")
dataset.groupby("source")["action"].agg(["count", "nunique"])
