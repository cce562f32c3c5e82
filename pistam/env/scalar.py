"""Arithmetic on single floats that gives numpy's result without its array machinery (the env's hot path)."""

from __future__ import annotations


def clip(value: float, lo: float, hi: float) -> float:
    """``float(np.clip(value, lo, hi))`` for one number, the same result bit for bit: ``value`` is kept unless
    a bound lies strictly beyond it (so of equal signed zeros, ``value``'s), and a NaN anywhere gives NaN."""
    value = float(value)
    if lo > value or lo != lo:
        value = float(lo)
    if hi < value or hi != hi:
        value = float(hi)
    return value
