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
from .._poly import depressed_quartic_candidates, depressed_quartic_candidates_scalar
from .._validation import as_states, positive_float
from ..errors import InvalidInputError
from ..trajectory import Trajectory, hermite_coeffs
from .limits import edge_max_control, edge_max_speed, fit_durations

#: Relative margin [-] by which the fifth quartic candidate (Newton from the biquadratic
#: root) must beat Ferrari's best to be taken: only where the closed form failed, so
#: that elsewhere both solvers keep returning the same root to rounding.
FIFTH_MARGIN = 1e-12

__all__ = ["DoubleIntegrator", "cost_at", "cost_at_pair", "solve_pair", "solve_tau"]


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
    five = depressed_quartic_candidates(-4.0 * r * q, 24.0 * r * b, -36.0 * r * a)
    cand = five[..., :4]
    # Rank Ferrari's candidates with the expanded form (cheap; its cancellation cannot
    # change which root is best by more than rounding), then evaluate the winner in e-form.
    inv = 1.0 / np.where(cand > 0.0, cand, 1.0)
    ranked = cand + r * inv * (4.0 * q[..., None] + inv * (-12.0 * b[..., None] + inv * 12.0 * a[..., None]))
    ranked = np.where(cand > 0.0, ranked, np.inf)
    k = np.argmin(ranked, axis=-1)[..., None]
    tau = np.take_along_axis(cand, k, axis=-1)[..., 0]
    # Equal states need no motion: tau* = 0, even when moving (c has no minimum at 0+).
    zero = (a == 0.0) & (v0x == v1x) & (v0y == v1y)
    tau = np.where(zero, 0.0, tau)
    cost = cost_at(x0, x1, tau, r)
    # The fifth candidate (see depressed_quartic_candidates) wins only by more than rounding.
    cost5 = cost_at(x0, x1, five[..., 4], r)
    better = ~zero & (cost5 < cost * (1.0 - FIFTH_MARGIN))
    return np.where(better, five[..., 4], tau), np.where(better, cost5, cost)


# ----------------------------------------------------------------------------------------
# Scalar kernels for the planner's compiled inner loop (same maths, one pair at a time).
# ----------------------------------------------------------------------------------------


@njit
def _cost_at_scalar(dpx, dpy, v0x, v0y, v1x, v1y, tau, r):
    if tau <= 0.0:
        return math.inf
    ex = dpx - 0.5 * tau * (v0x + v1x)
    ey = dpy - 0.5 * tau * (v0y + v1y)
    dvx = v1x - v0x
    dvy = v1y - v0y
    return tau + r * (12.0 * (ex * ex + ey * ey) / (tau * tau * tau) + (dvx * dvx + dvy * dvy) / tau)


@njit
def cost_at_pair(x0, x1, tau, r):
    """``c(tau)`` for one pair of states (4,) (compiled); ``inf`` for ``tau <= 0``."""
    return _cost_at_scalar(x1[0] - x0[0], x1[1] - x0[1], x0[2], x0[3], x1[2], x1[3], tau, r)


@njit
def solve_pair(x0, x1, r):
    """``(tau*, c(tau*))`` for one pair of states ``x0``, ``x1`` (4,), compiled.

    Mirrors :func:`solve_tau` exactly (same candidates, same polishing); the tests check
    that the two agree over many random pairs.
    """
    dpx = x1[0] - x0[0]
    dpy = x1[1] - x0[1]
    v0x, v0y, v1x, v1y = x0[2], x0[3], x1[2], x1[3]
    a = dpx * dpx + dpy * dpy
    b = dpx * (v0x + v1x) + dpy * (v0y + v1y)
    q = v0x * v0x + v0y * v0y + v0x * v1x + v0y * v1y + v1x * v1x + v1y * v1y
    if a == 0.0 and v0x == v1x and v0y == v1y:
        return 0.0, 0.0
    P = -4.0 * r * q
    Q = 24.0 * r * b
    S = -36.0 * r * a
    best_tau = 0.0
    best_cost = math.inf
    x0_, x1_, x2_, x3_, x4_ = depressed_quartic_candidates_scalar(P, Q, S)
    for x in (x0_, x1_, x2_, x3_):
        c = _cost_at_scalar(dpx, dpy, v0x, v0y, v1x, v1y, x, r)
        if c < best_cost:
            best_cost = c
            best_tau = x
    c = _cost_at_scalar(dpx, dpy, v0x, v0y, v1x, v1y, x4_, r)
    if c < best_cost * (1.0 - FIFTH_MARGIN):
        return x4_, c
    return best_tau, best_cost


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
        tau, cost = solve_tau(x0, x1, self.r)
        return tau[()], cost[()]

    def arrival_time(self, x0, x1) -> np.ndarray:
        """Optimal arrival time ``tau*`` [s]: the global minimiser of ``c(tau)`` over
        ``tau > 0`` (0 for equal states). Shapes (..., 4), (..., 4) -> (...)."""
        return self.solve(x0, x1)[0]

    def cost(self, x0, x1) -> np.ndarray:
        """Optimal cost ``c(tau*)`` (paper eq. for c(τ)). Shapes (..., 4) -> (...)."""
        return self.solve(x0, x1)[1]

    def cost_at(self, x0, x1, tau) -> np.ndarray:
        """``c(tau)`` at given durations (``inf`` where ``tau <= 0``)."""
        x0, x1 = self._pair(x0, x1)
        tau = np.asarray(tau, dtype=np.float64)
        if np.any(np.isnan(tau)):
            raise InvalidInputError("tau: expected numbers, got NaN")
        return cost_at(x0, x1, tau, self.r)[()]

    def steer(self, x0, x1, t0: float = 0.0) -> Trajectory:
        """The optimal trajectory from ``x0`` (at absolute time ``t0``) to ``x1``.

        A pair of equal states gives a zero-duration trajectory.
        """
        x0, x1 = self._pair(x0, x1)
        if x0.shape != (4,) or x1.shape != (4,):
            raise InvalidInputError(f"x0, x1: steer takes one pair of shape (4,), got {x0.shape} and {x1.shape}")
        t0 = float(t0)
        if not math.isfinite(t0):
            raise InvalidInputError(f"t0: expected a finite number, got {t0!r}")
        tau = float(self._fit(x0, x1)[0])
        coeffs = hermite_coeffs(x0, x1, tau)[None]
        return Trajectory._trusted(np.array([t0, t0 + tau]), coeffs)

    def _fit(self, x0: np.ndarray, x1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tau, cost = solve_tau(x0, x1, self.r)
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
