"""Exact per-edge extrema of speed and acceleration norms (hard translation limits).

Omnidirectional bases are limited in the *norm* of velocity and acceleration, not per
axis. On a cubic edge the input ``u(s) = 2 c2 + 6 c3 s`` is affine, so ``max |u|`` is at
an end; the velocity ``v(s) = c1 + 2 c2 s + 3 c3 s^2`` is quadratic, so ``|v|^2`` is a
quartic whose interior extrema solve the cubic ``v(s)·u(s) = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit
from .._poly import real_cubic_roots
from .._validation import positive_float

__all__ = [
    "TranslationLimits",
    "edge_max_control",
    "edge_max_control_scalar",
    "edge_max_speed",
    "edge_max_speed_scalar",
    "edge_within_limits_scalar",
]


@dataclass(frozen=True, kw_only=True)
class TranslationLimits:
    """Hard limits on translation, as Euclidean norms.

    Attributes
    ----------
    max_speed : float
        ``|v| <= max_speed`` [m/s]; ``inf`` for none.
    max_accel : float
        ``|u| <= max_accel`` [m/s²]; ``inf`` for none.
    """

    max_speed: float = math.inf
    max_accel: float = math.inf

    def __post_init__(self):
        object.__setattr__(self, "max_speed", positive_float(self.max_speed, "max_speed", allow_inf=True))
        object.__setattr__(self, "max_accel", positive_float(self.max_accel, "max_accel", allow_inf=True))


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


# ----------------------------------------------------------------------------------------
# Compiled scalar versions for the planner's inner loop (one edge at a time).
# ----------------------------------------------------------------------------------------


@njit
def _speed_sq_at(c, s):
    vx = c[0, 1] + s * (2.0 * c[0, 2] + 3.0 * s * c[0, 3])
    vy = c[1, 1] + s * (2.0 * c[1, 2] + 3.0 * s * c[1, 3])
    return vx * vx + vy * vy


@njit
def edge_max_control_scalar(c, h):
    """``max |u|`` over one edge: ``c`` (2, 4) coefficients, ``h`` its duration [s] (compiled).

    ``u`` is affine in the edge's local time, so the maximum norm is at an end.
    """
    uax = 2.0 * c[0, 2]
    uay = 2.0 * c[1, 2]
    ubx = uax + 6.0 * c[0, 3] * h
    uby = uay + 6.0 * c[1, 3] * h
    return math.sqrt(max(uax * uax + uay * uay, ubx * ubx + uby * uby))


@njit
def edge_max_speed_scalar(c, h):
    """``max |v|`` over one edge: ``c`` (2, 4), ``h`` its duration [s] (compiled).

    Same maths as :func:`edge_max_speed`: the ends and the real roots in ``[0, h]`` of
    the cubic ``v(s)·u(s) = 0``. Each closed-form root is polished by two Newton steps;
    near a maximum ``|v|²`` is flat, so a residual root error changes it only to second
    order.
    """
    best = max(_speed_sq_at(c, 0.0), _speed_sq_at(c, h))
    c1x, c1y = c[0, 1], c[1, 1]
    c2x, c2y = c[0, 2], c[1, 2]
    c3x, c3y = c[0, 3], c[1, 3]
    a = 18.0 * (c3x * c3x + c3y * c3y)
    b = 18.0 * (c2x * c3x + c2y * c3y)
    cc = 6.0 * (c1x * c3x + c1y * c3y) + 4.0 * (c2x * c2x + c2y * c2y)
    d = 2.0 * (c1x * c2x + c1y * c2y)
    scale = max(max(abs(a), abs(b)), max(abs(cc), abs(d)))
    if scale == 0.0:
        return math.sqrt(best)
    roots = np.zeros(3)
    n = 0
    if abs(a) > 1e-12 * scale:
        B = b / a
        C = cc / a
        D = d / a
        p = C - B * B / 3.0
        q = 2.0 * B * B * B / 27.0 - B * C / 3.0 + D
        disc = q * q / 4.0 + p * p * p / 27.0
        if disc < 0.0:
            m = 2.0 * math.sqrt(-p / 3.0)
            arg = min(1.0, max(-1.0, 3.0 * q / (p * m)))
            phi = math.acos(arg) / 3.0
            for k in range(3):
                roots[k] = m * math.cos(phi - 2.0 * math.pi * k / 3.0) - B / 3.0
            n = 3
        else:
            sd = math.sqrt(disc)
            u = -q / 2.0 + sd
            v = -q / 2.0 - sd
            roots[0] = math.copysign(abs(u) ** (1.0 / 3.0), u) + math.copysign(abs(v) ** (1.0 / 3.0), v) - B / 3.0
            n = 1
        for k in range(n):
            x = roots[k]
            for _ in range(2):
                f = ((a * x + b) * x + cc) * x + d
                df = (3.0 * a * x + 2.0 * b) * x + cc
                if df != 0.0:
                    x -= f / df
            roots[k] = x
    elif abs(b) > 1e-12 * scale:
        disc = cc * cc - 4.0 * b * d
        if disc >= 0.0:
            sq = math.sqrt(disc)
            roots[0] = (-cc + sq) / (2.0 * b)
            roots[1] = (-cc - sq) / (2.0 * b)
            n = 2
    elif cc != 0.0:
        roots[0] = -d / cc
        n = 1
    for k in range(n):
        s = roots[k]
        if 0.0 < s < h:
            best = max(best, _speed_sq_at(c, s))
    return math.sqrt(best)


@njit
def edge_within_limits_scalar(c, h, max_speed, max_accel):
    """Whether one edge keeps ``|v| <= max_speed`` and ``|u| <= max_accel`` (compiled).

    Infinite limits are skipped; the relative tolerance 1e-12 matches
    ``DoubleIntegrator.within_limits``.
    """
    if max_accel < math.inf and edge_max_control_scalar(c, h) > max_accel * (1.0 + 1e-12):
        return False
    if max_speed < math.inf and edge_max_speed_scalar(c, h) > max_speed * (1.0 + 1e-12):
        return False
    return True
