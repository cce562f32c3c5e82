"""Every random stream of ``pistam.seeds`` is the SeedSequence its table names (the numbers runs have drawn)."""

from __future__ import annotations

import numpy as np
import pytest

from pistam import seeds


def _rng(*words):
    return np.random.default_rng(np.random.SeedSequence(list(words)))


def _word(*words):
    return int(np.random.SeedSequence(list(words)).generate_state(1)[0])


def _same(a: np.random.Generator, b: np.random.Generator) -> bool:
    return a.bit_generator.state == b.bit_generator.state and a.random(4).tolist() == b.random(4).tolist()


@pytest.mark.parametrize("seed", [0, 7])
def test_each_stream_is_its_seed_sequence(seed):
    assert _same(seeds.search_rng(seed, 2, 5), _rng(seed, 2, 5))
    assert _same(seeds.d0_rng(seed), _rng(seed, 0xD0))
    assert _same(seeds.rollin_rng(seed, 3), _rng(seed, 3, 0x5011))
    assert _same(seeds.rollin_rng(seed, 3, 1), _rng(seed, 3, 0x5011, 1))
    assert _same(seeds.lateral_rng(seed), _rng(seed, 0x1A7))
    assert _same(seeds.ladder_rng(seed, 10_001), _rng(seed, 10_001, 0x7A1))
    assert _same(seeds.walk_rng(seed), np.random.default_rng(seed))
    assert seeds.policy_seed(seed, 2) == _word(seed, 2, 1)
    assert seeds.theta_seed(seed, 2) == _word(seed, 2, 2)
    assert seeds.start_seed(seed, 2, 0) == _word(seed, 2, 0)
    assert seeds.start_seed(seed, 2, 3) == _word(seed, 2, 0, 3)


def test_streams_differ_by_coordinates_and_salt():
    draws = [
        seeds.search_rng(0, 1, 1).random(),
        seeds.search_rng(0, 1, 2).random(),
        seeds.search_rng(0, 2, 1).random(),
        seeds.rollin_rng(0, 1).random(),
        seeds.rollin_rng(0, 1, 1).random(),
        seeds.d0_rng(0).random(),
    ]
    assert len(set(draws)) == len(draws)


def test_a_trailing_zero_word_names_the_same_stream():
    """SeedSequence pads its entropy with zeros: guided roll-in 0 draws the roll-in stream of its iteration
    (the two never serve in one iteration), which is why roll-in 0's Δ seed is ``[seed, i, 0]`` itself."""
    assert _same(seeds.rollin_rng(0, 1, 0), seeds.rollin_rng(0, 1))


def test_search_rng_refuses_negative_or_fractional_coordinates():
    for bad in ((-1, 0, 0), (0, 1.5, 0), (0, 0, -2)):
        with pytest.raises(ValueError, match="non-negative integer"):
            seeds.search_rng(*bad)
