"""The handover world: MJCF scene, the 27 actions, the state features and the Gymnasium environment."""

from pistam.env.actions import ACTION_LABELS, ACTION_NAMES, ACTIONS, N_ACTIONS, NULL_ACTION, action_index
from pistam.env.features import FEATURE_INDEX, FEATURE_NAMES, FEATURE_SCALE, N_FEATURES
from pistam.env.handover import AttentionProcess, HandoverEnv, HandoverSnapshot, Presentation, RewardWeights

__all__ = [
    "ACTIONS",
    "ACTION_LABELS",
    "ACTION_NAMES",
    "FEATURE_INDEX",
    "FEATURE_NAMES",
    "FEATURE_SCALE",
    "NULL_ACTION",
    "N_ACTIONS",
    "N_FEATURES",
    "AttentionProcess",
    "HandoverEnv",
    "HandoverSnapshot",
    "Presentation",
    "RewardWeights",
    "action_index",
]
