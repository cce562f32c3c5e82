# %% [markdown]
# # 2 · Spatio-temporal affordances
#
# One Gaussian mixture per action over the state, θ(j) = ⟨π, μ, Σ⟩, fitted by maximum likelihood on the
# states labelled with that action (Eq. 3). By default the mixture sees the state through
# `pistam.models.encoding` (`Config.theta_encoding = "handover"`: Gaussians over its continuous features, a
# Bernoulli factor per bit; `"raw"`, the 36 raw features, is the paper's), and each covariance is shrunk
# towards the data's spread by κ pseudo-samples (`Config.theta_shrinkage`; 0 is Eq. 3 alone), so that an
# action seen at a few states is not a near-delta around them. At a state s, f_a(s) is that mixture's
# density; the legal actions are those with f_a(s) > λ = ½ · max_a f_a(s) (Eq. 2), plus every other action
# with probability ε. The default run lowers λ so that at least the `Config.afforded_top` most afforded
# actions are legal by affordance (0 is Eq. 2 alone), and its ε changes over the iterations
# (`Config.epsilon_schedule`, `pistam.algorithm.searches.epsilon_at`); ε = 0.3 below is the paper's.
#
# θ0 is fitted on D0: by default the scripted controller's example episodes (`prior = "demonstrations"`; the
# paper's D0 is random labels, `prior = "random"`, and a θ0 of those knows nothing of the task). Beside it this
# notebook shows θ_3, the last θ of the default run (`pistam reproduce`, committed as `data/reference/theta_3.npz`).

# %% tags=["parameters"]
import os

FAST = os.environ.get("PISTAM_FAST") == "1"
SEED = 0
EPSILON = 0.3
THETA_3 = "../data/reference/theta_3.npz"

# %%
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("RERUN_NOTEBOOK_ASSET", "inline")

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from pistam.algorithm.datasets import config_dataset
from pistam.algorithm.loop import fit_models
from pistam.config import Config
from pistam.env import ACTION_NAMES, HandoverEnv
from pistam.evaluation.heatmaps import affordance_heatmaps, afforded_cells, phi
from pistam.figures.paper import HEATMAP_ACTIONS, figure_heatmaps
from pistam.models.sta import Theta, legal_actions, log_affordances
from pistam.recording.blueprint import layout
from pistam.recording.observer import show_inline
from pistam.recording.thetas import record_thetas
from pistam.uct.legal import REASON_NAMES

config = Config.quick(seed=SEED) if FAST else Config(seed=SEED)
env = HandoverEnv()

# %% [markdown]
# ## D0 and θ0 (Eq. 3)
# D0 is state–action pairs from Δ (the robot 45–60 cm in front of the ball): by default the scripted
# controller's episodes, one action in a few replaced by a random one so that the states leave its path, each
# state labelled with the controller's action (`prior = "demonstrations"`); with `prior = "random"` each Δ start
# is followed by a short random walk and labelled at random. θ0 is fitted on it as Algorithm 1 fits it
# (`fit_models`, with π0 beside it).

# %%
d0 = config_dataset(config)
policy, theta = fit_models(d0, config, 0)
pd.DataFrame({"action": ACTION_NAMES, "samples": theta.n_samples, "components (BIC)": theta.n_components})

# %% [markdown]
# ## f_a(s) for all 27 actions at one state, λ and the legal set (Eq. 2)
# The 27 log-likelihoods come from one vectorised evaluation of the stored Cholesky factors.

# %%
state, _ = env.reset(seed=SEED)
log_f = log_affordances(theta, state)
legal = legal_actions(log_f, epsilon=EPSILON, rng=np.random.default_rng(SEED))  # Eq. 2 alone (top = 0)
colours = {"affordance": "tab:green", "random": "tab:orange", "none": "lightgray", "all": "tab:blue"}
bar_colours = np.array([colours[REASON_NAMES[r]] for r in legal.reason])
x = np.arange(len(ACTION_NAMES))
inactive = ~np.isfinite(log_f)  # no mixture (fewer than min_samples states in D0): f_a = 0, log f_a = −inf
plt.figure(figsize=(12, 3))
plt.bar(x[~inactive], (log_f - log_f.max())[~inactive], color=bar_colours[~inactive])
if inactive.any():
    plt.plot(x[inactive], np.zeros(inactive.sum()), "x", color="k", label="f_a = 0 (inactive: too few samples)")
plt.axhline(legal.log_threshold - log_f.max(), color="k", ls="--", label="log λ = log ½ f_max")
plt.ylabel("log f_a(s) − log f_max")
plt.xticks(x, ACTION_NAMES, rotation=90)
plt.legend()
plt.title("green: legal by affordance, orange: legal by ε, grey: not legal")
plt.show()
print(f"{legal.mask.sum()} legal actions: {[ACTION_NAMES[a] for a in legal.legal_indices]}")
top = legal_actions(log_f, epsilon=0.0, rng=np.random.default_rng(SEED), top=config.afforded_top)
print(f"legal by affordance with afforded_top = {config.afforded_top}: {[ACTION_NAMES[a] for a in top.legal_indices]}")

# %% [markdown]
# ## ε: how many actions become legal at random
# Every action below λ is made legal with probability ε; over many draws the fraction is ε.

# %%
rng = np.random.default_rng(SEED)
draws = np.array([legal_actions(log_f, epsilon=EPSILON, rng=rng).reason for _ in range(200 if FAST else 2000)])
below = log_f <= legal.log_threshold
print(f"fraction of sub-threshold actions legalised: {np.mean(draws[:, below] == 2):.3f} (ε = {EPSILON})")

# %% [markdown]
# ## 5 cm heat-maps: θ0 beside θ_3
# f_a over robot base positions around the ball (x: metres in front of the ball is negative), the rest of
# the reference robot held. Densities span hundreds of nats, so each map shows the log-affordance within a
# fixed range below its maximum. θ0 first, then θ_3 of the default run.

# %%
theta_3 = Theta.load(THETA_3)
maps = affordance_heatmaps(theta, env=env)
maps_3 = affordance_heatmaps(theta_3, env=env)
fig, _ = figure_heatmaps(maps)
fig.suptitle(f"θ0 (D0: {config.prior}) · {fig.get_suptitle()}")
fig

# %%
fig, _ = figure_heatmaps(maps_3)
fig.suptitle(f"θ_3 (the default run) · {fig.get_suptitle()}")
fig

# %% [markdown]
# A density says where θ has data for an action; Eq. 2 compares the actions with one another. Relative to
# the most afforded action of each cell (legal by affordance where above log ½, ε = 0), θ0 sets the actions
# apart by where D0's labels lie: where the examples take each action (a random D0's labels lie anywhere). θ_3
# has learnt from the searches what to do where,
# as in the paper's heat-maps: body-forward away from the ball, head-up as the robot comes near it.

# %%
fig, _ = figure_heatmaps(maps, relative=True)
fig.suptitle(f"θ0 · {fig.get_suptitle()}")
fig

# %%
fig, _ = figure_heatmaps(maps_3, relative=True)
fig.suptitle(f"θ_3 · {fig.get_suptitle()}")
fig

# %% [markdown]
# The cells where each of the paper's three actions is afforded (Eq. 2, ε = 0), and how far they lie from
# the ball on average (NaN: nowhere).

# %%
distance = np.hypot(*np.meshgrid(maps[0].x, maps[0].y))  # (ny, nx) metres from the ball
rows = []
for name, m in (("θ0", maps), ("θ_3", maps_3)):
    for action in HEATMAP_ACTIONS:
        cells = afforded_cells(m)[ACTION_NAMES.index(action)]
        mean = float(distance[cells].mean()) if cells.any() else np.nan
        rows.append({"θ": name, "action": action, "cells": int(cells.sum()), "mean distance (m)": mean})
afforded = pd.DataFrame(rows).pivot(index="action", columns="θ")
afforded.round(3)

# %% [markdown]
# φ combines the maps of all actions into one map A_E (Sec. III): each map divided by its own maximum, then the
# largest over the actions — where some action of the handover is afforded.

# %%
fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
for ax, (name, m) in zip(axes, (("θ0", maps), ("θ_3", maps_3)), strict=True):
    image = ax.imshow(phi([h.values for h in m]), origin="lower", extent=m[0].extent, cmap="viridis", vmin=0, vmax=1)
    ax.plot(0, 0, "o", color="red")
    ax.set_title(name)
    ax.set_xlabel("base x − ball x (m)")
axes[0].set_ylabel("base y − ball y (m)")
fig.colorbar(image, ax=axes, label="φ(A_E^j)")
plt.show()

# %% [markdown]
# The same heat-maps, for all 27 actions, go into a recording: θ0's at iteration 0, θ_3's at iteration 3, as a
# run logs them, with the robot standing at the Δ start of the bar chart above.

# %%
path = record_thetas(Path("../recordings/notebooks/02_affordances.rrd"), {0: theta, 3: theta_3}, env=env, config=config)

# %% [markdown]
# The recording: the B-F heat-map of the time cursor's θ (θ_3 at the end of the timeline) on the floor of the
# 3D scene, seen from the robot's right so that the robot, the human's hand and the ball are in view, and the
# paper's three heat-maps of θ0 (top row) and θ_3 (bottom row) as images; all 27 of the cursor's θ in a grid.
# The viewer below gets its data only while its cell runs: a notebook opened without running it shows an empty
# widget (the notebooks are committed without outputs). Run the cell, or open the recording with
# `.venv/bin/rerun recordings/notebooks/02_affordances.rrd`.

# %%
eye = {"position": (-0.2, -1.25, 0.85), "look_target": (-0.2, 0.0, 0.3)}  # metres, world frame; ball at (0, 0, 0.56)
show_inline(path, blueprint=layout("scene", "heatmaps", eye=eye, heatmap_iterations=(0, 3)))
