"""Element-wise arithmetic leaves of cubic edges, written once for both back ends (internal).

Every leaf here is plain arithmetic on its arguments, without branches, so the same
function body runs on Python floats inside the compiled kernels (the ``*_jit`` names,
compiled by :func:`kinoplan._jit.njit`) and on numpy arrays in the vectorised paths (the
plain names, which broadcast by numpy rules). Where the compiled search and the array
search must differ (early exit against masks), the callers differ; the maths does not.

Only numpy ufuncs that Numba also compiles for scalars are used (``np.sqrt``,
``np.maximum``, ...); never ``np.where``, which returns an array in compiled code.
"""

from __future__ import annotations

from ._jit import njit

__all__ = [
    "bernstein6",
    "bernstein6_jit",
    "hermite_axis",
    "hermite_axis_jit",
    "hermite_into",
    "shift_scale",
    "shift_scale_jit",
    "square_add",
    "square_add_jit",
]


def hermite_axis(p0, v0, p1, v1, tau):
    """Power-basis ``(c2, c3)`` of the cubic on one axis from ``(p0, v0)`` to ``(p1, v1)``
    in ``tau > 0`` seconds; ``c0 = p0`` and ``c1 = v0``.

    For a fixed duration this is the minimum-effort double-integrator edge (Webb & van den
    Berg 2013, the paper's composite-state equation). The caller guards ``tau > 0``.
    """
    dp = p1 - p0
    c2 = (3.0 * dp - (2.0 * v0 + v1) * tau) / (tau * tau)
    c3 = (-2.0 * dp + (v0 + v1) * tau) / (tau * tau * tau)
    return c2, c3


hermite_axis_jit = njit(hermite_axis, refcounts=False)


def shift_scale(c0, c1, c2, c3, s, h):
    """Cubic ``c(s + h w)`` in powers of ``w`` (Taylor shift by ``s``, then scale by ``h``)."""
    d0 = c0 + s * (c1 + s * (c2 + s * c3))
    d1 = (c1 + s * (2.0 * c2 + 3.0 * s * c3)) * h
    d2 = (c2 + 3.0 * s * c3) * (h * h)
    d3 = c3 * (h * h * h)
    return d0, d1, d2, d3


shift_scale_jit = njit(shift_scale, refcounts=False)


def square_add(q0, q1, q2, q3, q4, q5, q6, d0, d1, d2, d3):
    """``q + d^2`` in powers of ``w`` for a cubic ``d`` (one axis of a squared distance)."""
    return (
        q0 + d0 * d0,
        q1 + 2.0 * d0 * d1,
        q2 + (2.0 * d0 * d2 + d1 * d1),
        q3 + 2.0 * (d0 * d3 + d1 * d2),
        q4 + (2.0 * d1 * d3 + d2 * d2),
        q5 + 2.0 * d2 * d3,
        q6 + d3 * d3,
    )


square_add_jit = njit(square_add, refcounts=False)


def bernstein6(p0, p1, p2, p3, p4, p5, p6):
    """Degree-6 Bernstein coefficients on [0, 1] of ``sum p_j w^j`` (7-tuple)."""
    return (
        p0,
        p0 + p1 / 6.0,
        p0 + p1 / 3.0 + p2 / 15.0,
        p0 + p1 / 2.0 + p2 / 5.0 + p3 / 20.0,
        p0 + p1 * (2.0 / 3.0) + p2 * (2.0 / 5.0) + p3 / 5.0 + p4 / 15.0,
        p0 + p1 * (5.0 / 6.0) + p2 * (2.0 / 3.0) + p3 / 2.0 + p4 / 3.0 + p5 / 6.0,
        p0 + p1 + p2 + p3 + p4 + p5 + p6,
    )


bernstein6_jit = njit(bernstein6, refcounts=False)


@njit(refcounts=False)
def hermite_into(x0, x1, tau, out):
    """Write the cubic (2, 4) from state ``x0`` to ``x1`` in ``tau`` seconds into ``out``
    (compiled); ``tau <= 0`` gives the constant-velocity stub of :func:`hermite_axis`'s
    numpy caller, ``c2 = c3 = 0``."""
    for ax in range(2):
        out[ax, 0] = x0[ax]
        out[ax, 1] = x0[2 + ax]
        if tau > 0.0:
            c2, c3 = hermite_axis_jit(x0[ax], x0[2 + ax], x1[ax], x1[2 + ax], tau)
            out[ax, 2] = c2
            out[ax, 3] = c3
        else:
            out[ax, 2] = 0.0
            out[ax, 3] = 0.0
