"""Claims with confidence intervals: rliable's estimators (Agarwal et al., NeurIPS 2021) with ``scipy.stats``.

- ``iqm``: the interquartile mean, the mean of the middle 50 % of the scores (``scipy.stats.trim_mean(x, 0.25)``);
- ``stratified_bootstrap_ci``: a 95 % percentile interval of a statistic over seeds × trials, resampling the
  trials *within* each stratum (a seed, a run) with replacement, as rliable's stratified bootstrap does
  (``scipy.stats.bootstrap`` with one sample per stratum, resampled independently);
- ``probability_of_improvement``: P(X > Y) + ½ P(X = Y) of a score X of one algorithm over a score Y of the other,
  the Mann–Whitney U statistic over n · m (``scipy.stats.mannwhitneyu``), and its stratified-bootstrap interval.
- ``ratio_of_means_ci``: the ratio of two paired means (a perturbed condition's reward over the clean one, trial
  by trial) with its stratified-bootstrap interval.

rliable itself is not used: it does not install beside pandas 3. Every function that resamples takes an
explicit ``numpy.random.Generator``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
N_RESAMPLES = 2000
"""rliable's default number of bootstrap resamples is 2 000 as well."""


@dataclass(frozen=True)
class Estimate:
    """A point estimate and its confidence interval."""

    value: float
    low: float
    high: float

    def __str__(self) -> str:
        return f"{self.value:.3f} [{self.low:.3f}, {self.high:.3f}]"


def _strata(scores) -> list[np.ndarray]:
    """Scores as a list of 1-D float arrays, one per stratum: a 1-D array is one stratum, a 2-D array one per row."""
    if isinstance(scores, np.ndarray) and scores.ndim == 2:
        strata = [np.asarray(row, dtype=float) for row in scores]
    elif isinstance(scores, np.ndarray) and scores.ndim == 1:
        strata = [scores.astype(float)]
    elif isinstance(scores, Sequence) and len(scores) and all(np.ndim(s) == 1 for s in scores):
        strata = [np.asarray(s, dtype=float) for s in scores]
    else:
        strata = [np.asarray(scores, dtype=float).ravel()]
    if not strata or any(len(s) == 0 for s in strata):
        raise ValueError("scores must hold at least one value in every stratum")
    if any(not np.all(np.isfinite(s)) for s in strata):
        raise ValueError("scores must be finite numbers")
    return strata


def iqm(scores, axis: int | None = None) -> float | np.ndarray:
    """Interquartile mean: the mean after ``scipy.stats.trim_mean`` cuts 25 % of the values from each end (of
    n values, ⌊n/4⌋ from each end). All values when ``axis`` is None."""
    x = np.asarray(scores, dtype=float)
    if axis is None:
        return float(stats.trim_mean(x.ravel(), 0.25))
    return stats.trim_mean(x, 0.25, axis=axis)


def probability_of_improvement(x, y) -> float:
    """P(X > Y) + ½ P(X = Y) over every pair of a value of ``x`` and one of ``y``: the Mann–Whitney U of ``x``
    over n · m (ties count half)."""
    x, y = np.ravel(np.asarray(x, dtype=float)), np.ravel(np.asarray(y, dtype=float))
    if not len(x) or not len(y):
        raise ValueError("probability_of_improvement needs at least one value of x and one of y")
    u = stats.mannwhitneyu(x, y, alternative="two-sided", method="asymptotic").statistic
    return float(u / (len(x) * len(y)))


def _pairwise(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) + ½ P(X = Y) along the last axis of batched ``x`` (…, n) and ``y`` (…, m)."""
    gt = (x[..., :, None] > y[..., None, :]).mean(axis=(-2, -1))
    eq = (x[..., :, None] == y[..., None, :]).mean(axis=(-2, -1))
    return gt + 0.5 * eq


def stratified_bootstrap_ci(
    scores,
    statistic: Callable[..., np.ndarray] = iqm,
    *,
    rng: np.random.Generator,
    n_resamples: int = N_RESAMPLES,
    confidence: float = CONFIDENCE,
) -> Estimate:
    """``statistic`` of all ``scores`` with its percentile interval from the stratified bootstrap.

    ``scores``: one array per stratum (a list of 1-D arrays, or a 2-D array seeds × trials; a 1-D array is one
    stratum). Each resample draws, within every stratum, as many values as it has, with replacement, and
    applies ``statistic(values, axis=-1)`` to the strata concatenated.
    """
    strata = _strata(scores)
    _check_resampling(rng, n_resamples, confidence)
    value = float(statistic(np.concatenate(strata), axis=-1))

    def pooled(*samples, axis=-1):
        return statistic(np.concatenate(samples, axis=axis), axis=axis)

    return _percentile_interval(value, strata, pooled, rng, n_resamples, confidence, batch=200)


def _percentile_interval(value, strata, statistic, rng, n_resamples, confidence, *, batch) -> Estimate:
    """``scipy.stats.bootstrap``'s percentile interval of ``statistic(*strata)``, each stratum resampled on its
    own. A stratum of one value resamples to itself; it is passed along unchanged (scipy resamples two or more)."""
    single = [len(s) == 1 for s in strata]
    if all(single):
        return Estimate(value, value, value)
    moving = [s for s, one in zip(strata, single, strict=True) if not one]

    def with_fixed(*samples, axis=-1):
        batch_shape = samples[0].shape[:-1]
        it = iter(samples)
        pairs = zip(strata, single, strict=True)
        full = [np.broadcast_to(s, (*batch_shape, 1)) if one else next(it) for s, one in pairs]
        return statistic(*full, axis=axis)

    result = stats.bootstrap(
        moving,
        with_fixed,
        n_resamples=n_resamples,
        confidence_level=confidence,
        method="percentile",
        vectorized=True,
        paired=False,
        batch=batch,
        rng=rng,
    )
    low, high = result.confidence_interval
    return Estimate(value, float(low), float(high))


def probability_of_improvement_ci(
    x,
    y,
    *,
    rng: np.random.Generator,
    n_resamples: int = N_RESAMPLES,
    confidence: float = CONFIDENCE,
) -> Estimate:
    """P(X > Y) (``probability_of_improvement``) with its stratified-bootstrap percentile interval: ``x`` and
    ``y`` are each one array per stratum (as in ``stratified_bootstrap_ci``), resampled within their strata."""
    xs, ys = _strata(x), _strata(y)
    _check_resampling(rng, n_resamples, confidence)
    value = probability_of_improvement(np.concatenate(xs), np.concatenate(ys))
    k = len(xs)

    def statistic(*samples, axis=-1):
        return _pairwise(np.concatenate(samples[:k], axis=axis), np.concatenate(samples[k:], axis=axis))

    return _percentile_interval(value, [*xs, *ys], statistic, rng, n_resamples, confidence, batch=50)


def ratio_of_means_ci(
    numerator,
    denominator,
    *,
    rng: np.random.Generator,
    n_resamples: int = N_RESAMPLES,
    confidence: float = CONFIDENCE,
) -> Estimate:
    """mean(``numerator``) / mean(``denominator``) with its stratified-bootstrap percentile interval, the two paired
    value by value: one array per stratum each (as in ``stratified_bootstrap_ci``), of equal lengths stratum by
    stratum (trial k of a seed under a perturbation and clean); a resample draws a stratum's trials once for both."""
    nums, dens = _strata(numerator), _strata(denominator)
    if [len(n) for n in nums] != [len(d) for d in dens]:
        raise ValueError("numerator and denominator must hold as many values as each other in every stratum")
    _check_resampling(rng, n_resamples, confidence)
    value = float(np.concatenate(nums).sum() / np.concatenate(dens).sum())
    indices = [np.arange(len(n)) for n in nums]

    def statistic(*samples, axis=-1):
        picked = [(n[i.astype(int)], d[i.astype(int)]) for n, d, i in zip(nums, dens, samples, strict=True)]
        return sum(n.sum(axis=axis) for n, _ in picked) / sum(d.sum(axis=axis) for _, d in picked)

    return _percentile_interval(value, indices, statistic, rng, n_resamples, confidence, batch=200)


def _check_resampling(rng, n_resamples: int, confidence: float) -> None:
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {rng!r}")
    if isinstance(n_resamples, bool) or not isinstance(n_resamples, int) or n_resamples < 1:
        raise ValueError(f"n_resamples must be an int ≥ 1, got {n_resamples!r}")
    if not (isinstance(confidence, float) and 0.0 < confidence < 1.0):
        raise ValueError(f"confidence must be a number in (0, 1), got {confidence!r}")
