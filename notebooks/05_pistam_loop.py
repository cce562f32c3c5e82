# %% [markdown]
# # 5 · The π-STAM loop against the baseline
#
# Algorithm 1: train π0 and θ0 on D0; for i = 1…N roll in π̃_{i−1} for T steps, search with UCT at each
# state, aggregate, refit π_i and θ_i. The baseline is the same function with every action legal. After
# every iteration both are evaluated on the same `Config.trials` trials (10 by default).
#
# The roll-in π̃_{i−1} is DAgger's mixture, which Algorithm 1 names without giving its weight: each step
# takes π_{i−1}'s action, sampled from its class posterior, or, with probability β = `Config.rollin_expert`,
# the search's a*_1 at the previous state (0 is π_{i−1} alone), so the roll-ins reach the states the search
# leads to. θ_i learns from D and from the mirror image of each of its pairs (`Config.mirror = "theta"`: the
# world is left–right symmetric, `pistam.env.mirror`), so a right-hand close next to the ball also teaches the
# left-hand one; `"none"` is the paper's. Each iteration has six roll-ins from Δ and ten short ones
# (`wide_steps` steps) whose pairs only θ learns from: six from starts up to 25 cm to the side and four from
# near the ball, head at rest (`Config.rollins`, `rollin_lateral`, `rollins_wide`, `rollins_near`,
# `wide_steps`, `policy_data = "delta"`): the affordance maps then cover the cells beside and close to the
# ball, while π learns where the trials start. Each roll-in, and every search along it, runs in a world of its
# own: masses, actuators, friction, the partner and the start drawn at realistic levels (`Config.rollin_world
# = "randomised"`, domain randomisation; `"nominal"` is the paper's), so π also learns what a real robot meets.
# θ_0 is fitted on D0, the scripted controller's example episodes
# (`prior = "demonstrations"`), which π keeps learning from beside its searched pairs (`policy_prior`), as θ
# does; so θ decides from the first iteration on, with ε_i = ε / i, and π-STAM expands
# fewer states than the baseline. With the paper's random D0 (`prior = "random"`) π-STAM's first iteration
# expands every action (ε_1 = 1, `Config.epsilon_schedule = "all-first"`) and is the baseline's, to the bit.
# (In fast mode, `Config.quick()`, there is one roll-in from Δ per iteration.)

# %% tags=["parameters"]
import os

FAST = os.environ.get("PISTAM_FAST") == "1"
SEED = 0

# %%
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("RERUN_NOTEBOOK_ASSET", "inline")

from pathlib import Path

import pandas as pd

from pistam.algorithm.datasets import config_dataset
from pistam.config import Config
from pistam.experiments.reproduce import run_recorded
from pistam.recording.observer import show_inline

config = Config.quick(seed=SEED) if FAST else Config(seed=SEED, rollin_steps=10)  # recording is on by default
d0 = config_dataset(config)
print(config)

# %%
recordings = Path("../recordings/notebooks")
results = run_recorded(config, recordings, d0=d0, prefix="05_loop_")  # one .rrd per algorithm

# %% [markdown]
# ## Per iteration: reward, expanded states by reason, time

# %%
iterations = pd.concat([r.iterations for r in results.values()], ignore_index=True)
iterations[
    [
        "algorithm",
        "iteration",
        "dataset_size",
        "reward_mean",
        "reward_std",
        "success_rate",
        "expanded_affordance",
        "expanded_random",
        "expanded_all",
        "iteration_seconds",
    ]
]

# %% [markdown]
# Ratios, π-STAM over the baseline, for the iterations that search (1…N):

# %%
searched = iterations[iterations.iteration > 0].set_index(["iteration", "algorithm"]).unstack()
pd.DataFrame(
    {
        "expanded ratio": searched["expanded"]["pistam"] / searched["expanded"]["baseline"],
        "time ratio": searched["iteration_seconds"]["pistam"] / searched["iteration_seconds"]["baseline"],
        "reward difference": searched["reward_mean"]["pistam"] - searched["reward_mean"]["baseline"],
    }
)

# %% [markdown]
# The π-STAM run's recording, with every view of the default layout (README, Recordings).
# The viewer below gets its data only while its cell runs: a notebook opened without running it shows an empty
# widget (the notebooks are committed without outputs). Run the cell, or open the recording with
# `.venv/bin/rerun recordings/notebooks/05_loop_pistam.rrd`.

# %%
show_inline(recordings / "05_loop_pistam.rrd")
