"""Clearance between the controlled robot and the obstacles over a tick.

Between two ticks both centres move on straight segments (the linear interpolation of
the sampled motion), so their difference ``d(s) = d0 + s (d1 - d0)``, ``s ∈ [0, 1]``, is a
segment too and ``|d(s)|`` is convex in ``s``: its minimum is at the projection of the
origin onto that segment. The clearance (surface distance) over the tick is that minimum
less the sum of radii, exactly, so a graze between two ticks is never missed; and
convexity means the pair overlaps on one interval at most, so a tick holds at most one
start of contact per pair.
"""

from __future__ import annotations

import numpy as np

__all__ = ["clearance", "swept_clearance"]


def clearance(d: np.ndarray, radius_sum: np.ndarray) -> np.ndarray:
    """Surface distance for centre differences ``d`` (..., 2): ``|d| - radius_sum`` [m]."""
    return np.hypot(d[..., 0], d[..., 1]) - radius_sum


def swept_clearance(d0: np.ndarray, d1: np.ndarray, radius_sum: np.ndarray) -> np.ndarray:
    """Smallest surface distance while the centre difference moves linearly from ``d0``
    to ``d1`` (both (..., 2)) -> (...) [m]; negative when the circles overlap.

    Examples
    --------
    >>> swept_clearance(np.array([-1.0, 0.2]), np.array([1.0, 0.2]), 0.5)   # passes 0.2 m off
    np.float64(-0.3)
    """
    step = d1 - d0
    length2 = np.sum(step * step, axis=-1)
    s = np.clip(-np.sum(d0 * step, axis=-1) / np.where(length2 > 0.0, length2, 1.0), 0.0, 1.0)
    return clearance(d0 + s[..., None] * step, radius_sum)
