"""Exact minimum clearance between cubic robot edges and moving discs (for metrics).

On the part of an edge inside an obstacle piece's window, with ``t = a + h w``, the
squared centre distance ``q(w)`` is a degree-6 polynomial and the radius sum
``R(w) = R0 + R1 w`` is affine (see :func:`~kinoplan.world.collision.pair_polynomials`).
The surface distance ``g = sqrt(q) - R`` is smallest at ``w = 0``, ``w = 1`` or where
``g' = 0``, i.e. ``q' = 2 R1 sqrt(q)``; squaring, a root of::

    P(w) = q'(w)^2 - 4 R1^2 q(w)        (degree 10; P = q', degree 5, when R1 = 0)

Centres that meet (``q = 0``) are double roots of ``q`` and so roots of ``P`` too. The
roots come from companion-matrix eigenvalues, batched over all pairs. The real part of
every eigenvalue, clipped to [0, 1], is a candidate: spurious candidates are still points
of the trajectory, so the minimum over candidates is the true minimum.
"""

from __future__ import annotations

import numpy as np

from .collision import PackedWorld, pair_polynomials

__all__ = ["clearance_batch"]

# A leading coefficient this small relative to the largest is treated as zero: its roots
# lie far outside [0, 1] or change the polynomial there by a negligible amount.
_TRIM = 1e-12


def _real_roots_clipped(poly: np.ndarray) -> np.ndarray:
    """Candidate points in [0, 1] of polynomials ``poly`` (N, D + 1), low to high -> (N, D)."""
    n, d1 = poly.shape
    deg_max = d1 - 1
    out = np.zeros((n, deg_max))
    scale = np.abs(poly).max(axis=1, keepdims=True)
    big = np.abs(poly) > _TRIM * np.where(scale > 0.0, scale, 1.0)
    # Effective degree: the highest power with a non-negligible coefficient.
    deg = np.where(big.any(axis=1), deg_max - np.argmax(big[:, ::-1], axis=1), 0)
    for d in range(1, deg_max + 1):
        rows = np.nonzero(deg == d)[0]
        if rows.size == 0:
            continue
        p = poly[rows, : d + 1]
        comp = np.zeros((rows.size, d, d))
        comp[:, np.arange(1, d), np.arange(d - 1)] = 1.0
        comp[:, :, -1] = -p[:, :d] / p[:, d : d + 1]
        roots = np.linalg.eigvals(comp)
        out[rows, :d] = np.clip(np.nan_to_num(roots.real, nan=0.0), 0.0, 1.0)
    return out


def clearance_batch(
    coeffs: np.ndarray, t_start: np.ndarray, durations: np.ndarray, packed: PackedWorld
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum surface distance of every overlapping (edge, piece) pair.

    ``packed.piece_radius`` already includes the robot's radius, so the result is the
    gap between robot and obstacle surfaces [m], negative when they overlap.

    Returns
    -------
    distance, time : ndarray (N,)
        Minimum surface distance [m] on the pair's interval and the absolute time [s].
    owner : ndarray, int64 (N,)
        Obstacle index of each pair.
    """
    e, j, a, h, q, rad0, rad1 = pair_polynomials(coeffs, t_start, durations, packed)
    q = q.T  # (N, 7)
    n = e.size
    if n == 0:
        return np.empty(0), np.empty(0), np.empty(0, np.int64)
    dq = q[:, 1:] * np.arange(1, 7)  # (N, 6): q' in powers of w
    poly = np.zeros((n, 11))
    moving = rad1 != 0.0
    poly[~moving, :6] = dq[~moving]
    if moving.any():
        dqm = dq[moving]
        sq = np.zeros((dqm.shape[0], 11))
        for i in range(6):
            sq[:, i : i + 6] += dqm[:, i : i + 1] * dqm
        sq[:, :7] -= 4.0 * (rad1[moving] ** 2)[:, None] * q[moving]
        poly[moving] = sq
    w = np.concatenate([np.zeros((n, 1)), np.ones((n, 1)), _real_roots_clipped(poly)], axis=1)
    qw = np.zeros_like(w)
    for k in range(6, -1, -1):
        qw = qw * w + q[:, k : k + 1]
    g = np.sqrt(np.maximum(qw, 0.0)) - (rad0[:, None] + rad1[:, None] * w)
    k = np.argmin(g, axis=1)
    rows = np.arange(n)
    return g[rows, k], a + h * w[rows, k], packed.piece_owner[j]
