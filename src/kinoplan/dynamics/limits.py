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

from .._cubic import hermite_into
from .._edges import edge_max_control, edge_max_speed
from .._jit import njit
from .._poly import cardano_root_scalar, depressed_quartic_candidates_scalar
from .._validation import positive_float

__all__ = [
    "FIT_TOL",
    "TranslationLimits",
    "edge_max_control",
    "edge_max_control_scalar",
    "edge_max_speed",
    "edge_max_speed_scalar",
    "edge_speed_peak",
    "edge_within_limits_scalar",
    "fit_duration",
    "fit_durations",
]

#: Relative slack [-] with which an edge counts as within a limit while fitting: far
#: below the 1e-12 of :func:`edge_within_limits_scalar`, far above rounding.
FIT_TOL = 1e-13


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


# ----------------------------------------------------------------------------------------
# Compiled scalar versions for the planner's inner loop (one edge at a time).
# ----------------------------------------------------------------------------------------


@njit(refcounts=False)
def _speed_sq_at(c, s):
    vx = c[0, 1] + s * (2.0 * c[0, 2] + 3.0 * s * c[0, 3])
    vy = c[1, 1] + s * (2.0 * c[1, 2] + 3.0 * s * c[1, 3])
    return vx * vx + vy * vy


@njit(refcounts=False)
def edge_max_control_scalar(c, h):
    """``max |u|`` over one edge: ``c`` (2, 4) coefficients, ``h`` its duration [s] (compiled).

    ``u`` is affine in the edge's local time, so the maximum norm is at an end.
    """
    uax = 2.0 * c[0, 2]
    uay = 2.0 * c[1, 2]
    ubx = uax + 6.0 * c[0, 3] * h
    uby = uay + 6.0 * c[1, 3] * h
    return math.sqrt(max(uax * uax + uay * uay, ubx * ubx + uby * uby))


@njit(refcounts=False)
def edge_max_speed_scalar(c, h):
    """``max |v|`` over one edge: ``c`` (2, 4), ``h`` its duration [s] (compiled).

    Same maths as :func:`edge_max_speed`: the ends and the real roots in ``[0, h]`` of
    the cubic ``v(s)·u(s) = 0``. Each closed-form root is polished by two Newton steps;
    near a maximum ``|v|²`` is flat, so a residual root error changes it only to second
    order.
    """
    return edge_speed_peak(c, h)[0]


@njit(refcounts=False)
def edge_speed_peak(c, h):
    """``(max |v|, s)`` over one edge: the peak speed and the local time ``s`` in
    ``[0, h]`` at which it occurs (compiled; see :func:`edge_max_speed_scalar`)."""
    best = _speed_sq_at(c, 0.0)
    s_best = 0.0
    end = _speed_sq_at(c, h)
    if end > best:
        best = end
        s_best = h
    c1x, c1y = c[0, 1], c[1, 1]
    c2x, c2y = c[0, 2], c[1, 2]
    c3x, c3y = c[0, 3], c[1, 3]
    a = 18.0 * (c3x * c3x + c3y * c3y)
    b = 18.0 * (c2x * c3x + c2y * c3y)
    cc = 6.0 * (c1x * c3x + c1y * c3y) + 4.0 * (c2x * c2x + c2y * c2y)
    d = 2.0 * (c1x * c2x + c1y * c2y)
    scale = max(max(abs(a), abs(b)), max(abs(cc), abs(d)))
    if scale == 0.0:
        return math.sqrt(best), s_best
    r0 = 0.0
    r1 = 0.0
    r2 = 0.0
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
            r0 = m * math.cos(phi) - B / 3.0
            r1 = m * math.cos(phi - 2.0 * math.pi / 3.0) - B / 3.0
            r2 = m * math.cos(phi - 4.0 * math.pi / 3.0) - B / 3.0
            n = 3
        else:
            r0 = cardano_root_scalar(p, q, disc) - B / 3.0
            n = 1
    elif abs(b) > 1e-12 * scale:
        disc = cc * cc - 4.0 * b * d
        if disc >= 0.0:
            sq = math.sqrt(disc)
            r0 = (-cc + sq) / (2.0 * b)
            r1 = (-cc - sq) / (2.0 * b)
            n = 2
    elif cc != 0.0:
        r0 = -d / cc
        n = 1
    for k in range(n):
        x = r0 if k == 0 else (r1 if k == 1 else r2)
        if abs(a) > 1e-12 * scale:
            for _ in range(2):
                f = ((a * x + b) * x + cc) * x + d
                df = (3.0 * a * x + 2.0 * b) * x + cc
                if df != 0.0:
                    x -= f / df
        if 0.0 < x < h:
            v2 = _speed_sq_at(c, x)
            if v2 > best:
                best = v2
                s_best = x
    return math.sqrt(best), s_best


@njit(refcounts=False)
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


# ----------------------------------------------------------------------------------------
# Fitting an edge to the limits: the smallest duration tau >= tau0 at which the
# fixed-time minimum-effort cubic between the same two states keeps both limits.
# ----------------------------------------------------------------------------------------
#
# Speed. In normalised time sigma = s / tau the edge's velocity is
#     v(sigma) = v0 (1 - sigma)(1 - 3 sigma) + v1 sigma (3 sigma - 2) + 6 sigma (1 - sigma) lam dp,
# with lam = 1 / tau: affine in lam for every sigma, so F(lam) = max_sigma |v| - V is
# convex in lam. At lam = 0 (tau -> inf) the peak is max(|v0|, |v1|) (the two weights
# have |B0| + |B1| <= 1 on [0, 1]), so with V >= max(|v0|, |v1|) the feasible durations
# are one ray [tau_v, inf). Newton's tangent lies below a convex F, so Newton steps from
# the infeasible side approach 1 / tau_v from above and the first one that fits is the
# smallest fitting duration (to FIT_TOL).
#
# Acceleration. u is affine along the edge, so |u| peaks at an end, where
#     u(0) tau^2 = 6 dp - (4 v0 + 2 v1) tau,   u(tau) tau^2 = -6 dp + (2 v0 + 4 v1) tau.
# |u(end)| <= A is the depressed quartic A^2 tau^4 - |w|^2 tau^2 + 12 (dp.w) tau - 36|dp|^2 >= 0
# (w = 4 v0 + 2 v1, resp. 2 v0 + 4 v1), so the fitting durations are a finite union of
# intervals whose left ends are roots of these two quartics: the smallest fitting tau is
# the smallest root (or tau0 itself) at which both ends fit. Solved exactly by Ferrari.


@njit(refcounts=False)
def _speed_excess(x0, x1, lam, vlim, c):
    """``F(lam) = max |v| - vlim`` of the cubic at ``tau = 1 / lam`` (written to ``c``) and
    a (sub)gradient ``dF/dlam`` (envelope theorem at the peak)."""
    tau = 1.0 / lam
    hermite_into(x0, x1, tau, c)
    vmax, s = edge_speed_peak(c, tau)
    vx = c[0, 1] + s * (2.0 * c[0, 2] + 3.0 * s * c[0, 3])
    vy = c[1, 1] + s * (2.0 * c[1, 2] + 3.0 * s * c[1, 3])
    sig = s * lam
    g = 6.0 * sig * (1.0 - sig)
    slope = 0.0
    if vmax > 0.0:
        slope = g * (vx * (x1[0] - x0[0]) + vy * (x1[1] - x0[1])) / vmax
    return vmax - vlim, slope


@njit(refcounts=False)
def _fit_speed(x0, x1, tau, vlim, c):
    """Smallest ``tau' >= tau`` with ``max |v| <= vlim`` (``tau`` itself too fast)."""
    tol = FIT_TOL * vlim
    lam_ok = 0.0
    lam_bad = 1.0 / tau
    f_bad, slope = _speed_excess(x0, x1, lam_bad, vlim, c)
    for _ in range(200):
        newton = slope > 0.0
        lam = lam_bad - f_bad / slope if newton else -1.0
        if not (lam_ok < lam < lam_bad):
            newton = False
            lam = 0.5 * (lam_ok + lam_bad)
        f, sl = _speed_excess(x0, x1, lam, vlim, c)
        if f <= tol:
            if newton:
                return 1.0 / lam  # a Newton point is never below 1 / tau_v: the smallest
            lam_ok = lam
        else:
            shrink = (lam_bad - lam) / (lam_bad - lam_ok)
            lam_bad = lam
            f_bad = f
            slope = sl
            if shrink < 0.25:
                # Slow Newton progress (a kink of F where the peak jumps): bisect too.
                mid = 0.5 * (lam_ok + lam_bad)
                f, sl = _speed_excess(x0, x1, mid, vlim, c)
                if f <= tol:
                    lam_ok = mid
                else:
                    lam_bad = mid
                    f_bad = f
                    slope = sl
        if lam_bad - lam_ok <= 1e-15 * lam_bad:
            break
    return 1.0 / lam_ok if lam_ok > 0.0 else math.inf


@njit(refcounts=False)
def _accel_fits(x0, x1, tau, amax, c):
    hermite_into(x0, x1, tau, c)
    return edge_max_control_scalar(c, tau) <= amax * (1.0 + FIT_TOL)


@njit(refcounts=False)
def _fit_accel(x0, x1, tau_lo, amax, c):
    """Smallest ``tau > tau_lo`` at which both ends keep ``|u| <= amax`` (``tau_lo`` does not)."""
    dpx = x1[0] - x0[0]
    dpy = x1[1] - x0[1]
    a2 = amax * amax
    S = -36.0 * (dpx * dpx + dpy * dpy) / a2
    best = math.inf
    top = tau_lo
    for end in range(2):
        wx = 4.0 * x0[2] + 2.0 * x1[2] if end == 0 else 2.0 * x0[2] + 4.0 * x1[2]
        wy = 4.0 * x0[3] + 2.0 * x1[3] if end == 0 else 2.0 * x0[3] + 4.0 * x1[3]
        P = -(wx * wx + wy * wy) / a2
        Q = 12.0 * (dpx * wx + dpy * wy) / a2
        for t in depressed_quartic_candidates_scalar(P, Q, S):
            if not (tau_lo < t < best):
                continue
            top = max(top, t)
            if _accel_fits(x0, x1, t, amax, c):
                best = t
            elif _accel_fits(x0, x1, t * (1.0 + 1e-12), amax, c):
                best = t * (1.0 + 1e-12)  # a root a hair on the wrong side
    if best < math.inf:
        return best
    # Numerically lost roots: beyond the largest real root both ends fit, so grow.
    t = top * 2.0
    for _ in range(200):
        if _accel_fits(x0, x1, t, amax, c):
            return t
        t *= 2.0
    return math.inf


@njit(refcounts=False)
def fit_duration(x0, x1, tau0, max_speed, max_accel, c):
    """Smallest ``tau >= tau0`` at which the cubic from ``x0`` to ``x1`` keeps
    ``|v| <= max(max_speed, |v0|, |v1|)`` and ``|u| <= max_accel`` (compiled).

    The states' own speeds are allowed (a measured start above ``max_speed``), which makes
    a fitting duration exist for every pair. Writes the edge at the returned duration
    into ``c`` (2, 4). Infinite limits are skipped; ``tau0 <= 0`` is returned unchanged.
    """
    hermite_into(x0, x1, tau0, c)
    if tau0 <= 0.0:
        return tau0
    tau = tau0
    if max_speed < math.inf:
        vlim = max(max_speed, max(math.hypot(x0[2], x0[3]), math.hypot(x1[2], x1[3])))
        if edge_max_speed_scalar(c, tau) > vlim * (1.0 + FIT_TOL):
            tau = _fit_speed(x0, x1, tau, vlim, c)
            hermite_into(x0, x1, tau, c)
    if max_accel < math.inf and edge_max_control_scalar(c, tau) > max_accel * (1.0 + FIT_TOL):
        tau = _fit_accel(x0, x1, tau, max_accel, c)
        hermite_into(x0, x1, tau, c)
    return tau


@njit
def fit_durations(x0, x1, tau0, max_speed, max_accel, out):
    """:func:`fit_duration` for rows of ``x0``, ``x1`` (N, 4) and ``tau0`` (N,) into ``out``."""
    c = np.empty((2, 4))
    for i in range(x0.shape[0]):
        out[i] = fit_duration(x0[i], x1[i], tau0[i], max_speed, max_accel, c)
