"""π-STAM: Policy Improvement with Spatio-Temporal Affordance Maps (Riccio, Capobianco, Nardi).

``import pistam`` registers the Gymnasium environment ``pistam/Handover-v0``.
"""

import os

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"  # off-screen rendering on a machine without a screen (set before mujoco loads)

import gymnasium as gym

__version__ = "0.1.0"

if "pistam/Handover-v0" not in gym.registry:
    gym.register(id="pistam/Handover-v0", entry_point="pistam.env.handover:HandoverEnv")
