# %% [markdown]
# # 3 · One UCT search, step by step
#
# At a roll-in state s_t, UCT runs H levels (Sec. IV, step 2; `Config.horizon`, the paper's 4). At each level
# every *legal* action of the level's root is expanded once, then a budget of simulations
# (`simulations_per_legal` per legal root action) selects by V + C·sqrt(log Σn / n) (Eq. 1) and rolls out to the
# end of the window; the chosen action a*_h is taken, and the pairs (s_{t+h−1}, a*_h) form D_new. π-STAM's legal
# actions come from the affordances of θ_{i-1} (Eq. 2, with ε_i); the baseline's are all 27.
#
# Where the paper leaves a choice, the default `Config()` makes its own (each a `Config` field, printed below):
# rollouts stand still (`rollout = "null"`; the paper's UCT rolls out at random), a simulation backs up the mean
# reward along its path after the edge (`backup = "mean"`; the paper's words are "the final reward"), an edge's
# V is the best back-up through it (`value = "best"`; UCT's is their average), and a*_h is the legal action of
# best V (`final_exploration = 0`; Eq. 1 read literally keeps C). At least the `afforded_top` most afforded
# actions are legal by affordance (0: Eq. 2 alone), and ε_i follows `epsilon_schedule`: "all-first" makes
# ε_1 = 1 when θ0 is fitted on random pairs (`prior = "random"`, the paper's D0), so at iteration 1 every action is
# legal and π-STAM's search is the baseline's; the default's θ0 is fitted on scripted demonstrations and prunes
# from iteration 1 on (ε_1 = ε). This notebook searches one state twice over: at iteration 1 with θ0, and with a θ that has
# learnt the task, θ_3 of the default run (`data/reference/theta_3.npz`), as an iteration i = 4 would use it
# (θ_{i-1} = θ_3, ε_4 = ε / 4): there π-STAM prunes.

# %% tags=["parameters"]
import os

FAST = os.environ.get("PISTAM_FAST") == "1"
SEED = 0
THETA_3 = "../data/reference/theta_3.npz"
ITERATION = 4  # the iteration θ_3 serves: θ_{i-1} of i = 4

# %%
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("RERUN_NOTEBOOK_ASSET", "inline")

import numpy as np
import pandas as pd

from pistam.algorithm.datasets import initial_dataset
from pistam.algorithm.loop import epsilon_at, fit_models, search_state
from pistam.config import Config
from pistam.env import ACTION_NAMES, HandoverEnv
from pistam.env.simulator import HandoverSimulator
from pistam.models.sta import Theta
from pistam.recording.blueprint import layout
from pistam.recording.observer import show_inline
from pistam.recording.oneoff import record_search
from pistam.uct.legal import REASON_NAMES

config = Config.quick() if FAST else Config()
env = HandoverEnv()
d0 = initial_dataset(env, prior=config.prior, per_action=config.d0_per_action, walk=config.d0_walk, seed=SEED)
policy, theta = fit_models(d0, config, 0)
theta_3 = Theta.load(THETA_3)
env.reset(seed=SEED)
sim = HandoverSimulator(env)
settings = {
    "H": config.horizon,
    "C (Eq. 1)": config.exploration,
    "C of the final choice": config.final_exploration,
    "simulations per legal action": config.simulations_per_legal,
    "rollout": config.rollout,
    "backup": config.backup,
    "value": config.value,
    "afforded_top": config.afforded_top,
    "ε": config.epsilon,
    "epsilon_schedule": config.epsilon_schedule,
    "ε_1": epsilon_at(config, 1),
    f"ε_{ITERATION}": epsilon_at(config, ITERATION),
    "ρ": config.rho,
}
pd.Series(settings, name="config").to_frame()

# %% [markdown]
# ## Iteration 1: θ0 and ε_1
# `search_state` builds the legal function — `legal_actions(log_affordances(θ, s), ε_i, rng, top=afforded_top)`
# for π-STAM, every action for the baseline — and calls `pistam.uct.search.search` with the config's settings;
# its random generator is `search_rng(seed, iteration, t)`, shared by UCT and the ε draws. With ε_1 = 1 (a
# random D0) every action is legal, so at the same state and (seed, i, t) π-STAM's search is the baseline's,
# expansion for expansion; with the default's demonstrations θ0 prunes already.

# %%
first_pistam = search_state(sim, config, "pistam", theta, iteration=1, t=1)
first_baseline = search_state(sim, config, "baseline", None, iteration=1, t=1)
print(f"iteration 1, expanded: pistam={first_pistam.expanded} baseline={first_baseline.expanded}")
print(f"the same D_new: {np.array_equal(first_pistam.actions, first_baseline.actions)}")

# %% [markdown]
# ## The π-STAM search with θ_3 (ε_4 = ε / 4)
# The same state, legal actions from θ_3: at each level's root the `afforded_top` most afforded actions (more
# where Eq. 2's ½ f_max is lower) are legal by affordance, and every other one by ε with probability ε_4.

# %%
pistam = search_state(sim, config, "pistam", theta_3, iteration=ITERATION, t=1, record_trace=True)
rows = []
for level in pistam.trace:
    legal = level.root_legal
    rows.append(
        {
            "h": level.level,
            "legal by affordance": [ACTION_NAMES[a] for a in np.flatnonzero(legal.reason == 1)],
            "legal by ε": len(np.flatnonzero(legal.reason == 2)),
            "expansions": len(level.expansions),
            "by reason": pd.Series([REASON_NAMES[e.reason] for e in level.expansions]).value_counts().to_dict(),
            "rollouts": len(level.rollouts),
            "a*_h": ACTION_NAMES[level.chosen_action],
            "V(a*_h)": level.root_values[level.chosen_action],
        }
    )
pd.DataFrame(rows)

# %% [markdown]
# The values and visit counts of the root's children at level 1 (NaN: not legal, never simulated).

# %%
first = pistam.trace[0]
pd.DataFrame(
    {
        "action": ACTION_NAMES,
        "legal": first.root_legal.mask,
        "reason": [REASON_NAMES[r] for r in first.root_legal.reason],
        "n(s,a)": first.root_counts,
        "V": first.root_values,
    }
).sort_values("V", ascending=False).head(10)

# %% [markdown]
# ## The same search with every action legal (the baseline)
# The same state and the same (seed, i, t): only the legal sets differ. π-STAM expands fewer states.

# %%
baseline = search_state(sim, config, "baseline", None, iteration=ITERATION, t=1, record_trace=True)
expanded = {"pistam": pistam.n_expanded, "baseline": baseline.n_expanded}
print(f"iteration {ITERATION}, expanded: pistam={expanded['pistam']} baseline={expanded['baseline']}")
pd.DataFrame(
    {
        "π-STAM": {
            **pistam.expanded,
            "rollout steps": pistam.rollout_steps,
            "simulations": pistam.simulations,
            "seconds": pistam.seconds,
            "D_new": " ".join(ACTION_NAMES[a] for a in pistam.actions),
        },
        "baseline": {
            **baseline.expanded,
            "rollout steps": baseline.rollout_steps,
            "simulations": baseline.simulations,
            "seconds": baseline.seconds,
            "D_new": " ".join(ACTION_NAMES[a] for a in baseline.actions),
        },
    }
)

# %% [markdown]
# Both searches — every node's legal mask, every expansion coloured by why it was legal, every rollout path
# and a*_h — are in one recording per algorithm.

# %%
paths = {}
for name, result in (("pistam", pistam), ("baseline", baseline)):
    path = f"../recordings/notebooks/03_uct_search_{name}.rrd"
    paths[name] = record_search(path, config=config, env=env, algorithm=name, result=result, iteration=ITERATION)

# %% [markdown]
# The π-STAM search in the viewer: the tree and a*_h in the 3D scene; the level roots' log f − log λ, legal
# reasons and values as bar charts (pick the `uct_level` timeline to step through the levels h).
# The viewer below gets its data only while its cell runs: a notebook opened without running it shows an empty
# widget (the notebooks are committed without outputs). Run the cell, or open the recording with
# `.venv/bin/rerun recordings/notebooks/03_uct_search_pistam.rrd`.

# %%
show_inline(paths["pistam"], blueprint=layout("scene", "bars"))
