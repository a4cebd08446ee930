"""Exact first-contact kernels: cubic robot edges against moving discs and the field.

Kernel signatures (the planner calls these from its own Numba code)::

    edge_first_contact(c, t_start, duration,
                       piece_lo, piece_hi, piece_origin, piece_coeffs,
                       piece_radius, piece_growth, piece_owner, field) -> float

    edges_first_contact(coeffs, t_start, durations, <the same 8 packed arrays>) -> ndarray (M,)

``c`` is one edge, float64 (2, 4): power-basis cubic position per axis in the edge's
local time ``s = t - t_start`` (the layout of :attr:`kinoplan.Trajectory.coeffs`);
``t_start`` and ``duration`` are floats [s]. The eight packed arrays are the fields of
:class:`PackedWorld`, in order, as returned by ``World.packed()``, so a call reads
``edge_first_contact(c, t_start, duration, *world.packed())``:

========================  ============  ==================================================
``piece_lo, piece_hi``    float64 (P,)  time window of each motion piece [s] (may be ±inf)
``piece_origin``          float64 (P,)  local-time origin of the piece [s]
``piece_coeffs``          float64 (P,2,4)  centre cubic per axis in ``u = t - origin``
``piece_radius``          float64 (P,)  obstacle radius + robot radius at ``u = 0`` [m]
``piece_growth``          float64 (P,)  rate of change of that radius [m/s]
``piece_owner``           int64 (P,)    index of the obstacle the piece belongs to
``field``                 float64 (4,)  ``x_min, x_max, y_min, y_max`` [m]; ±inf: unbounded
========================  ============  ==================================================

The return value is the earliest absolute time in ``[t_start, t_start + duration]`` at
which the robot's centre is within (``<=``) the radius sum of an obstacle, or on or
beyond a field line; ``inf`` when there is none. Never NaN.

Method
------
On the part ``[A, B]`` of the edge inside a piece's window, put ``t = A + (B - A) w`` with
``w`` in [0, 1]. With ``d(w)`` the robot centre minus the obstacle centre (a cubic per
axis) and ``R(w)`` the radius sum (affine)::

    f(w) = |d(w)|^2 - R(w)^2                 (degree 6; contact where f <= 0)

A field line gives a cubic, e.g. ``g(w) = x_max - x(w)``, handled as a degree-6
polynomial with zero top coefficients. In the Bernstein basis on [0, 1],
``f(w) = sum_i b_i C(6, i) w^i (1 - w)^(6 - i)``, the curve lies in the convex hull of its
coefficients (Farouki & Rajan, "On the numerical condition of polynomials in Bernstein
form", CAGD 1987), so:

* all ``b_i > 0``  certifies ``f > 0`` on the whole interval: no contact (the common case,
  about 80 % of (edge, obstacle) pairs among ten robots on the MSL field);
* ``b_0 = f(0) <= 0`` is an exact contact at the interval's start;
* ``b_0 > 0 > b_6`` with a single sign change in the ``b_i``: by Descartes' rule of signs
  in Bernstein form (``f`` has at most as many roots in (0, 1) as sign changes, of the
  same parity) ``f`` has exactly one root there and is positive before it. It is solved by
  safeguarded Illinois regula falsi to :data:`ROOT_TOLERANCE`, keeping the side where
  ``f > 0``, so the time is never late;
* ``b_6 = 0`` with ``b_0 .. b_5 > 0``: the first contact is exactly the interval's end;
* otherwise the interval is split in halves by de Casteljau's algorithm and the halves
  are examined left first. An interval narrower than :data:`TIME_RESOLUTION` that is still
  uncertain (a graze: two roots closer than that, or none with ``min f`` within rounding
  of zero) reports its start: the hull is then within ``O(h^2)`` of ``f``, so the distance
  there is within nanometres of contact.

Nothing is sampled, so nothing tunnels: the paper's check of ten chords per edge against
obstacle snapshots could miss a fast crossing between samples; this cannot. A reported
time is at most :data:`TIME_RESOLUTION` before the first contact (usually
:data:`ROOT_TOLERANCE`) and never after it, up to floating-point rounding of ``f``.

The numpy path :func:`first_contact_batch` runs the same subdivision tree breadth first,
vectorised over every remaining (edge, piece) interval, one level per iteration, with the
same floating-point operations in the same order, so it returns the very same bits (the
tests check this on thousands of edges). It uses no BLAS: small matrix products through a
multi-threaded BLAS cost milliseconds on a loaded machine.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._cubic import bernstein6, bernstein6_jit, shift_scale, shift_scale_jit, square_add, square_add_jit
from .._jit import njit

__all__ = [
    "MAX_LEVEL",
    "ROOT_TOLERANCE",
    "TIME_RESOLUTION",
    "PackedWorld",
    "bernstein_pairs",
    "edge_first_contact",
    "edges_first_contact",
    "first_contact_batch",
    "pair_polynomials",
]

#: Width [s] at which an interval whose Bernstein hull still touches zero is reported as a
#: contact at its start. The task's tolerance is 1 ms / 1 mm; 10 us costs about 17 levels
#: on a 1 s edge and leaves a margin of two orders of magnitude.
TIME_RESOLUTION = 1e-5

#: Accuracy [s] of the root solve for an interval with a single sign change: the reported
#: time is at most this much before the true first contact, never after it.
ROOT_TOLERANCE = 1e-12

#: Iteration cap of that root solve (Illinois steps, then bisection steps); it converges in
#: about ten steps, and 40 forced bisections alone shrink any bracket by 10^-12.
ROOT_ITERATIONS = 80

#: Subdivision depth cap (an interval of 2^-MAX_LEVEL of its edge is always small enough);
#: only reached for edges longer than 2^60 TIME_RESOLUTION (~10^13 s), i.e. never in practice.
MAX_LEVEL = 60
#: Rows of the work array of :func:`edge_first_contact_into`: the subdivision stack and a scratch row.
CONTACT_ROWS = MAX_LEVEL + 4

DEGREE = 6


class PackedWorld(NamedTuple):
    """All obstacles and the field as plain arrays, for the kernels (see module docstring).

    Obstacle ``k`` contributes one or more motion pieces (``piece_owner == k``); the radii
    already include the robot's radius, so the robot is a point against them.
    """

    piece_lo: np.ndarray
    piece_hi: np.ndarray
    piece_origin: np.ndarray
    piece_coeffs: np.ndarray
    piece_radius: np.ndarray
    piece_growth: np.ndarray
    piece_owner: np.ndarray
    field: np.ndarray


# ---------------------------------------------------------------------------------------
# Scalar kernel (Numba-compiled; plain Python when JIT is disabled)
# ---------------------------------------------------------------------------------------


# The arithmetic leaves (shift-scale of a cubic, squared distance, power to Bernstein)
# live in kinoplan._cubic, written once for this scalar kernel and the numpy path below.
_shift_scale = shift_scale_jit


@njit(refcounts=False)
def _store_bernstein(p0, p1, p2, p3, p4, p5, p6, buf):
    """Write the degree-6 Bernstein coefficients of ``sum p_j w^j`` to ``buf[0, 2:9]``."""
    b0, b1, b2, b3, b4, b5, b6 = bernstein6_jit(p0, p1, p2, p3, p4, p5, p6)
    buf[0, 2] = b0
    buf[0, 3] = b1
    buf[0, 4] = b2
    buf[0, 5] = b3
    buf[0, 6] = b4
    buf[0, 7] = b5
    buf[0, 8] = b6


@njit(refcounts=False)
def _positive(buf, row, stop):
    """True when the Bernstein coefficients ``buf[row, 2:stop]`` are all > 0 (NaN is not):
    ``stop = 9`` certifies the whole interval, ``stop = 8`` all but the last coefficient."""
    for i in range(2, stop):
        if not buf[row, i] > 0.0:
            return False
    return True


@njit(refcounts=False)
def _sign_variations(buf, row):
    """Sign changes in ``buf[row, 2:9]`` ignoring zeros; 99 if any is NaN."""
    count = 0
    last = 0.0
    for i in range(2, 9):
        b = buf[row, i]
        if b > 0.0 or b < 0.0:
            if last != 0.0 and (b > 0.0) != (last > 0.0):
                count += 1
            last = b
        elif b != 0.0:
            return 99
    return count


@njit(refcounts=False)
def _bernstein_value(buf, row, w):
    """de Casteljau evaluation of the polynomial in ``buf[row, 2:9]`` at ``w`` (uses the scratch row)."""
    scratch = buf.shape[0] - 1
    for i in range(2, 9):
        buf[scratch, i] = buf[row, i]
    u = 1.0 - w
    for r in range(1, 7):
        for i in range(2, 9 - r):
            buf[scratch, i] = u * buf[scratch, i] + w * buf[scratch, i + 1]
    return buf[scratch, 2]


@njit(refcounts=False)
def _single_root(buf, row, a, h):
    """The one root of ``f`` on ``[a, a + h]`` (``f(a) > 0 > f(a + h)``, one sign change).

    Illinois regula falsi (Dowell & Jarratt, BIT 1971) on the bracket, safeguarded by
    bisection. Returns the bracket's left end, where ``f > 0``: at most
    :data:`ROOT_TOLERANCE` before the root, never after it.
    """
    lo = 0.0
    hi = 1.0
    f_lo = buf[row, 2]
    f_hi = buf[row, 8]
    side = 0
    tol = ROOT_TOLERANCE / h if h > 0.0 else 1.0
    for it in range(ROOT_ITERATIONS):
        if hi - lo <= tol:
            break
        w = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if it >= ROOT_ITERATIONS // 2 or not (lo < w < hi):
            w = 0.5 * (lo + hi)
        # Stay tol/2 inside the bracket, so a guess on a near-zero end still shrinks it.
        w = min(max(w, lo + 0.5 * tol), hi - 0.5 * tol)
        f_w = _bernstein_value(buf, row, w)
        if f_w > 0.0:
            lo = w
            f_lo = f_w
            if side == 1:
                f_hi *= 0.5
            side = 1
        elif f_w < 0.0:
            hi = w
            f_hi = f_w
            if side == -1:
                f_lo *= 0.5
            side = -1
        else:
            lo = w  # an exact zero is a contact
            break
    return a + lo * h


@njit(refcounts=False)
def _earliest_nonpositive(buf, a0, h0, limit):
    """Earliest ``t`` in ``[a0, a0 + h0]`` with ``f(t) <= 0``, searching only before ``limit``.

    ``buf[0, 2:9]`` holds the Bernstein coefficients of ``f`` on the interval. Rows of
    ``buf`` form a stack ``(a, h, b_0..b_6, level)``; the last row is scratch. Depth first,
    left half first, so the first terminal interval found is the earliest.
    """
    scratch = buf.shape[0] - 1
    buf[0, 0] = a0
    buf[0, 1] = h0
    buf[0, 9] = 0.0
    top = 1
    while top > 0:
        top -= 1
        a = buf[top, 0]
        h = buf[top, 1]
        if a >= limit:
            return math.inf  # everything left on the stack lies further right
        if buf[top, 2] <= 0.0:
            return a  # exact: f(a) <= 0 and every earlier interval was certified
        if _positive(buf, top, 9):
            continue
        if buf[top, 8] < 0.0 and _sign_variations(buf, top) == 1:
            return _single_root(buf, top, a, h)  # exactly one root, f > 0 before it
        if buf[top, 8] == 0.0 and _positive(buf, top, 8):
            return a + h  # f > 0 on [a, a + h) and f(a + h) = 0
        level = buf[top, 9]
        if h <= TIME_RESOLUTION or level >= MAX_LEVEL or top + 2 >= scratch:
            return a
        # de Casteljau at 1/2: right half into row `top`, left half into row `top + 1`.
        for i in range(2, 9):
            buf[scratch, i] = buf[top, i]
        buf[top + 1, 2] = buf[scratch, 2]
        buf[top, 8] = buf[scratch, 8]
        for r in range(1, 7):
            for i in range(2, 9 - r):
                buf[scratch, i] = 0.5 * (buf[scratch, i] + buf[scratch, i + 1])
            buf[top + 1, 2 + r] = buf[scratch, 2]
            buf[top, 8 - r] = buf[scratch, 8 - r]
        half = 0.5 * h
        buf[top + 1, 0] = a
        buf[top + 1, 1] = half
        buf[top + 1, 9] = level + 1.0
        buf[top, 0] = a + half
        buf[top, 1] = half
        buf[top, 9] = level + 1.0
        top += 2
    return math.inf


@njit(refcounts=False)
def _field_first_contact(c, t_start, duration, field, buf, best):
    """Earliest time the centre is on or beyond a field line, before ``best``."""
    for ax in range(2):
        lo = field[2 * ax]
        hi = field[2 * ax + 1]
        x0, x1, x2, x3 = _shift_scale(c[ax, 0], c[ax, 1], c[ax, 2], c[ax, 3], 0.0, duration)
        for side in range(2):
            bound = hi if side == 0 else lo
            if not math.isfinite(bound):
                continue
            sign = -1.0 if side == 0 else 1.0  # g = hi - x  or  g = x - lo
            _store_bernstein(sign * (x0 - bound), sign * x1, sign * x2, sign * x3, 0.0, 0.0, 0.0, buf)
            if _positive(buf, 0, 9):
                continue
            t = _earliest_nonpositive(buf, t_start, duration, best)
            if t < best:
                best = t
    return best


@njit
def edge_first_contact(
    c,
    t_start,
    duration,
    piece_lo,
    piece_hi,
    piece_origin,
    piece_coeffs,
    piece_radius,
    piece_growth,
    piece_owner,
    field,
):
    """Earliest contact time of one cubic edge with the packed world, or ``inf``.

    Parameters
    ----------
    c : ndarray, float64 (2, 4)
        The edge's power-basis cubic per axis in local time ``s = t - t_start``.
    t_start, duration : float
        Absolute start time and duration of the edge [s] (``duration >= 0``).
    piece_lo, ..., field
        The fields of :class:`PackedWorld`, in order (``*world.packed()``).

    Returns
    -------
    float
        Earliest absolute time in ``[t_start, t_start + duration]`` with
        ``|p(t) - centre_j(t)| <= radius_j(t)`` for some piece ``j``, or with the centre on
        or beyond a field line; ``inf`` if none. See the module docstring for the method.
    """
    buf = np.empty((CONTACT_ROWS, 10))
    return edge_first_contact_into(
        c, t_start, duration, piece_lo, piece_hi, piece_origin, piece_coeffs, piece_radius, piece_growth,
        piece_owner, field, buf,
    )  # fmt: skip


@njit(refcounts=False)
def edge_first_contact_into(
    c,
    t_start,
    duration,
    piece_lo,
    piece_hi,
    piece_origin,
    piece_coeffs,
    piece_radius,
    piece_growth,
    piece_owner,
    field,
    buf,
):
    """:func:`edge_first_contact` with its work array ``buf`` (:data:`CONTACT_ROWS`, 10)
    given, so that it allocates nothing (the planner's loop keeps one in its scratch)."""
    best = _field_first_contact(c, t_start, duration, field, buf, math.inf)
    t_end = t_start + duration
    for j in range(piece_lo.shape[0]):
        a = max(t_start, piece_lo[j])
        b = min(t_end, piece_hi[j])
        if not a <= b or a >= best:
            continue
        h = b - a
        s_r = a - t_start
        s_o = a - piece_origin[j]
        p0 = p1 = p2 = p3 = p4 = p5 = p6 = 0.0
        for ax in range(2):
            r0, r1, r2, r3 = _shift_scale(c[ax, 0], c[ax, 1], c[ax, 2], c[ax, 3], s_r, h)
            o0, o1, o2, o3 = _shift_scale(
                piece_coeffs[j, ax, 0], piece_coeffs[j, ax, 1], piece_coeffs[j, ax, 2], piece_coeffs[j, ax, 3], s_o, h
            )
            p0, p1, p2, p3, p4, p5, p6 = square_add_jit(p0, p1, p2, p3, p4, p5, p6, r0 - o0, r1 - o1, r2 - o2, r3 - o3)
        rad0 = piece_radius[j] + piece_growth[j] * s_o
        rad1 = piece_growth[j] * h
        _store_bernstein(p0 - rad0 * rad0, p1 - 2.0 * rad0 * rad1, p2 - rad1 * rad1, p3, p4, p5, p6, buf)
        if _positive(buf, 0, 9):
            continue
        t = _earliest_nonpositive(buf, a, h, best)
        if t < best:
            best = t
    return best


@njit
def edges_first_contact(
    coeffs,
    t_start,
    durations,
    piece_lo,
    piece_hi,
    piece_origin,
    piece_coeffs,
    piece_radius,
    piece_growth,
    piece_owner,
    field,
):
    """:func:`edge_first_contact` for ``M`` edges: ``coeffs`` (M, 2, 4), times (M,) -> (M,);
    one work array serves them all."""
    m = coeffs.shape[0]
    out = np.empty(m)
    buf = np.empty((CONTACT_ROWS, 10))
    for k in range(m):
        out[k] = edge_first_contact_into(
            coeffs[k],
            t_start[k],
            durations[k],
            piece_lo,
            piece_hi,
            piece_origin,
            piece_coeffs,
            piece_radius,
            piece_growth,
            piece_owner,
            field,
            buf,
        )
    return out


# ---------------------------------------------------------------------------------------
# Vectorised numpy path: the same arithmetic, element for element, on coefficient-major
# arrays (coefficient index first, one contiguous row per coefficient). No BLAS: a small
# matrix product through a multi-threaded BLAS costs milliseconds on a busy machine, and
# elementwise operations in the kernel's order make both paths agree to the last bit.
# ---------------------------------------------------------------------------------------


_shift_scale_rows = shift_scale  # the same leaf, on arrays


def _bernstein_rows(p0, p1, p2, p3, p4, p5, p6) -> np.ndarray:
    """Vectorised :func:`_store_bernstein`: power rows -> Bernstein coefficients (7, N)."""
    return np.stack(bernstein6(p0, p1, p2, p3, p4, p5, p6))


def pair_polynomials(
    coeffs: np.ndarray, t_start: np.ndarray, durations: np.ndarray, packed: PackedWorld
) -> tuple[np.ndarray, ...]:
    """Squared centre distance and radius sum of every (edge, piece) pair that overlaps.

    For the part ``[a, a + h]`` of edge ``e`` inside the window of piece ``j``, with
    ``t = a + h w``::

        q(w) = |p_e(t) - centre_j(t)|^2 = sum_k q[k] w^k        (degree 6)
        R(w) = rad0 + rad1 w                                    (radius sum)

    Returns
    -------
    e, j : ndarray, int64 (N,)
        Edge and piece index of each pair.
    a, h : ndarray (N,)
        Interval start and width [s].
    q : ndarray (7, N)
        Power coefficients of ``q`` in ``w``, coefficient-major.
    rad0, rad1 : ndarray (N,)
        Radius sum coefficients [m].
    """
    t_end = t_start + durations
    lo = np.maximum(t_start[:, None], packed.piece_lo[None, :])
    hi = np.minimum(t_end[:, None], packed.piece_hi[None, :])
    e, j = np.nonzero(lo <= hi)
    a = lo[e, j]
    h = hi[e, j] - a
    s_r = a - t_start[e]
    s_o = a - packed.piece_origin[j]
    rc = np.ascontiguousarray(coeffs.transpose(1, 2, 0))[:, :, e]  # (2, 4, N)
    oc = np.ascontiguousarray(packed.piece_coeffs.transpose(1, 2, 0))[:, :, j]
    q = np.zeros((DEGREE + 1, e.size))
    for ax in range(2):
        r0, r1, r2, r3 = _shift_scale_rows(rc[ax, 0], rc[ax, 1], rc[ax, 2], rc[ax, 3], s_r, h)
        o0, o1, o2, o3 = _shift_scale_rows(oc[ax, 0], oc[ax, 1], oc[ax, 2], oc[ax, 3], s_o, h)
        q[:] = square_add(*q, r0 - o0, r1 - o1, r2 - o2, r3 - o3)
    rad0 = packed.piece_radius[j] + packed.piece_growth[j] * s_o
    rad1 = packed.piece_growth[j] * h
    return e, j, a, h, q, rad0, rad1


def bernstein_pairs(
    coeffs: np.ndarray, t_start: np.ndarray, durations: np.ndarray, packed: PackedWorld
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Bernstein coefficients of every (edge, constraint) contact polynomial.

    Constraints are the pieces whose window meets the edge (``f = q - R^2``, see
    :func:`pair_polynomials`) and the finite field lines (``g = x_max - x`` etc.).

    Returns
    -------
    edge : ndarray, int64 (N,)
        Edge index of each row.
    piece : ndarray, int64 (N,)
        Piece index, or ``-1`` for a field line.
    a, h : ndarray (N,)
        Start and width [s] of the interval each row covers.
    bern : ndarray (7, N)
        Degree-6 Bernstein coefficients on that interval, coefficient-major
        (``<= 0`` somewhere: contact).
    """
    m = coeffs.shape[0]
    e, j, a, h, q, rad0, rad1 = pair_polynomials(coeffs, t_start, durations, packed)
    parts = [(e, j, a, h, _bernstein_rows(q[0] - rad0 * rad0, q[1] - 2.0 * rad0 * rad1, q[2] - rad1 * rad1, *q[3:]))]
    zero = np.zeros(m)
    edges = np.arange(m)
    for ax in range(2):
        x0, x1, x2, x3 = _shift_scale_rows(
            coeffs[:, ax, 0], coeffs[:, ax, 1], coeffs[:, ax, 2], coeffs[:, ax, 3], zero, durations
        )
        for side in range(2):
            bound = packed.field[2 * ax + 1 - side]  # the kernel's order: hi, then lo
            if not math.isfinite(bound):
                continue
            sign = -1.0 if side == 0 else 1.0
            bern = _bernstein_rows(sign * (x0 - bound), sign * x1, sign * x2, sign * x3, zero, zero, zero)
            parts.append((edges, np.full(m, -1), t_start, durations, bern))
    e, j, a, h = (np.concatenate([p[k] for p in parts]) for k in range(4))
    return e, j, a, h, np.concatenate([p[4] for p in parts], axis=1)


def _certified_np(bern: np.ndarray) -> np.ndarray:
    """Columns of ``bern`` (7, N) with every coefficient > 0 (NaN is not)."""
    return np.all(bern > 0.0, axis=0)


def _sign_variations_np(bern: np.ndarray) -> np.ndarray:
    """Sign changes per column of ``bern`` (7, N), zeros skipped; 99 where a column has NaN."""
    count = np.zeros(bern.shape[1], dtype=np.int64)
    last = np.zeros(bern.shape[1])
    for b in bern:
        nonzero = (b > 0.0) | (b < 0.0)
        count += nonzero & (last != 0.0) & ((b > 0.0) != (last > 0.0))
        last = np.where(nonzero, b, last)
    return np.where(np.isnan(bern).any(axis=0), 99, count)


def _split_np(bern: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """de Casteljau at 1/2 of every column: (left, right) halves, the kernel's operations."""
    s = bern.copy()
    left = np.empty_like(bern)
    right = np.empty_like(bern)
    left[0] = s[0]
    right[DEGREE] = s[DEGREE]
    for r in range(1, DEGREE + 1):
        for i in range(DEGREE + 1 - r):
            s[i] = 0.5 * (s[i] + s[i + 1])
        left[r] = s[0]
        right[DEGREE - r] = s[DEGREE - r]
    return left, right


def _bernstein_value_np(bern: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Vectorised :func:`_bernstein_value`: columns of ``bern`` (7, N) at ``w`` (N,)."""
    s = bern.copy()
    u = 1.0 - w
    for r in range(1, DEGREE + 1):
        for i in range(DEGREE + 1 - r):
            s[i] = u * s[i] + w * s[i + 1]
    return s[0]


def _single_root_np(bern: np.ndarray, a: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Vectorised :func:`_single_root`, the same steps column by column."""
    n = bern.shape[1]
    lo = np.zeros(n)
    hi = np.ones(n)
    f_lo = bern[0].copy()
    f_hi = bern[DEGREE].copy()
    side = np.zeros(n, dtype=np.int64)
    active = np.ones(n, dtype=bool)
    with np.errstate(divide="ignore"):
        tol_all = np.where(h > 0.0, ROOT_TOLERANCE / np.where(h > 0.0, h, 1.0), 1.0)
    for it in range(ROOT_ITERATIONS):
        active &= hi - lo > tol_all
        rows = np.nonzero(active)[0]
        if rows.size == 0:
            break
        l, u, fl, fu, tol = lo[rows], hi[rows], f_lo[rows], f_hi[rows], tol_all[rows]
        with np.errstate(invalid="ignore", divide="ignore"):
            w = (l * fu - u * fl) / (fu - fl)
        if it >= ROOT_ITERATIONS // 2:
            w = 0.5 * (l + u)
        else:
            w = np.where((l < w) & (w < u), w, 0.5 * (l + u))
        w = np.minimum(np.maximum(w, l + 0.5 * tol), u - 0.5 * tol)
        f_w = _bernstein_value_np(bern[:, rows], w)
        pos, neg = f_w > 0.0, f_w < 0.0
        sd = side[rows]
        lo[rows] = np.where(neg, l, w)  # f > 0, or an exact zero (a contact): move lo
        f_lo[rows] = np.where(pos, f_w, np.where(neg & (sd == -1), 0.5 * fl, fl))
        hi[rows] = np.where(neg, w, u)
        f_hi[rows] = np.where(neg, f_w, np.where(pos & (sd == 1), 0.5 * fu, fu))
        side[rows] = np.where(pos, 1, np.where(neg, -1, sd))
        active[rows[~pos & ~neg]] = False
    return a + lo * h


def first_contact_batch(
    coeffs: np.ndarray, t_start: np.ndarray, durations: np.ndarray, packed: PackedWorld
) -> np.ndarray:
    """Vectorised first contact of ``M`` edges: ``coeffs`` (M, 2, 4), times (M,) -> (M,).

    The subdivision tree of :func:`edge_first_contact`, explored breadth first: each
    iteration handles one level for every uncertain interval of every edge at once and
    drops intervals that start after the earliest contact already bounded for their edge.
    Intervals with a single sign change are set aside, bounding their edge's contact by
    their end, and solved together at the end. Kernel: inputs are trusted.
    """
    m = coeffs.shape[0]
    best = np.full(m, math.inf)  # earliest contact found (interval starts)
    bound = np.full(m, math.inf)  # ... or bounded (ends of single-root intervals)
    if m == 0:
        return best
    e, _, a, h, bern = bernstein_pairs(coeffs, t_start, durations, packed)
    keep = ~_certified_np(bern)  # the common case ends here
    e, a, h, bern = e[keep], a[keep], h[keep], bern[:, keep]
    single = []  # (edge, a, h, bern) of intervals with exactly one root
    level = 0
    while e.size:
        hit = bern[0] <= 0.0
        uncertain = ~_certified_np(bern) & ~hit
        one = uncertain & (bern[DEGREE] < 0.0)
        one[one] = _sign_variations_np(bern[:, one]) == 1
        if one.any():
            single.append((e[one], a[one], h[one], bern[:, one]))
            np.minimum.at(bound, e[one], a[one] + h[one])
        uncertain &= ~one
        at_end = uncertain & (bern[DEGREE] == 0.0) & np.all(bern[:DEGREE] > 0.0, axis=0)
        if at_end.any():  # f > 0 before the end and f(end) = 0: contact at the end
            np.minimum.at(best, e[at_end], a[at_end] + h[at_end])
            np.minimum.at(bound, e[at_end], a[at_end] + h[at_end])
        uncertain &= ~at_end
        terminal = uncertain & ((h <= TIME_RESOLUTION) | (level >= MAX_LEVEL))
        done = hit | terminal
        if done.any():
            np.minimum.at(best, e[done], a[done])
            np.minimum.at(bound, e[done], a[done])
        keep = uncertain & ~terminal
        keep[keep] = a[keep] < bound[e[keep]]
        e, a, h, bern = e[keep], a[keep], h[keep], bern[:, keep]
        if not e.size:
            break
        half = 0.5 * h
        left, right = _split_np(bern)
        e = np.concatenate([e, e])
        a = np.concatenate([a, a + half])
        h = np.concatenate([half, half])
        bern = np.concatenate([left, right], axis=1)
        level += 1
    if single:
        se, sa, sh = (np.concatenate([p[k] for p in single]) for k in range(3))
        sb = np.concatenate([p[3] for p in single], axis=1)
        keep = sa < bound[se]  # a root after another contact's bound cannot be first
        np.minimum.at(best, se[keep], _single_root_np(sb[:, keep], sa[keep], sh[keep]))
    return best
