r"""Fixed-final-state, free-final-time optimal control of the 2-D double integrator.

Paper section II-E (after Webb & van den Berg 2013). With state ``x = [p, v]`` and input
``u = a``, the cost of a trajectory of duration ``tau`` is (paper eq. for c(π))

.. math:: c(\pi) = \int_0^\tau (1 + u^T R u)\, dt,\quad R = r I.

For a fixed ``tau`` the optimal cost (paper eq. for c(τ), with the Gramian G(τ)) is, per
axis, ``r (12 d^2 / tau^3 - 12 d dv / tau^2 + 4 dv^2 / tau)`` with ``d = dp - v0 tau``.
Completing the square gives the form we evaluate, free of cancellation:

.. math:: c(\tau) = \tau + r \sum_{axes} \left( \frac{12 e^2}{\tau^3} + \frac{dv^2}{\tau} \right),
          \qquad e = \Delta p - \tau \frac{v_0 + v_1}{2},\; dv = v_1 - v_0.

Setting the derivative (paper eq. for ċ(τ)) to zero and multiplying by ``tau^4`` gives a
quartic without a cubic term,

.. math:: \tau^4 - 4 r q\, \tau^2 + 24 r b\, \tau - 36 r a = 0,

with ``a = |Δp|²``, ``b = Δp·(v0 + v1)`` and ``q = |v0|² + v0·v1 + |v1|²``. It can have
three positive roots (two local minima); we solve it in closed form (Ferrari), evaluate
``c`` at every candidate and keep the global minimiser. The paper's implementation used
an unbracketed secant search instead, which could return a non-optimal root.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .._poly import (
    biquadratic_candidate_scalar,
    depressed_quartic_candidates,
    ferrari_four_scalar,
    nearly_biquadratic,
    nearly_biquadratic_scalar,
    resolvent_root_scalar,
)
from .._validation import as_array, as_states, describe, finite_float, positive_float
from ..errors import InvalidInputError
from ..trajectory import Trajectory, hermite_coeffs, representable
from .limits import edge_max_control, edge_max_speed, fit_durations

#: Relative margin [-] by which the fifth quartic candidate (Newton from the biquadratic
#: root) must beat Ferrari's best to be taken: only where the closed form failed, so
#: that elsewhere both solvers keep returning the same root to rounding.
FIFTH_MARGIN = 1e-12

#: Relative margin [-] by which :func:`cost_exceeds` must find ``c(τ) - limit`` positive
#: (of the largest term of ``τ³ c(τ)``) before it calls a pair dearer than ``limit``:
#: ~10⁴ times the rounding of the test's arithmetic.
EXCEEDS_MARGIN = 1e-12

__all__ = ["DoubleIntegrator", "cost_at", "cost_at_pair", "cost_exceeds", "solve_pair", "solve_scalars", "solve_tau"]


def _invariants(x0: np.ndarray, x1: np.ndarray):
    """``a = |Δp|²``, ``b = Δp·(v0 + v1)``, ``q = |v0|² + v0·v1 + |v1|²`` (axes unrolled:
    reductions over a length-2 axis cost more than the arithmetic)."""
    dx = x1[..., 0] - x0[..., 0]
    dy = x1[..., 1] - x0[..., 1]
    v0x, v0y, v1x, v1y = x0[..., 2], x0[..., 3], x1[..., 2], x1[..., 3]
    a = dx * dx + dy * dy
    b = dx * (v0x + v1x) + dy * (v0y + v1y)
    q = v0x * (v0x + v1x) + v0y * (v0y + v1y) + v1x * v1x + v1y * v1y
    return (dx, dy, v0x, v0y, v1x, v1y), a, b, q


def cost_at(x0: np.ndarray, x1: np.ndarray, tau: np.ndarray, r: float) -> np.ndarray:
    """``c(tau)`` for given durations (kernel: broadcasts, no checks); ``inf`` for ``tau <= 0``
    except that a pair of equal states costs 0 at ``tau = 0``."""
    (dx, dy, v0x, v0y, v1x, v1y), a, _, _ = _invariants(x0, x1)
    tau = np.asarray(tau, dtype=np.float64)
    pos = tau > 0.0
    ts = np.where(pos, tau, 1.0)
    ex = dx - 0.5 * ts * (v0x + v1x)
    ey = dy - 0.5 * ts * (v0y + v1y)
    dvx, dvy = v1x - v0x, v1y - v0y
    c = ts + r * (12.0 * (ex * ex + ey * ey) / ts**3 + (dvx * dvx + dvy * dvy) / ts)
    zero = (a == 0.0) & (dvx == 0.0) & (dvy == 0.0)
    return np.where(pos, c, np.where(zero & (tau == 0.0), 0.0, np.inf))


def solve_tau(x0: np.ndarray, x1: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Optimal arrival time ``tau*`` and cost ``c(tau*)`` for broadcast pairs (kernel).

    Equal states give ``(0, 0)`` (also when moving: no motion is needed, although
    ``c(tau)`` itself grows without bound as ``tau -> 0+``). Never NaN for finite input.
    """
    (_, _, v0x, v0y, v1x, v1y), a, b, q = _invariants(x0, x1)
    P, Q, S = -4.0 * r * q, 24.0 * r * b, -36.0 * r * a
    five = depressed_quartic_candidates(P, Q, S)
    cand = five[..., :4]
    # Rank Ferrari's candidates with the expanded form (cheap; its cancellation cannot
    # change which root is best by more than rounding), then evaluate the winner in e-form.
    inv = 1.0 / np.where(cand > 0.0, cand, 1.0)
    r_ = np.asarray(r)[..., None]  # r may hold one weight per pair (see DoubleIntegrator.solve)
    ranked = cand + r_ * inv * (4.0 * q[..., None] + inv * (-12.0 * b[..., None] + inv * 12.0 * a[..., None]))
    ranked = np.where(cand > 0.0, ranked, np.inf)
    k = np.argmin(ranked, axis=-1)[..., None]
    tau = np.take_along_axis(cand, k, axis=-1)[..., 0]
    # Equal states need no motion: tau* = 0, even when moving (c has no minimum at 0+).
    zero = (a == 0.0) & (v0x == v1x) & (v0y == v1y)
    tau = np.where(zero, 0.0, tau)
    cost = cost_at(x0, x1, tau, r)
    # The fifth candidate (see depressed_quartic_candidates) is tried where the quartic is
    # nearly biquadratic, and wins only by more than rounding.
    cost5 = cost_at(x0, x1, five[..., 4], r)
    better = ~zero & nearly_biquadratic(P, Q, S) & (cost5 < cost * (1.0 - FIFTH_MARGIN))
    return np.where(better, five[..., 4], tau), np.where(better, cost5, cost)


# ----------------------------------------------------------------------------------------
# Scalar kernels for the planner's compiled inner loop (same maths, one pair at a time).
# ----------------------------------------------------------------------------------------


@njit(refcounts=False)
def _cost_at_scalar(dpx, dpy, v0x, v0y, v1x, v1y, tau, r):
    if tau <= 0.0:
        return math.inf
    ex = dpx - 0.5 * tau * (v0x + v1x)
    ey = dpy - 0.5 * tau * (v0y + v1y)
    dvx = v1x - v0x
    dvy = v1y - v0y
    return tau + r * (12.0 * (ex * ex + ey * ey) / (tau * tau * tau) + (dvx * dvx + dvy * dvy) / tau)


@njit(refcounts=False)
def cost_at_pair(x0, x1, tau, r):
    """``c(tau)`` for one pair of states (4,) (compiled); ``inf`` for ``tau <= 0``."""
    return _cost_at_scalar(x1[0] - x0[0], x1[1] - x0[1], x0[2], x0[3], x1[2], x1[3], tau, r)


@njit(refcounts=False)
def solve_pair(x0, x1, r):
    """``(tau*, c(tau*))`` for one pair of states ``x0``, ``x1`` (4,), compiled.

    Mirrors :func:`solve_tau` exactly (same candidates, same polishing); the tests check
    that the two agree over many random pairs.
    """
    return solve_scalars(x1[0] - x0[0], x1[1] - x0[1], x0[2], x0[3], x1[2], x1[3], r)


@njit(refcounts=False)
def solve_scalars(dpx, dpy, v0x, v0y, v1x, v1y, r):
    """:func:`solve_pair` from the position step ``x1 - x0`` and the two velocities.

    The planner's neighbour search calls it on the rows of its node array, the steps
    taken in the query's direction.
    """
    a, P, Q, S = _quartic_of(dpx, dpy, v0x, v0y, v1x, v1y, r)
    if _equal_states(a, v0x, v0y, v1x, v1y):
        return 0.0, 0.0
    y = resolvent_root_scalar(P, Q, S)
    x0_, x1_, x2_, x3_ = ferrari_four_scalar(P, Q, S, y)
    tau, c = _best_of_four(dpx, dpy, v0x, v0y, v1x, v1y, r, x0_, x1_, x2_, x3_)
    return _with_fifth(dpx, dpy, v0x, v0y, v1x, v1y, r, P, Q, S, tau, c)


@njit(refcounts=False)
def solve_scalars_two(dpx, dpy, v0x, v0y, v1x, v1y, ex, ey, w0x, w0y, w1x, w1y, r):
    """:func:`solve_scalars` of two independent pairs at once (the second pair's step
    ``(ex, ey)`` and velocities ``w0``, ``w1``): ``(tau_1, c_1, tau_2, c_2)``, bit for bit
    what two calls return.

    The steps of the two solves alternate (both resolvent cubics, then both sets of
    candidates, then both choices), so the processor overlaps the two chains of dependent
    operations that bound one solve (~110 ns): ~88 ns per solve, measured over 300 000
    pairs of a grown tree; ~76 ns since the cube roots left ``pow`` and the fifth candidate
    is formed only where the quartic is nearly biquadratic (25 December).
    """
    a1, P1, Q1, S1 = _quartic_of(dpx, dpy, v0x, v0y, v1x, v1y, r)
    a2, P2, Q2, S2 = _quartic_of(ex, ey, w0x, w0y, w1x, w1y, r)
    y1 = resolvent_root_scalar(P1, Q1, S1)
    y2 = resolvent_root_scalar(P2, Q2, S2)
    p0, p1, p2, p3 = ferrari_four_scalar(P1, Q1, S1, y1)
    q0, q1, q2, q3 = ferrari_four_scalar(P2, Q2, S2, y2)
    tau1, c1 = _best_of_four(dpx, dpy, v0x, v0y, v1x, v1y, r, p0, p1, p2, p3)
    tau2, c2 = _best_of_four(ex, ey, w0x, w0y, w1x, w1y, r, q0, q1, q2, q3)
    tau1, c1 = _with_fifth(dpx, dpy, v0x, v0y, v1x, v1y, r, P1, Q1, S1, tau1, c1)
    tau2, c2 = _with_fifth(ex, ey, w0x, w0y, w1x, w1y, r, P2, Q2, S2, tau2, c2)
    if _equal_states(a1, v0x, v0y, v1x, v1y):  # (solved anyway, then set)
        tau1, c1 = 0.0, 0.0
    if _equal_states(a2, w0x, w0y, w1x, w1y):
        tau2, c2 = 0.0, 0.0
    return tau1, c1, tau2, c2


@njit(refcounts=False, inline="always")
def _positive(b0, b1, b2, b3, b4, tol):
    """Whether every Bernstein coefficient of a piece exceeds ``tol``."""
    return min(min(b0, b1), min(min(b2, b3), b4)) > tol


@njit(refcounts=False, inline="always")
def _halves(b0, b1, b2, b3, b4):
    """De Casteljau at the middle: the Bernstein coefficients of both halves of a piece
    (the left's five, then the right's last four; the middle value is shared)."""
    m01 = 0.5 * (b0 + b1)
    m12 = 0.5 * (b1 + b2)
    m23 = 0.5 * (b2 + b3)
    m34 = 0.5 * (b3 + b4)
    m012 = 0.5 * (m01 + m12)
    m123 = 0.5 * (m12 + m23)
    m234 = 0.5 * (m23 + m34)
    l3 = 0.5 * (m012 + m123)
    r1 = 0.5 * (m123 + m234)
    mid = 0.5 * (l3 + r1)
    return m01, m012, l3, mid, r1, m234, m34


@njit(refcounts=False, inline="always")
def _half_positive(b0, b1, b2, b3, b4, tol):
    """Whether a piece is proven positive, as it is or as two halves."""
    if _positive(b0, b1, b2, b3, b4, tol):
        return True
    m01, m012, l3, mid, r1, m234, m34 = _halves(b0, b1, b2, b3, b4)
    return _positive(b0, m01, m012, l3, mid, tol) and _positive(mid, r1, m234, m34, b4, tol)


@njit(refcounts=False)
def cost_exceeds(dpx, dpy, v0x, v0y, v1x, v1y, r, limit):
    """Whether ``c*(x0, x1) > limit`` is proven without solving (the arguments of
    :func:`solve_scalars`): ``True`` only where it holds; ``False`` proves nothing.

    A test far cheaper than the closed form (one square root; no cube root, no ``acos``),
    by the range bound of a polynomial's Bernstein form (Cargo & Shisha, "The Bernstein
    form of a polynomial", J. Res. NBS 70B, 1966):

    1. ``c(τ) >= τ + r|Δv|²/τ`` (the e-term of the module docstring is at least 0), so
       ``c(τ) <= limit`` needs ``τ² - limit τ + r|Δv|² <= 0``: a duration in
       ``[τ₋, τ₊]``, between that quadratic's roots (none: ``c* >= 2 sqrt(r)|Δv| > limit``).
    2. There ``τ³ (c(τ) - limit) = τ⁴ - limit τ³ + r(|Δv|² + 12|v̄|²) τ² - 24 r (v̄·Δp) τ
       + 12 r |Δp|²``, a quartic. Its Bernstein coefficients over an interval bound it from
       below there (the convex-hull property), so where all five are positive, so is the
       quartic, and ``c(τ) > limit`` on the whole interval. The interval is tried whole,
       then as halves, then as quarters (de Casteljau's subdivision).

    Rounding cannot turn a proven pair into one that :func:`solve_scalars` finds at or
    under ``limit``: the interval is widened by ``1e-9 limit`` on both sides (outside it
    ``τ + r|Δv|²/τ`` exceeds ``limit`` by more than ``1e-13 limit``), the coefficients
    must exceed :data:`EXCEEDS_MARGIN` times the quartic's largest term (so ``c(τ)``
    exceeds ``limit`` by about that much inside), and an interval too narrow for that
    (``2 sqrt(r) |Δv|`` within 5e-7 of ``limit``) proves nothing.

    The planner's neighbour walks ask it of the candidates whose lower bound is below
    the ``k``-th cost found so far; on the benchmark trees it proves ~90 % of those that
    are not among the ``k`` nearest (92 % at 1000 nodes, 89 % at 10 000), and the walks
    keep the same neighbours with a quarter fewer exact solves.
    """
    dvx = v1x - v0x
    dvy = v1y - v0y
    rq = r * (dvx * dvx + dvy * dvy)
    disc = limit * limit - 4.0 * rq
    if disc < -1e-6 * limit * limit:
        return True  # c* >= 2 sqrt(r)|Δv| > (1 + 5e-7) limit
    if not disc > 1e-6 * limit * limit:
        return False  # (also NaN, and an infinite limit)
    sd = math.sqrt(disc)
    widen = 1e-9 * limit
    lo = max(0.5 * (limit - sd) - widen, 0.0)
    hi = 0.5 * (limit + sd) + widen
    vbx = 0.5 * (v0x + v1x)
    vby = 0.5 * (v0y + v1y)
    a3 = -limit
    a2 = rq + 12.0 * r * (vbx * vbx + vby * vby)
    a1 = -24.0 * r * (vbx * dpx + vby * dpy)
    a0 = 12.0 * r * (dpx * dpx + dpy * dpy)
    tol = EXCEEDS_MARGIN * ((((hi + limit) * hi + a2) * hi + abs(a1)) * hi + a0)
    # Taylor coefficients of the quartic at lo, the step h folded in, then Bernstein's.
    h = hi - lo
    h2 = h * h
    b0 = (((lo + a3) * lo + a2) * lo + a1) * lo + a0
    c1 = (((4.0 * lo + 3.0 * a3) * lo + 2.0 * a2) * lo + a1) * h
    c2 = ((6.0 * lo + 3.0 * a3) * lo + a2) * h2
    c3 = (4.0 * lo + a3) * h2 * h
    b1 = b0 + 0.25 * c1
    b2 = b0 + 0.5 * c1 + c2 / 6.0
    b3 = b0 + 0.75 * c1 + 0.5 * c2 + 0.25 * c3
    b4 = b0 + c1 + c2 + c3 + h2 * h2
    if _positive(b0, b1, b2, b3, b4, tol):
        return True
    m01, m012, l3, mid, r1, m234, m34 = _halves(b0, b1, b2, b3, b4)
    if not mid > tol:
        return False  # (the quartic's value there, rounded: c(τ) may be at most the limit)
    return _half_positive(b0, m01, m012, l3, mid, tol) and _half_positive(mid, r1, m234, m34, b4, tol)


@njit(refcounts=False, inline="always")
def _equal_states(a, v0x, v0y, v1x, v1y):
    """Whether a pair with ``|Δp|² = a`` and velocities ``v0``, ``v1`` is one state twice:
    no motion is needed (``tau* = 0``, ``c* = 0``)."""
    return a == 0.0 and v0x == v1x and v0y == v1y


@njit(refcounts=False, inline="always")
def _quartic_of(dpx, dpy, v0x, v0y, v1x, v1y, r):
    """``|Δp|²`` and the depressed quartic ``τ^4 + P τ^2 + Q τ + S`` whose roots are the
    stationary durations of ``c(τ)`` (the paper's ċ(τ) = 0, times ``τ^4``)."""
    a = dpx * dpx + dpy * dpy
    b = dpx * (v0x + v1x) + dpy * (v0y + v1y)
    q = v0x * v0x + v0y * v0y + v0x * v1x + v0y * v1y + v1x * v1x + v1y * v1y
    return a, -4.0 * r * q, 24.0 * r * b, -36.0 * r * a


@njit(refcounts=False, inline="always")
def _best_of_four(dpx, dpy, v0x, v0y, v1x, v1y, r, x0_, x1_, x2_, x3_):
    """The cheapest of Ferrari's four candidates: ``(tau, c(tau))``."""
    best_tau = 0.0
    best_cost = math.inf
    for x in (x0_, x1_, x2_, x3_):
        c = _cost_at_scalar(dpx, dpy, v0x, v0y, v1x, v1y, x, r)
        if c < best_cost:
            best_cost = c
            best_tau = x
    return best_tau, best_cost


@njit(refcounts=False, inline="always")
def _with_fifth(dpx, dpy, v0x, v0y, v1x, v1y, r, P, Q, S, tau, cost):
    """Ferrari's best ``(tau, cost)``, or the fifth candidate where the quartic is nearly
    biquadratic (:func:`~kinoplan._poly.nearly_biquadratic`) and the fifth beats it by
    :data:`FIFTH_MARGIN`: ``(tau*, c*)``."""
    if not nearly_biquadratic_scalar(P, Q, S):
        return tau, cost
    x4 = biquadratic_candidate_scalar(P, Q, S)
    c = _cost_at_scalar(dpx, dpy, v0x, v0y, v1x, v1y, x4, r)
    if c < cost * (1.0 - FIFTH_MARGIN):
        return x4, c
    return tau, cost


# Inputs whose natural time scale lies outside [2^-_SCALE_BAND, 2^_SCALE_BAND] s are solved on
# an exactly rescaled copy: the closed form raises the time scale to the 12th power
# (resolvent discriminant), which overflows from |v| ~ 1e25 and underflows below ~1e-27.
_SCALE_BAND = 30


def _scaled_pairs(x0: np.ndarray, x1: np.ndarray, r: float):
    """Exact power-of-two rescaling of the pairs that need it.

    The problem is invariant under ``p -> p / lam``, ``v -> v mu / lam``, ``t -> t / mu``,
    ``r -> r lam^2 / mu^4`` with ``c -> c / mu`` (every term of c(π) scales alike). With
    ``mu`` the time scale ``max(|Δp|^(1/2) r^(1/4), |v| r^(1/2))`` and
    ``lam = mu^2 / sqrt(r)``, both rounded to powers of two (so the scaling is exact),
    the copy has ``|Δp|, |v| <= ~1`` and ``r ~ 1``. Returns ``None`` when no pair needs
    it, else ``(index, x0', x1', r', k, j)`` with ``index`` into the flattened batch:
    ``tau = tau' 2^k``, ``c = c' 2^k``, positions ``2^j`` and velocities ``2^(j - k)``
    times the copy's.
    """
    x0, x1 = np.broadcast_arrays(x0, x1)
    x0, x1 = x0.reshape(-1, 4), x1.reshape(-1, 4)
    with np.errstate(over="ignore"):
        dp = x1[:, :2] - x0[:, :2]  # exact, subnormals included, unless it overflows (then inf)
    p_max = np.max(np.abs(dp), axis=-1)
    v_max = np.maximum(np.max(np.abs(x0[:, 2:]), axis=-1), np.max(np.abs(x1[:, 2:]), axis=-1))
    lo, hi = 2.0**-_SCALE_BAND, 2.0**_SCALE_BAND
    # Equal states need no motion (tau* = 0, cost 0) at any scale: never rescaled.
    moving = ((p_max > 0.0) | (v_max > 0.0)) & ~np.all(x0 == x1, axis=-1)
    if lo <= r <= hi:
        extreme = moving & ((p_max > hi * hi) | (v_max > hi) | ((p_max < lo * lo) & (v_max < lo)))
    else:
        extreme = moving
    if not np.any(extreme):
        return None
    idx = np.flatnonzero(extreme)
    v0, v1 = x0[idx, 2:], x1[idx, 2:]
    # Where the difference overflows, use half of it (exact then: no subnormals involved).
    over = ~np.isfinite(dp[idx])
    hd = np.where(over, 0.5 * x1[idx, :2] - 0.5 * x0[idx, :2], dp[idx])
    shift = np.where(over, 1, 0)
    lr = math.log2(r)
    with np.errstate(divide="ignore"):
        lp = np.log2(np.max(np.abs(hd), axis=-1)) + np.any(over, axis=-1)  # log2 max |Δp|
        lv = np.log2(np.maximum(np.max(np.abs(v0), axis=-1), np.max(np.abs(v1), axis=-1)))
    k = np.rint(np.maximum(0.5 * lp + 0.25 * lr, lv + 0.5 * lr)).astype(np.int64)
    j = np.rint(2.0 * k - 0.5 * lr).astype(np.int64)
    s0 = np.zeros(hd.shape[:-1] + (4,))
    s1 = np.zeros(hd.shape[:-1] + (4,))
    s1[..., :2] = np.ldexp(hd, shift - j[..., None])
    s0[..., 2:] = np.ldexp(v0, (k - j)[..., None])
    s1[..., 2:] = np.ldexp(v1, (k - j)[..., None])
    r_s = np.ldexp(r, 2 * j - 4 * k)
    return idx, s0, s1, r_s, k, j


def _solve_exact(x0: np.ndarray, x1: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`solve_tau` for any finite input: extreme pairs go through :func:`_scaled_pairs`.

    Raises :class:`InvalidInputError` when ``tau*`` or its cost is beyond float64 (inf,
    or 0 for different states), instead of returning a value that is not the answer.
    """
    x0, x1 = np.broadcast_arrays(x0, x1)
    scaled = _scaled_pairs(x0, x1, r)
    if scaled is None:
        # A spurious candidate may overflow (never the best), and equal states at any speed
        # (forced to tau* = 0) may form inf - inf on the way.
        with np.errstate(over="ignore", invalid="ignore"):
            return solve_tau(x0, x1, r)
    with np.errstate(all="ignore"):  # the extreme pairs' unscaled values are replaced below
        tau, cost = solve_tau(x0, x1, r)
    idx, s0, s1, r_s, k, _ = scaled
    with np.errstate(over="ignore"):
        tau_s, cost_s = solve_tau(s0, s1, r_s)
    tau, cost = np.array(tau, dtype=np.float64).reshape(-1), np.array(cost, dtype=np.float64).reshape(-1)
    with np.errstate(over="ignore"):  # overflow is refused just below
        tau[idx] = np.ldexp(tau_s, k)
        cost[idx] = np.ldexp(cost_s, k)
    bad = ~np.isfinite(tau[idx]) | ~np.isfinite(cost[idx]) | (tau[idx] <= 0.0)
    if np.any(bad):
        first = idx[np.argmax(bad)]
        raise InvalidInputError(
            "x0, x1: expected a pair whose optimal arrival time and cost float64 can represent, got "
            f"x0 = {describe(x0.reshape(-1, 4)[first])}, x1 = {describe(x1.reshape(-1, 4)[first])} "
            f"(tau* = {tau[first]:.3g} s, cost {cost[first]:.3g})"
        )
    return tau.reshape(x0.shape[:-1]), cost.reshape(x0.shape[:-1])


class DoubleIntegrator:
    """The robot's translation as a 2-D double integrator with the paper's cost.

    Parameters
    ----------
    r : float
        Input weight in ``R = r I`` (paper: 1.5, 1.0, 0.5; the online experiment uses
        0.5). Larger ``r`` means gentler accelerations and later arrival: a *soft*
        limit on the input.
    max_speed, max_accel : float, keyword-only
        Optional *hard* limits on ``|v|`` [m/s] and ``|u|`` [m/s²] as Euclidean norms
        (what an omnidirectional base can do in any direction). Default: no limit. With
        a limit, :meth:`steer` returns the *fitted* edge: when the optimal edge at
        ``tau*`` breaks a limit, the same two states are joined by the fixed-time
        minimum-effort cubic of the smallest duration ``tau >= tau*`` that keeps both
        (:meth:`fit_time`), at cost ``c(tau) >= c(tau*)``. A state faster than
        ``max_speed`` (a measured start) raises the edge's speed limit to its own speed,
        so every pair has a fitting edge. :meth:`arrival_time` and :meth:`cost` stay the
        unconstrained optimum (a lower bound on the fitted cost).

    Examples
    --------
    >>> import kinoplan as kp
    >>> model = kp.DoubleIntegrator(r=0.5)
    >>> round(float(model.arrival_time([2.3, -2.3, 1.0, -1.0], [0, 0, 0, 0])), 8)
    4.84707681
    >>> model.arrival_time([[0, 0, 0, 0], [1, 0, 0, 0]], [0, 0, 0, 0])
    array([0.        , 2.05976714])

    With limits, an edge from rest to 1 m/s after 0.5 m fits at constant acceleration:

    >>> limited = kp.DoubleIntegrator(r=0.02, max_accel=1.0)
    >>> round(float(limited.fit_time([0, 0, 0, 0], [0.5, 0, 1, 0])), 12)
    1.0
    >>> limited.steer([0, 0, 0, 0], [0.5, 0, 1, 0]).max_control() <= 1.0 + 1e-12
    True
    """

    __slots__ = ("max_accel", "max_speed", "r")

    def __init__(self, r: float = 0.5, *, max_speed: float = math.inf, max_accel: float = math.inf):
        self.r = positive_float(r, "r")
        self.max_speed = positive_float(max_speed, "max_speed", allow_inf=True)
        self.max_accel = positive_float(max_accel, "max_accel", allow_inf=True)

    def __repr__(self) -> str:
        extra = ""
        if math.isfinite(self.max_speed):
            extra += f", max_speed={self.max_speed}"
        if math.isfinite(self.max_accel):
            extra += f", max_accel={self.max_accel}"
        return f"DoubleIntegrator(r={self.r}{extra})"

    @staticmethod
    def _pair(x0, x1) -> tuple[np.ndarray, np.ndarray]:
        x0 = as_states(x0, "x0")
        x1 = as_states(x1, "x1")
        try:
            np.broadcast_shapes(x0.shape, x1.shape)
        except ValueError:
            raise InvalidInputError(f"x0, x1: expected shapes that broadcast, got {x0.shape} and {x1.shape}") from None
        return x0, x1

    def solve(self, x0, x1) -> tuple[np.ndarray, np.ndarray]:
        """``(tau*, c(tau*))`` for state pairs (..., 4) -> (...), (...)."""
        x0, x1 = self._pair(x0, x1)
        tau, cost = _solve_exact(x0, x1, self.r)
        return tau[()], cost[()]

    def arrival_time(self, x0, x1) -> np.ndarray:
        """Optimal arrival time ``tau*`` [s]: the global minimiser of ``c(tau)`` over
        ``tau > 0`` (0 for equal states). Shapes (..., 4), (..., 4) -> (...).

        Exact (to rounding) for every finite pair whose answer float64 can hold, down to
        velocity differences of 1e-300 and up to positions of 1e300; a pair whose
        ``tau*`` or cost would overflow raises :class:`InvalidInputError`. Never NaN.
        """
        return self.solve(x0, x1)[0]

    def cost(self, x0, x1) -> np.ndarray:
        """Optimal cost ``c(tau*)`` (paper eq. for c(τ)). Shapes (..., 4) -> (...)."""
        return self.solve(x0, x1)[1]

    def cost_at(self, x0, x1, tau) -> np.ndarray:
        """``c(tau)`` at given durations [s] (``inf`` where ``tau <= 0`` and at ``tau = inf``;
        equal states cost 0 at ``tau = 0``, as for :meth:`solve`: equal velocities and
        positions closer than float64 can square, < 1.5e-162 m). ``tau`` broadcasts
        against the pairs."""
        x0, x1 = self._pair(x0, x1)
        tau = as_array(tau, "tau", finite=False)
        if np.any(np.isnan(tau)):
            raise InvalidInputError(f"tau: expected numbers (inf allowed), got {describe(tau)}")
        try:
            shape = np.broadcast_shapes(x0.shape[:-1], x1.shape[:-1], tau.shape)
        except ValueError:
            raise InvalidInputError(
                f"tau: expected a shape that broadcasts with the pairs {x0.shape[:-1]} and {x1.shape[:-1]}, "
                f"got {tau.shape}"
            ) from None
        x0, x1 = np.broadcast_to(x0, shape + (4,)), np.broadcast_to(x1, shape + (4,))
        tau = np.broadcast_to(tau, shape)
        with np.errstate(all="ignore"):
            c = np.array(cost_at(x0, x1, tau, self.r), dtype=np.float64).reshape(-1)
            scaled = _scaled_pairs(x0, x1, self.r)
            if scaled is not None:  # extreme scales: the same exact rescaling as solve()
                idx, s0, s1, r_s, k, _ = scaled
                tau_s = np.ldexp(tau.reshape(-1)[idx], -k)
                keep = tau_s > 0.0  # tau <= 0 (or below the copy's range): the kernel's answer holds
                c[idx[keep]] = np.ldexp(cost_at(s0[keep], s1[keep], tau_s[keep], r_s[keep]), k[keep])
        # tau = inf costs inf (the kernel forms inf - inf there); overflow is inf too.
        c = np.where(np.isinf(tau.reshape(-1)) | np.isnan(c), np.inf, c).reshape(shape)
        return c[()]

    def steer(self, x0, x1, t0: float = 0.0) -> Trajectory:
        """The optimal trajectory from ``x0`` (at absolute time ``t0``) to ``x1``.

        A pair of equal states gives a zero-duration trajectory.
        """
        x0, x1 = self._pair(x0, x1)
        if x0.shape != (4,) or x1.shape != (4,):
            raise InvalidInputError(f"x0, x1: steer takes one pair of shape (4,), got {x0.shape} and {x1.shape}")
        t0 = finite_float(t0, "t0")
        tau = float(self._fit(x0, x1)[0])
        # Limits fit the duration in the kernel at the input's own scale; without them,
        # extreme scales form the cubic on the exactly rescaled copy.
        limited = math.isfinite(self.max_speed) or math.isfinite(self.max_accel)
        scaled = None if limited else _scaled_pairs(x0, x1, self.r)
        if scaled is None:
            coeffs = hermite_coeffs(x0, x1, tau)[None]
        else:
            # Extreme scales: form the cubic on the rescaled copy (tau^3 would under- or
            # overflow here) and scale its coefficients back: c_n -> c_n 2^(j - n k).
            _, s0, s1, _, k, j = scaled
            k, j = int(k[0]), int(j[0])
            c = hermite_coeffs(s0[0], s1[0], math.ldexp(tau, -k))
            coeffs = np.empty((1, 2, 4))
            coeffs[0, :, 0] = x0[:2]
            coeffs[0, :, 1] = x0[2:]
            with np.errstate(over="ignore"):  # overflow is refused just below
                coeffs[0, :, 2] = np.ldexp(c[:, 2], j - 2 * k)
                coeffs[0, :, 3] = np.ldexp(c[:, 3], j - 3 * k)
        t_end = t0 + tau
        if not (math.isfinite(t_end) and bool(representable(coeffs, np.array([tau]))[0])):
            raise InvalidInputError(
                f"x0, x1: expected a pair whose steering cubic float64 can represent, got x0 = {describe(x0)}, "
                f"x1 = {describe(x1)} (tau* = {tau:.3g} s)"
            )
        return Trajectory._trusted(np.array([t0, t_end]), coeffs)

    def _fit(self, x0: np.ndarray, x1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tau, cost = _solve_exact(x0, x1, self.r)
        if math.isinf(self.max_speed) and math.isinf(self.max_accel):
            return tau, cost
        shape = tau.shape
        a = np.ascontiguousarray(np.broadcast_to(x0, shape + (4,)).reshape(-1, 4))
        b = np.ascontiguousarray(np.broadcast_to(x1, shape + (4,)).reshape(-1, 4))
        out = np.empty(a.shape[0])
        fit_durations(a, b, np.ascontiguousarray(tau.reshape(-1)), self.max_speed, self.max_accel, out)
        fitted = out.reshape(shape)
        return fitted, np.where(fitted == tau, cost, cost_at(x0, x1, fitted, self.r))

    def fit(self, x0, x1) -> tuple[np.ndarray, np.ndarray]:
        """``(tau, c(tau))`` of the fitted edges: the smallest ``tau >= tau*`` at which the
        fixed-time minimum-effort cubic keeps the limits, and its cost (see the class
        notes). Without limits this is :meth:`solve`. Shapes (..., 4) -> (...), (...)."""
        x0, x1 = self._pair(x0, x1)
        tau, cost = self._fit(x0, x1)
        return tau[()], cost[()]

    def fit_time(self, x0, x1) -> np.ndarray:
        """Duration [s] of the fitted edge (:meth:`fit`); ``tau*`` where it already fits.

        Speed-fitting durations form a ray ``[tau_v, inf)`` (found by Newton steps that
        approach it from the infeasible side, where the peak speed is convex in
        ``1/tau``); acceleration-fitting ones are bounded by roots of two depressed
        quartics (found in closed form). Shapes (..., 4), (..., 4) -> (...).
        """
        return self.fit(x0, x1)[0]

    def within_limits(self, x0, x1) -> np.ndarray:
        """Whether the unconstrained optimal edge ``x0 -> x1`` (at ``tau*``) keeps ``|v| <= max_speed`` and
        ``|u| <= max_accel`` over its whole duration (exact, per pair)."""
        x0, x1 = self._pair(x0, x1)
        tau, _ = solve_tau(x0, x1, self.r)
        c = hermite_coeffs(x0, x1, tau)
        ok = np.ones(tau.shape, dtype=bool)
        if math.isfinite(self.max_accel):
            ok &= edge_max_control(c, tau) <= self.max_accel * (1.0 + 1e-12)
        if math.isfinite(self.max_speed):
            ok &= edge_max_speed(c, tau) <= self.max_speed * (1.0 + 1e-12)
        return ok[()]
