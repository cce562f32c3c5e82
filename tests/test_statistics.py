"""rliable's estimators with scipy: values worked out by hand on small arrays, and their properties."""

import numpy as np
import pytest

from pistam.evaluation.statistics import (
    Estimate,
    iqm,
    probability_of_improvement,
    probability_of_improvement_ci,
    ratio_of_means_ci,
    stratified_bootstrap_ci,
)


def test_iqm_by_hand():
    # n = 8: ⌊8/4⌋ = 2 values cut from each end of 1..8, leaving 3, 4, 5, 6; their mean is 18 / 4 = 4.5.
    assert iqm([8, 1, 7, 2, 6, 3, 5, 4]) == 4.5
    # n = 5: ⌊5/4⌋ = 1 from each end of 1, 2, 3, 4, 100 leaves 2, 3, 4: mean 3 (the outlier has no pull).
    assert iqm([1, 2, 3, 4, 100]) == 3.0
    # n = 3: ⌊3/4⌋ = 0, nothing is cut: the mean (0 + 1 + 5) / 3 = 2.
    assert iqm([0, 1, 5]) == 2.0
    # a 2-D array pools every value (0..7: cut 0, 1 and 6, 7; mean of 2..5 = 3.5); axis=1 is one IQM per row.
    scores = np.arange(8.0).reshape(2, 4)
    assert iqm(scores) == 3.5
    # rows of four: ⌊4/4⌋ = 1 cut from each end: (1 + 2) / 2 = 1.5 and (5 + 6) / 2 = 5.5.
    np.testing.assert_array_equal(iqm(scores, axis=1), [1.5, 5.5])


def test_iqm_of_a_constant_is_the_constant():
    assert iqm(np.full(17, 0.625)) == 0.625


def test_probability_of_improvement_by_hand():
    # x = 1, 2, 3 against y = 2, 2, 0: the 9 pairs score
    #   x = 1: loses to 2, 2, beats 0            → 1
    #   x = 2: ties 2, 2 (½ each), beats 0        → 2
    #   x = 3: beats 2, 2, 0                      → 3
    # (1 + 2 + 3) / 9 = 2/3.
    assert probability_of_improvement([1, 2, 3], [2, 2, 0]) == pytest.approx(2 / 3, abs=1e-15)
    # all ties: every pair counts ½.
    assert probability_of_improvement([0.5, 0.5], [0.5]) == 0.5


def test_probability_of_improvement_is_complementary_without_ties():
    rng = np.random.default_rng(7)
    x, y = rng.random(13), rng.random(9)
    assert probability_of_improvement(x, y) + probability_of_improvement(y, x) == pytest.approx(1.0, abs=1e-12)
    # and equal to the share of pairs with x > y, counted directly
    assert probability_of_improvement(x, y) == pytest.approx(np.mean(x[:, None] > y[None, :]), abs=1e-12)


def test_the_bootstrap_is_stratified():
    # Strata [0, 0] and [1, 1]: resampling within each stratum always gives two 0s and two 1s, whose IQM
    # (n = 4: cut one from each end, mean of 0 and 1) is 0.5 — so the interval is [0.5, 0.5]. A bootstrap that
    # pooled the four values would sometimes draw four 0s and give a wider interval.
    estimate = stratified_bootstrap_ci([[0.0, 0.0], [1.0, 1.0]], rng=np.random.default_rng(0), n_resamples=200)
    assert estimate == Estimate(0.5, 0.5, 0.5)


def test_bootstrap_interval_holds_the_estimate_and_is_reproducible():
    scores = np.random.default_rng(3).random((5, 10))  # 5 seeds × 10 trials
    first = stratified_bootstrap_ci(scores, rng=np.random.default_rng(11))
    again = stratified_bootstrap_ci(scores, rng=np.random.default_rng(11))
    other = stratified_bootstrap_ci(scores, rng=np.random.default_rng(12))
    assert first == again
    assert first != other
    assert first.value == iqm(scores)
    assert first.low < first.value < first.high
    # a statistic other than the IQM: the mean, whose interval for 50 values of U(0, 1) is narrow
    mean = stratified_bootstrap_ci(scores, np.mean, rng=np.random.default_rng(11))
    assert mean.value == pytest.approx(scores.mean())
    assert 0.0 < mean.high - mean.low < 0.25


def test_probability_of_improvement_interval():
    # x always beats y: every resample gives 1.
    certain = probability_of_improvement_ci([[1.0, 1.0], [1.0]], [[0.0, 0.0]], rng=np.random.default_rng(0))
    assert certain == Estimate(1.0, 1.0, 1.0)
    rng = np.random.default_rng(5)
    x, y = rng.random((3, 8)) + 0.2, rng.random((3, 8))
    estimate = probability_of_improvement_ci(x, y, rng=np.random.default_rng(1), n_resamples=500)
    assert estimate.value == probability_of_improvement(x, y)
    assert estimate.low < estimate.value < estimate.high
    assert estimate == probability_of_improvement_ci(x, y, rng=np.random.default_rng(1), n_resamples=500)


def test_ratio_of_means_by_hand():
    """Stratum A: (1, 3) over (2, 2), stratum B: 2 over 2. A resample of A sums to 2, 4 or 6 over 4 with
    probabilities ¼, ½, ¼ and B stays, so the ratio is 4/6, 1 or 8/6: the 95 % interval is [4/6, 8/6]."""
    estimate = ratio_of_means_ci([[1.0, 3.0], [2.0]], [[2.0, 2.0], [2.0]], rng=np.random.default_rng(0))
    assert estimate.value == pytest.approx(1.0)
    assert (estimate.low, estimate.high) == (pytest.approx(4 / 6), pytest.approx(8 / 6))


def test_ratio_of_means_resamples_the_pairs_together():
    """A condition that keeps exactly 0.9 of every trial's clean reward: every paired resample keeps 0.9; drawing
    the two sides apart would spread the interval."""
    clean = [np.random.default_rng(seed).uniform(0.5, 1.0, 20) for seed in range(5)]
    estimate = ratio_of_means_ci([0.9 * c for c in clean], clean, rng=np.random.default_rng(0))
    assert (estimate.value, estimate.low, estimate.high) == (pytest.approx(0.9),) * 3
    again = ratio_of_means_ci([0.9 * c for c in clean], clean, rng=np.random.default_rng(0))
    assert again == estimate


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: stratified_bootstrap_ci([[1.0], []], rng=np.random.default_rng(0)), "at least one value"),
        (lambda: stratified_bootstrap_ci([1.0, np.nan], rng=np.random.default_rng(0)), "finite"),
        (lambda: stratified_bootstrap_ci([1.0, 2.0], rng=0), "Generator"),
        (lambda: stratified_bootstrap_ci([1.0, 2.0], rng=np.random.default_rng(0), confidence=95), "confidence"),
        (lambda: probability_of_improvement([], [1.0]), "at least one value"),
        (lambda: ratio_of_means_ci([[1.0, 2.0]], [[1.0]], rng=np.random.default_rng(0)), "as many values"),
    ],
)
def test_bad_inputs_are_refused(call, message):
    with pytest.raises(ValueError, match=message):
        call()
