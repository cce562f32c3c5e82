"""Every random stream of a run, named once, from the config's root ``seed``.

Each stream is a ``numpy.random.SeedSequence`` of the coordinates it depends on (and a salt that tells it
apart from the others), so a stream depends only on its own coordinates: searches, roll-ins and trials can
run in any order, on any worker, and draw the same numbers.

| stream | entropy | used by |
|---|---|---|
| D0 | ``[seed, 0xD0]`` | ``datasets.initial_dataset`` (states, walks, random labels) |
| π_i's ``random_state`` | ``[seed, i, 1]`` → one 32-bit word | ``loop.fit_models`` |
| θ_i's GMM seed (Eq. 3) | ``[seed, i, 2]`` → one 32-bit word | ``loop.fit_models`` |
| roll-in k's Δ seed | ``[seed, i, 0]`` (k = 0), ``[seed, i, 0, k]`` → one 32-bit word | ``rollin.rollin_reset`` |
| roll-in sampling of π̃_{i-1} | ``[seed, i, 0x5011]``; guided roll-in k ``[seed, i, 0x5011, k]`` | ``rollin`` |
| a start's lateral offset | ``[start seed, 0x1A7]`` | ``rollin.rollin_reset`` |
| the search at (i, t) (UCT and ε of Eq. 2) | ``[seed, i, t]`` | ``searches.search_state`` |
| a ladder trial's controller | ``[seed, trial seed, 0x7A1]`` | ``ladder`` |
| π_i's noisy copies of its pairs (``Config.augment_noise``) | ``[seed, i, 0xA06]`` | ``augment.noisy_copies`` |
| a random walk to search from (benchmarks, tests) | ``walk_seed`` | ``searches.walk_starts`` |
| the odometry table's starts and random actions (one per world) | ``[0x0D07]`` | ``odometry.measure_deltas`` |

Evaluation trial k starts from Δ with seed ``config.trial_seed + k`` (``pistam.config``).

Two sets of seeds: the *development* seeds, on which the defaults were chosen (training seeds
``DEVELOPMENT_SEEDS``, trials from ``Config.trial_seed`` = 10 000), and the *held-out* seeds, which no setting was
chosen on and which the headline reports (training seeds ``HELD_OUT_SEEDS``, trials from ``HELD_OUT_TRIAL_SEED``;
``pistam.experiments.heldout``).

Two overlaps, kept because every run's numbers come from them: a ``SeedSequence`` pads its entropy with zeros,
so guided roll-in 0 draws the roll-in stream of its iteration (the two never serve in one iteration); and the
search at t = 1 (t = 2) seeds its PCG64 from the same ``[seed, i, t]`` whose first word is π_i's (θ_i's) seed.
"""

from __future__ import annotations

import numpy as np

D0_SALT = 0xD0
POLICY_WORD, THETA_WORD, START_WORD = 1, 2, 0
ROLLIN_SALT = 0x5011
LATERAL_SALT = 0x1A7
LADDER_SALT = 0x7A1
ODOMETRY_SALT = 0x0D07
AUGMENT_SALT = 0xA06

DEVELOPMENT_SEEDS = (0, 1, 2, 3, 4, 5)
"""The training seeds the defaults were compared on (with trials from ``Config.trial_seed``)."""
HELD_OUT_SEEDS = (101, 102, 103, 104, 105)
"""Five training seeds no setting was chosen on: the headline's."""
HELD_OUT_TRIAL_SEED = 90_000
"""Held-out trial k starts from Δ with seed ``HELD_OUT_TRIAL_SEED + k`` (development trials start at 10 000)."""


def _generator(*entropy: int) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(list(entropy))))


def _word(*entropy: int) -> int:
    """One 32-bit word of ``SeedSequence(entropy)``, for APIs that take an int seed."""
    return int(np.random.SeedSequence(list(entropy)).generate_state(1)[0])


def search_rng(seed: int, iteration: int, t: int) -> np.random.Generator:
    """The Generator for the search at roll-in step ``t`` of ``iteration``: ``SeedSequence([seed, iteration, t])``.

    Shared by UCT and by the ε-legalisation of Eq. 2, so each search's randomness depends only on its own
    coordinates: the searches of an iteration can run in any order (or in parallel) and give the same D_new.
    """
    for name, v in (("seed", seed), ("iteration", iteration), ("t", t)):
        if int(v) != v or v < 0:
            raise ValueError(f"{name} must be a non-negative integer, got {v!r}")
    return _generator(seed, iteration, t)


def d0_rng(seed: int) -> np.random.Generator:
    """D0's states and labels."""
    return _generator(seed, D0_SALT)


def policy_seed(seed: int, iteration: int) -> int:
    """π_i's ``random_state``."""
    return _word(seed, iteration, POLICY_WORD)


def theta_seed(seed: int, iteration: int) -> int:
    """The seed of θ_i's mixture fits (Eq. 3)."""
    return _word(seed, iteration, THETA_WORD)


def start_seed(seed: int, iteration: int, rollin: int) -> int:
    """The Δ seed of roll-in ``rollin`` of ``iteration`` (the first is the one Algorithm 1's single roll-in has
    used)."""
    return _word(seed, iteration, START_WORD) if rollin == 0 else _word(seed, iteration, START_WORD, rollin)


def rollin_rng(seed: int, iteration: int, rollin: int | None = None) -> np.random.Generator:
    """π̃_{i-1}'s samples along the roll-ins of ``iteration`` (and the Δ seeds after an episode ends); a guided
    roll-in (``rollin`` given) has its own."""
    words = (seed, iteration, ROLLIN_SALT) if rollin is None else (seed, iteration, ROLLIN_SALT, rollin)
    return _generator(*words)


def augment_rng(seed: int, iteration: int) -> np.random.Generator:
    """The noise of π_i's noisy copies of its training pairs (``pistam.algorithm.augment``)."""
    return _generator(seed, iteration, AUGMENT_SALT)


def lateral_rng(start: int) -> np.random.Generator:
    """The redrawn offset of the Δ start of seed ``start``: its lateral offset for a wide roll-in, its distance for
    a near one (``pistam.algorithm.rollin.rollin_reset``)."""
    return _generator(start, LATERAL_SALT)


def ladder_rng(seed: int, trial_seed: int) -> np.random.Generator:
    """A reference controller's draws in the ladder trial of Δ seed ``trial_seed``."""
    return _generator(seed, trial_seed, LADDER_SALT)


def odometry_rng() -> np.random.Generator:
    """The starts and random actions of the latency compensation's table (``odometry.measure_deltas``)."""
    return _generator(ODOMETRY_SALT)


def walk_rng(walk_seed: int) -> np.random.Generator:
    """The actions of a random walk to states to search from, outside a run (``searches.walk_starts``)."""
    return np.random.default_rng(walk_seed)
