"""D0, the initial dataset of Algorithm 1: random state–action pairs from Δ, or a prior (Sec. IV, V-B).

- ``random``: states from Δ (each a Δ start followed by a short random walk, so that D0 covers more than the
  start positions themselves), each labelled with an action drawn uniformly from all 27.
- ``demonstrations``: example demonstrations (the paper allows them as D0, Sec. IV): episodes of the scripted
  controller (``pistam.env.scripted``) from Δ, one action in ``walk + 1`` replaced by a random one so that the
  states leave the controller's own path, every state labelled with the controller's action there.
- ``eye_contact``: the social rule as prior knowledge (paper Sec. V-B): the same states, half of them with
  the attention bit on and half off; with eye contact the label is any of the 27 actions, without it only a
  head rotation or the null action. θ0 fitted on it makes arm and hand actions unafforded while the human
  looks away.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pistam.algorithm.aggregation import pairs_to_frame
from pistam.config import Config
from pistam.config_checks import PRIORS
from pistam.env import FEATURE_INDEX, FEATURE_NAMES, N_ACTIONS, NULL_ACTION, HandoverEnv
from pistam.env.actions import HEAD_ACTIONS
from pistam.seeds import d0_rng

NO_EYE_CONTACT_ACTIONS: tuple[int, ...] = (*HEAD_ACTIONS, NULL_ACTION)
"""The actions the eye-contact prior allows while the human is not looking at the robot."""


def random_states(
    env: HandoverEnv, n: int, *, walk: int, rng: np.random.Generator, attention: np.ndarray | None = None
) -> np.ndarray:
    """(n, D) states: Δ starts (seeded from ``rng``) each followed by 0…walk uniformly random actions.

    ``attention`` (n,) bool optionally fixes each start's attention bit (the process then runs on).
    """
    out = np.empty((n, len(FEATURE_NAMES)))
    for k in range(n):
        options = {} if attention is None else {"attention": bool(attention[k])}
        obs, _ = env.reset(seed=int(rng.integers(1 << 31)), options=options)
        for _ in range(int(rng.integers(walk + 1))):
            obs, _, terminated, truncated, _ = env.step(int(rng.integers(N_ACTIONS)))
            if terminated or truncated:
                break
        out[k] = obs
    return out


def demonstration_pairs(
    env: HandoverEnv, n: int, *, walk: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """(n, D) states of scripted episodes from Δ and (n,) the scripted action at each (see the module doc)."""
    from pistam.env.scripted import scripted_action

    states, actions = np.empty((n, len(FEATURE_NAMES))), np.empty(n, dtype=np.int64)
    obs, _ = env.reset(seed=int(rng.integers(1 << 31)))
    for k in range(n):
        states[k], actions[k] = obs, scripted_action(obs)
        step = actions[k] if rng.random() >= 1.0 / (walk + 1) else int(rng.integers(N_ACTIONS))
        obs, _, terminated, truncated, _ = env.step(step)
        if terminated or truncated:
            obs, _ = env.reset(seed=int(rng.integers(1 << 31)))
    return states, actions


def initial_dataset(env: HandoverEnv, *, prior: str, per_action: int, walk: int, seed: int) -> pd.DataFrame:
    """D0 with ``per_action × 27`` rows, columns = the state features + ``action`` + ``source``; every draw from
    ``pistam.seeds.d0_rng(seed)``."""
    rng = d0_rng(seed)
    n = per_action * N_ACTIONS
    if prior == "random":
        states = random_states(env, n, walk=walk, rng=rng)
        actions = rng.integers(N_ACTIONS, size=n)
    elif prior == "demonstrations":
        states, actions = demonstration_pairs(env, n, walk=walk, rng=rng)
    elif prior == "eye_contact":
        wanted = rng.permutation(np.arange(n) % 2 == 0)
        states = random_states(env, n, walk=walk, rng=rng, attention=wanted)
        looking = states[:, FEATURE_INDEX["attention"]] > 0.5
        allowed = np.array(NO_EYE_CONTACT_ACTIONS)
        actions = np.where(looking, rng.integers(N_ACTIONS, size=n), allowed[rng.integers(len(allowed), size=n)])
    else:
        raise ValueError(f"prior must be one of {PRIORS}, got {prior!r}")
    return pairs_to_frame(states, actions, FEATURE_NAMES, source="d0", iteration=0)


def config_dataset(config: Config, env: HandoverEnv | None = None) -> pd.DataFrame:
    """D0 as ``config`` describes it: its prior, size per action, walk length and seed.

    Uses ``env`` if given (it is reset), else a private environment.
    """
    own = env is None
    env = env or config.make_env()
    try:
        return initial_dataset(
            env, prior=config.prior, per_action=config.d0_per_action, walk=config.d0_walk, seed=config.seed
        )
    finally:
        if own:
            env.close()
