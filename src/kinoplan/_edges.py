"""Exact extrema of speed and acceleration norms over cubic edges, vectorised (core).

Used by :class:`~kinoplan.Trajectory` (``max_speed``, ``max_control``) and re-exported by
:mod:`kinoplan.dynamics.limits`, whose compiled scalar twins the planner calls. On a
cubic edge the input ``u(s) = 2 c2 + 6 c3 s`` is affine, so ``max |u|`` is at an end; the
velocity ``v(s) = c1 + 2 c2 s + 3 c3 s^2`` is quadratic, so the interior extrema of
``|v|^2`` solve the cubic ``v(s)·u(s) = 0``.
"""

from __future__ import annotations

import numpy as np

from ._poly import real_cubic_roots

__all__ = ["edge_max_control", "edge_max_speed"]


def edge_max_control(coeffs: np.ndarray, durations: np.ndarray) -> np.ndarray:
    """``max |u|`` over each edge; coeffs (..., 2, 4), durations (...) -> (...)."""
    ua = 2.0 * coeffs[..., 2]
    ub = ua + 6.0 * coeffs[..., 3] * np.asarray(durations)[..., None]
    return np.maximum(np.linalg.norm(ua, axis=-1), np.linalg.norm(ub, axis=-1))


def edge_max_speed(coeffs: np.ndarray, durations: np.ndarray) -> np.ndarray:
    """``max |v|`` over each edge; coeffs (..., 2, 4), durations (...) -> (...)."""
    c1, c2, c3 = coeffs[..., 1], coeffs[..., 2], coeffs[..., 3]
    h = np.asarray(durations, dtype=np.float64)
    # d/ds |v|^2 / 2 = v·u = 18|c3|^2 s^3 + 18 c2·c3 s^2 + (6 c1·c3 + 4|c2|^2) s + 2 c1·c2
    dot = lambda a, b: np.sum(a * b, axis=-1)  # noqa: E731
    roots = real_cubic_roots(
        18.0 * dot(c3, c3), 18.0 * dot(c2, c3), 6.0 * dot(c1, c3) + 4.0 * dot(c2, c2), 2.0 * dot(c1, c2)
    )
    s = np.concatenate([np.zeros(h.shape + (1,)), h[..., None], np.clip(roots, 0.0, h[..., None])], axis=-1)
    v = c1[..., None, :] + s[..., None] * (2.0 * c2[..., None, :] + 3.0 * s[..., None] * c3[..., None, :])
    return np.linalg.norm(v, axis=-1).max(axis=-1)
