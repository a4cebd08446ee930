"""Vectorised closed-form polynomial roots used by the kernels (internal).

Everything here works elementwise on arrays of coefficients and loops over nothing.
Non-real roots come back as the real part of the complex pair (callers evaluate their
objective at every candidate and keep the best, so a spurious candidate is harmless);
NaN is never produced for finite input.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import bits_float, float_bits, njit

__all__ = [
    "biquadratic_candidate_scalar",
    "cardano_root_scalar",
    "depressed_quartic_candidates",
    "depressed_quartic_candidates_scalar",
    "ferrari_four_scalar",
    "largest_cubic_root_scalar",
    "largest_real_cubic_root",
    "nearly_biquadratic",
    "nearly_biquadratic_scalar",
    "real_cbrt",
    "real_cubic_roots",
    "resolvent_root_scalar",
]

_TWO_PI_3 = 2.0 * np.pi / 3.0

#: Added to a third of a positive double's bits, the bits of a first guess of its cube root,
#: within 3.3 % over the whole normal range (the exponent divides by three; the constant
#: restores its bias and centres the mantissa's error). The bias of Kahan's cube-root
#: method: fdlibm's ``cbrt`` uses its high 32 bits, ``0x2A9F7893 = (1023 - 1023/3 -
#: 0.0330624) 2^20``.
_CBRT_BITS_BIAS = 0x2A9F7893782DA1CE
#: Magnitudes outside this range :func:`real_cbrt` scales into it first: its iteration
#: cubes the estimate, which must stay a normal double.
_CBRT_RANGE = (1e-290, 1e290)

#: Newton steps that polish the fifth quartic candidate (from ``sqrt(-P)``, see
#: :func:`depressed_quartic_candidates`); Ferrari's four get one each.
BIQUADRATIC_NEWTON_STEPS = 4
#: How nearly biquadratic a quartic must be for the solvers to try the fifth candidate
#: (:func:`nearly_biquadratic`): ~13 times the largest ratio at which it was ever needed.
BIQUADRATIC_CONDITION = 1e-5
_BIQUADRATIC_CONDITION_2 = BIQUADRATIC_CONDITION * BIQUADRATIC_CONDITION


def _depressed_cubic_real_roots(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Real roots of ``z^3 + p z + q = 0``, shape (..., 3), sorted descending.

    Three real roots use the trigonometric form; one real root uses Cardano and repeats
    it in the other slots.
    """
    p = np.asarray(p, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    disc = q * q / 4.0 + p * p * p / 27.0
    three = disc < 0.0  # implies p < 0
    # Trigonometric branch (three real roots).
    m = 2.0 * np.sqrt(np.where(three, -p / 3.0, 1.0))
    arg = np.where(three, 3.0 * q / (np.where(three, p, -1.0) * m), 0.0)
    phi = np.arccos(np.clip(arg, -1.0, 1.0)) / 3.0
    trig = m[..., None] * np.cos(phi[..., None] - _TWO_PI_3 * np.arange(3))
    # Cardano branch (one real root).
    one = _cardano_root(p, q, np.where(three, 0.0, disc))[..., None] * np.ones(3)
    roots = np.where(three[..., None], trig, one)
    return -np.sort(-roots, axis=-1)


def _cardano_root(p: np.ndarray, q: np.ndarray, disc: np.ndarray) -> np.ndarray:
    """:func:`cardano_root_scalar` on arrays (``np.cbrt`` for the cube root)."""
    t = -q / 2.0 - np.copysign(np.sqrt(disc), q)
    a = np.cbrt(t)
    nonzero = a != 0.0
    return np.where(nonzero, a - p / (3.0 * np.where(nonzero, a, 1.0)), 0.0)


def real_cubic_roots(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Real root candidates of ``a s^3 + b s^2 + c s + d``, shape (..., 3).

    Degenerate leading coefficients fall back to the quadratic / linear formula; slots
    without a real root hold a repeat of a real one (or 0 when there is none).
    """
    a, b, c, d = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (a, b, c, d)))
    scale = np.maximum.reduce([np.abs(a), np.abs(b), np.abs(c), np.abs(d)])
    cubic = np.abs(a) > 1e-12 * scale
    sa = np.where(cubic, a, 1.0)
    B, C, D = b / sa, c / sa, d / sa
    p = C - B * B / 3.0
    q = 2.0 * B**3 / 27.0 - B * C / 3.0 + D
    roots3 = _depressed_cubic_real_roots(p, q) - (B / 3.0)[..., None]
    # Two Newton steps polish the closed form (cancellation in Cardano / arccos).
    for _ in range(2):
        f = ((sa[..., None] * roots3 + b[..., None]) * roots3 + c[..., None]) * roots3 + d[..., None]
        df = (3.0 * sa[..., None] * roots3 + 2.0 * b[..., None]) * roots3 + c[..., None]
        step = np.where(np.abs(df) > 1e-300, f / np.where(df == 0.0, 1.0, df), 0.0)
        roots3 = np.where(cubic[..., None], roots3 - step, roots3)
    # Quadratic / linear fallback.
    quad = np.abs(b) > 1e-12 * scale
    disc = np.maximum(c * c - 4.0 * b * d, 0.0)
    sb = np.where(quad, b, 1.0)
    r1 = (-c + np.sqrt(disc)) / (2.0 * sb)
    r2 = (-c - np.sqrt(disc)) / (2.0 * sb)
    lin = np.where(np.abs(c) > 0.0, -d / np.where(c == 0.0, 1.0, c), 0.0)
    low = np.where(quad[..., None], np.stack([r1, r2, r2], axis=-1), lin[..., None] * np.ones(3))
    return np.where(cubic[..., None], roots3, low)


def largest_real_cubic_root(b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Largest real root of the monic cubic ``y^3 + b y^2 + c y + d``, Newton-polished.

    Only the largest root is formed (no sort): the ``k = 0`` trigonometric root when there
    are three real roots, Cardano's root otherwise.
    """
    p = c - b * b / 3.0
    q = 2.0 * b**3 / 27.0 - b * c / 3.0 + d
    disc = q * q / 4.0 + p * p * p / 27.0
    three = disc < 0.0
    m = 2.0 * np.sqrt(np.where(three, -p / 3.0, 0.0))
    arg = np.clip(3.0 * q / np.where(three, p * m, -1.0), -1.0, 1.0)
    z = np.where(three, m * np.cos(np.arccos(arg) / 3.0), _cardano_root(p, q, np.where(three, 0.0, disc)))
    y = z - b / 3.0
    f = ((y + b) * y + c) * y + d
    df = (3.0 * y + 2.0 * b) * y + c
    return np.where(df > 0.0, y - f / np.where(df > 0.0, df, 1.0), y)


def depressed_quartic_candidates(P: np.ndarray, Q: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Root candidates of ``x^4 + P x^2 + Q x + S = 0`` by Ferrari's method, shape (..., 5).

    Write the quartic as ``(x^2 + y)^2 = (w x - h)^2`` with ``w = sqrt(2y - P)`` and
    ``h = sign(Q) sqrt(y^2 - S)``, where ``y`` is the largest root of the resolvent cubic
    ``y^3 - (P/2) y^2 - S y + (P S / 2 - Q^2 / 8) = 0`` (it satisfies ``2y >= P``).
    Taking ``h`` from ``y^2 - S`` rather than ``Q / (2w)`` keeps the biquadratic case
    ``Q = 0`` (where ``w`` may vanish) exact. Every real root is among the candidates;
    each of them is polished by one Newton step on the quartic.

    The fifth candidate, :data:`BIQUADRATIC_NEWTON_STEPS` Newton steps from ``sqrt(-P)``
    (the root of the biquadratic limit ``Q, S -> 0``), catches what the closed form loses
    when the resolvent's root is ill-conditioned there (nearly equal moving states:
    ``Q`` and ``S`` tiny, the roots near 0 and ``±sqrt(-P)``; the closed form was then off
    by up to 1e-2 and the minimum cost by up to 40 %). The solvers try it only there
    (:func:`nearly_biquadratic`).
    """
    y = largest_real_cubic_root(-P / 2.0, -S, P * S / 2.0 - Q * Q / 8.0)
    w = np.sqrt(np.maximum(2.0 * y - P, 0.0))
    h = np.where(Q < 0.0, -1.0, 1.0) * np.sqrt(np.maximum(y * y - S, 0.0))
    d1 = np.sqrt(np.maximum(w * w - 4.0 * (y + h), 0.0))  # x^2 - w x + (y + h) = 0
    d2 = np.sqrt(np.maximum(w * w - 4.0 * (y - h), 0.0))  # x^2 + w x + (y - h) = 0
    x = np.stack(
        [(w + d1) / 2.0, (w - d1) / 2.0, (-w + d2) / 2.0, (-w - d2) / 2.0, np.sqrt(np.maximum(-P, 0.0))], axis=-1
    )
    P4, Q4, S4 = P[..., None], Q[..., None], S[..., None]
    steps = np.array([1, 1, 1, 1, BIQUADRATIC_NEWTON_STEPS])
    for step in range(BIQUADRATIC_NEWTON_STEPS):
        x2 = x * x
        f = (x2 + P4) * x2 + Q4 * x + S4
        df = (4.0 * x2 + 2.0 * P4) * x + Q4
        ok = (df != 0.0) & (step < steps)
        x = np.where(ok, x - f / np.where(ok, df, 1.0), x)
    return x


@njit(refcounts=False, inline="always")
def _cbrt_normal(a):
    """The cube root of ``a`` in :data:`_CBRT_RANGE`: a first guess from the bits
    (:data:`_CBRT_BITS_BIAS`, ~5 correct bits), two steps of Halley's iteration ``y <- y
    (y^3 + 2a) / (2y^3 + a)`` (each triples the correct bits; the ratio formed first, so
    nothing over- or underflows) and one of Newton's on ``y^3 = a`` for the last bits."""
    y = bits_float(float_bits(a) // 3 + _CBRT_BITS_BIAS)
    y3 = y * y * y
    y = y * ((y3 + 2.0 * a) / (2.0 * y3 + a))
    y3 = y * y * y
    y = y * ((y3 + 2.0 * a) / (2.0 * y3 + a))
    return y - (y * y * y - a) / (3.0 * y * y)


@njit(refcounts=False, inline="always")
def real_cbrt(x):
    """The real cube root of ``x``, within 3 ulp of numpy's ``cbrt`` (``tests/test_poly.py``:
    20 000 values from 1e-289 to 1e289 and 4000 beyond; ``pow(|x|, 1/3)``, whose exponent
    is not exactly a third, is up to ~14 ulp off there, and ~2.8 times as slow: 18.5
    against 6.5 ns in a compiled loop).

    :func:`_cbrt_normal` on ``|x|``; a magnitude outside :data:`_CBRT_RANGE` (subnormals
    included) is first scaled by ``2^(±999)``, exactly, and its root by ``2^(∓333)``.
    Zero, infinities and NaN come back as they are. The arithmetic is the same as Python
    and compiled (:func:`kinoplan._jit.float_bits`), so both give the same bits.
    """
    a = abs(x)
    if a > _CBRT_RANGE[0] and a < _CBRT_RANGE[1]:
        y = _cbrt_normal(a)
    elif a >= _CBRT_RANGE[1] and a < math.inf:
        y = _cbrt_normal(a * 2.0**-999) * 2.0**333
    elif a > 0.0 and a <= _CBRT_RANGE[0]:
        y = _cbrt_normal(a * 2.0**999) * 2.0**-333
    else:
        return x  # the cube root of ±0 and ±inf, and NaN
    return math.copysign(y, x)


@njit(refcounts=False, inline="always")
def cardano_root_scalar(p, q, disc):
    """The real root of ``z^3 + p z + q`` where it has only one, that is where ``disc =
    q^2/4 + p^3/27 >= 0``: Cardano's ``z = u^(1/3) + v^(1/3)`` with ``u, v = -q/2 ±
    sqrt(disc)``, with one cube root (:func:`real_cbrt`) instead of two: ``t``, the one of
    ``u``, ``v`` of larger magnitude, is formed without cancellation, and the other cube
    root follows from the product ``u^(1/3) v^(1/3) = -p/3``. (The sum itself still
    cancels where the root is small beside ``sqrt(|p|/3)``; the callers polish the root
    by Newton's method.)"""
    t = -q / 2.0 - math.copysign(math.sqrt(disc), q)
    a = real_cbrt(t)
    if a == 0.0:
        return 0.0  # t = 0: q = 0 and disc = 0, so p = 0 (a triple root at 0)
    return a - p / (3.0 * a)


@njit(refcounts=False)
def largest_cubic_root_scalar(b, c, d):
    """:func:`largest_real_cubic_root` for one monic cubic ``y^3 + b y^2 + c y + d`` (compiled)."""
    p = c - b * b / 3.0
    q = 2.0 * b * b * b / 27.0 - b * c / 3.0 + d
    disc = q * q / 4.0 + p * p * p / 27.0
    if disc < 0.0:
        m = 2.0 * math.sqrt(-p / 3.0)
        arg = 3.0 * q / (p * m)
        arg = min(1.0, max(-1.0, arg))
        z = m * math.cos(math.acos(arg) / 3.0)
    else:
        z = cardano_root_scalar(p, q, disc)
    y = z - b / 3.0
    f = ((y + b) * y + c) * y + d
    df = (3.0 * y + 2.0 * b) * y + c
    if df > 0.0:
        y -= f / df
    return y


@njit(refcounts=False)
def _polish_quartic(x, P, Q, S, steps):
    for _ in range(steps):
        x2 = x * x
        f = (x2 + P) * x2 + Q * x + S
        df = (4.0 * x2 + 2.0 * P) * x + Q
        if df != 0.0:
            x -= f / df
    return x


@njit(refcounts=False)
def depressed_quartic_candidates_scalar(P, Q, S):
    """:func:`depressed_quartic_candidates` for one quartic ``x^4 + P x^2 + Q x + S``
    (compiled): the five candidates, each polished by Newton steps: Ferrari's four
    (:func:`ferrari_four_scalar`) and the biquadratic one
    (:func:`biquadratic_candidate_scalar`)."""
    x0, x1, x2, x3 = ferrari_four_scalar(P, Q, S, resolvent_root_scalar(P, Q, S))
    return x0, x1, x2, x3, biquadratic_candidate_scalar(P, Q, S)


@njit(refcounts=False, inline="always")
def resolvent_root_scalar(P, Q, S):
    """``y``, the largest root of the resolvent cubic ``y^3 - (P/2) y^2 - S y + (P S / 2 -
    Q^2 / 8)`` of ``x^4 + P x^2 + Q x + S`` (:func:`depressed_quartic_candidates`), the
    input of :func:`ferrari_four_scalar`."""
    return largest_cubic_root_scalar(-P / 2.0, -S, P * S / 2.0 - Q * Q / 8.0)


@njit(refcounts=False, inline="always")
def ferrari_four_scalar(P, Q, S, y):
    """Ferrari's four polished candidates of :func:`depressed_quartic_candidates_scalar`,
    given ``y``, the largest root of its resolvent cubic. (A separate step so that two
    solves can compute both resolvents first and overlap them,
    :func:`~kinoplan.dynamics.double_integrator.solve_scalars_two`.)"""
    w = math.sqrt(max(2.0 * y - P, 0.0))
    h = math.sqrt(max(y * y - S, 0.0))
    if Q < 0.0:
        h = -h
    d1 = math.sqrt(max(w * w - 4.0 * (y + h), 0.0))
    d2 = math.sqrt(max(w * w - 4.0 * (y - h), 0.0))
    return (
        _polish_quartic((w + d1) / 2.0, P, Q, S, 1),
        _polish_quartic((w - d1) / 2.0, P, Q, S, 1),
        _polish_quartic((-w + d2) / 2.0, P, Q, S, 1),
        _polish_quartic((-w - d2) / 2.0, P, Q, S, 1),
    )


@njit(refcounts=False, inline="always")
def biquadratic_candidate_scalar(P, Q, S):
    """The fifth candidate: :data:`BIQUADRATIC_NEWTON_STEPS` Newton steps on the quartic
    from ``sqrt(-P)``, the root of its biquadratic part (see
    :func:`depressed_quartic_candidates`)."""
    return _polish_quartic(math.sqrt(max(-P, 0.0)), P, Q, S, BIQUADRATIC_NEWTON_STEPS)


def nearly_biquadratic(P, Q, S):
    """Whether the quartic ``x^4 + P x^2 + Q x + S`` is so nearly biquadratic that
    Ferrari's closed form may miss a root: ``|S| <= c P^2`` and ``Q^2 <= c^2 |P|^3`` with
    ``c =`` :data:`BIQUADRATIC_CONDITION` (both ratios are free of units). Scalars or
    arrays (elementwise); :func:`nearly_biquadratic_scalar` is the compiled form.

    Only there do the solvers form and try the fifth candidate
    (:func:`biquadratic_candidate_scalar`). Elsewhere it never beats Ferrari's best by the
    solvers' margin: over 2 000 000 pairs of nearly equal moving states it won only
    where the larger ratio was below ~8e-7, and never in 900 000 pairs of a grown planner
    tree, whose ratios are all above 1e-4 (``tests/dynamics/test_double_integrator.py``
    checks it). Skipping it there saves ~18 of ~90 ns of a paired solve.
    """
    return (abs(S) <= BIQUADRATIC_CONDITION * (P * P)) & (Q * Q <= _BIQUADRATIC_CONDITION_2 * (abs(P) * (P * P)))


nearly_biquadratic_scalar = njit(refcounts=False, inline="always")(nearly_biquadratic)
