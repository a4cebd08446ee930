"""Confidence intervals for behaviour figures: episodes are Bernoulli outcomes.

A rate from a few dozen episodes is a rumour; every rate kinoplan reports comes with its
Wilson score interval (Wilson 1927; Brown, Cai & DasGupta 2001 recommend it over the
normal approximation for small counts and rates near 0), and every median time with a
percentile bootstrap interval.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["bootstrap_median_ci", "wilson"]


def wilson(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval (95 % by default) for ``successes`` out of ``n``.

    >>> lo, hi = wilson(0, 200)
    >>> round(lo, 4), round(hi, 4)
    (0.0, 0.0188)
    """
    if n <= 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def bootstrap_median_ci(values, *, level: float = 0.95, resamples: int = 2000, seed: int = 0):
    """Percentile bootstrap interval of the median of ``values`` (``None`` if empty)."""
    a = np.asarray([v for v in values if v is not None], dtype=np.float64)
    if a.size == 0:
        return None
    rng = np.random.default_rng(seed)
    meds = np.median(a[rng.integers(0, a.size, (resamples, a.size))], axis=1)
    tail = (1.0 - level) / 2.0
    return (float(np.quantile(meds, tail)), float(np.quantile(meds, 1.0 - tail)))
