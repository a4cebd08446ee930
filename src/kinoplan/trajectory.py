"""Piecewise-cubic translational trajectories in absolute time.

A :class:`Trajectory` is what the planner returns and the tracker follows: a chain of
edges, each the optimal double-integrator trajectory between two states (paper eq. for
the composite state). On every edge the input ``u`` is affine in time, so the position
is an exact cubic per axis; we store it in the power basis of the edge's local time
``s = t - knots[k]``::

    p(s) = c0 + c1 s + c2 s^2 + c3 s^3,   v = p',   u = p''

``coeffs`` has shape (n, 2, 4): edge, axis (x, y), power. ``knots`` has shape (n + 1,)
and holds absolute times; ``t0 = knots[0]`` is the time of the world snapshot the
trajectory was planned in (or a later time for a re-timed remainder).

Usable time range. Knots are float64 seconds on the caller's clock, so a time ``t`` is
resolved to ``|t| * 2.2e-16`` s, and an edge loses that much of its duration when its
end is stored. Evaluated at its end, a trajectory then misses its end state by about
``speed * |t| * 2.2e-16`` in position and ``|u| * |t| * 2.2e-16`` in velocity. For
``|t| <= 1e9`` s (32 years: any monotonic clock, and Unix time until 2286) that is below
1e-6 m and 1e-6 m/s at the speeds of a soccer robot; at ``|t| = 1e12`` it is ~0.1 mm, at
``1e15`` ~0.07 m/s. Keep ``t0`` below 1e9 s (e.g. seconds since the robot started).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._cubic import hermite_axis
from ._validation import as_array, as_states, describe, finite_float, nonnegative_float
from .errors import InvalidInputError

__all__ = ["MAX_SAMPLES", "Trajectory", "hermite_coeffs", "representable"]

#: Most points :meth:`Trajectory.sample` returns (80 MB of states); a ``dt`` that would
#: give more is refused rather than exhausting memory.
MAX_SAMPLES = 2_500_000


def hermite_coeffs(x0: np.ndarray, x1: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Cubic coefficients, shape (..., 2, 4), of the unique cubic per axis that leaves
    state ``x0`` and reaches ``x1`` after ``tau`` seconds.

    For a fixed duration this is the minimum-effort double-integrator trajectory, so with
    ``tau = tau*`` it is the paper's optimal trajectory (its composite-state equation).
    ``tau == 0`` gives a constant-velocity stub (``c2 = c3 = 0``). Kernel: no checks.
    """
    x0 = np.asarray(x0, dtype=np.float64)
    x1 = np.asarray(x1, dtype=np.float64)
    tau = np.asarray(tau, dtype=np.float64)[..., None]
    p0, v0 = x0[..., :2], x0[..., 2:]
    p1, v1 = x1[..., :2], x1[..., 2:]
    shape = np.broadcast_shapes(p0.shape, p1.shape, tau.shape)
    out = np.zeros(shape + (4,))
    out[..., 0] = p0
    out[..., 1] = v0
    c2, c3 = hermite_axis(p0, v0, p1, v1, np.where(tau > 0.0, tau, 1.0))  # the kernels' leaf
    out[..., 2] = np.where(tau > 0.0, c2, 0.0)
    out[..., 3] = np.where(tau > 0.0, c3, 0.0)
    return out


def _poly_eval(c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Evaluate position, velocity and acceleration of cubics ``c`` (..., 2, 4) at ``s``."""
    s = s[..., None]
    pos = c[..., 0] + s * (c[..., 1] + s * (c[..., 2] + s * c[..., 3]))
    vel = c[..., 1] + s * (2.0 * c[..., 2] + 3.0 * s * c[..., 3])
    acc = 2.0 * c[..., 2] + 6.0 * s * c[..., 3]
    return pos, vel, acc


#: Below this ``m (1 + H)³`` no edge's bound in :func:`representable` can overflow
#: (its 4 times 10 times it is still 4e297).
_ROOM = 1e296


def all_fit(largest: float, longest: float) -> bool:
    """Whether every edge whose coefficients are at most ``largest`` in magnitude and
    whose duration is at most ``longest`` is :func:`representable`, by the shared bound
    ``10 m (1 + H)³`` (False means only: not proven so; False for inf and NaN)."""
    return longest < 1e90 and largest * (1.0 + longest) ** 3 < _ROOM


def hold_arrays(state: np.ndarray, t0: float, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Knots and coefficients of :meth:`Trajectory.hold` (one constant-velocity edge from
    ``state`` over ``[t0, t0 + duration]``), unchecked."""
    c = np.zeros((1, 2, 4))
    c[0, :, 0] = state[:2]
    c[0, :, 1] = state[2:]
    return np.array([t0, t0 + duration]), c


def representable(coeffs: np.ndarray, durations: np.ndarray) -> np.ndarray:
    """Per edge, whether position, velocity and acceleration stay finite in float64.

    Bounds each on the edge by the sum of its terms' magnitudes (``sum |c_n| h^n`` for the
    position, and likewise for the derivatives), with a factor 4 of head room for the
    intermediate sums of Horner's rule. ``coeffs`` (n, 2, 4), ``durations`` (n,) -> (n,).

    First, for all edges at once: with ``m`` the largest ``|c_n|`` and ``H`` the longest
    ``|h|``, the three sums are at most ``10 m (1 + H)³``; where that is far from
    overflowing, every edge passes (a plan's few edges: ~10 instead of ~35 µs).
    """
    c = np.abs(np.asarray(coeffs, dtype=np.float64))
    h = np.asarray(durations, dtype=np.float64)[:, None]
    if c.size and h.size and all_fit(float(c.max()), float(np.abs(h).max())):
        return np.ones(h.shape[0], dtype=bool)
    with np.errstate(over="ignore", invalid="ignore"):
        pos = c[..., 0] + h * (c[..., 1] + h * (c[..., 2] + h * c[..., 3]))
        vel = c[..., 1] + h * (2.0 * c[..., 2] + 3.0 * h * c[..., 3])
        acc = 2.0 * c[..., 2] + 6.0 * h * c[..., 3]
        bound = 4.0 * (pos + vel + acc)
    return np.all(np.isfinite(bound), axis=-1) & np.all(np.isfinite(c), axis=(-2, -1))


class Trajectory:
    """A translational trajectory ``(x, y, vx, vy)(t)`` made of cubic edges.

    Parameters
    ----------
    knots : array_like, shape (n + 1,)
        Absolute times of the edge boundaries [s], non-decreasing.
    coeffs : array_like, shape (n, 2, 4)
        Power-basis coefficients of each edge's position in its local time.

    Examples
    --------
    >>> import kinoplan as kp
    >>> traj = kp.Trajectory.from_states([[0, 0, 0, 0], [1, 0, 0, 0]], [0.0, 2.0])
    >>> traj.duration
    2.0
    >>> traj.state([0.0, 1.0, 5.0]).shape
    (3, 4)
    >>> traj.state(1.0)
    array([0.5 , 0.  , 0.75, 0.  ])
    """

    __slots__ = ("_coeffs", "_knots")

    def __init__(self, knots, coeffs):
        knots = as_array(knots, "knots")
        coeffs = as_array(coeffs, "coeffs")
        if knots.ndim != 1 or knots.size < 2:
            raise InvalidInputError(f"knots: expected shape (n + 1,) with n >= 1, got {knots.shape}")
        if coeffs.shape != (knots.size - 1, 2, 4):
            raise InvalidInputError(
                f"coeffs: expected shape ({knots.size - 1}, 2, 4) to match {knots.size} knots, got {coeffs.shape}"
            )
        steps = np.diff(knots)
        if np.any(steps < 0.0):
            k = int(np.argmax(steps < 0.0))
            raise InvalidInputError(f"knots: expected non-decreasing times, got {knots[k]!r} then {knots[k + 1]!r}")
        if not np.all(np.isfinite(steps)):
            raise InvalidInputError(f"knots: expected durations float64 can hold, got a span of {describe(knots)}")
        ok = representable(coeffs, steps)
        if not np.all(ok):
            k = int(np.argmin(ok))
            raise InvalidInputError(
                f"coeffs: expected edges whose position, velocity and acceleration float64 can hold, "
                f"got edge {k} of {steps[k]!r} s with coefficients {describe(coeffs[k])}"
            )
        self._knots = knots
        self._coeffs = coeffs
        self._knots.setflags(write=False)
        self._coeffs.setflags(write=False)

    # -- construction ------------------------------------------------------------------

    @classmethod
    def _trusted(cls, knots: np.ndarray, coeffs: np.ndarray) -> Trajectory:
        """Build without checks (kernels and the planner use this)."""
        self = object.__new__(cls)
        self._knots = np.ascontiguousarray(knots, dtype=np.float64)
        self._coeffs = np.ascontiguousarray(coeffs, dtype=np.float64)
        self._knots.setflags(write=False)
        self._coeffs.setflags(write=False)
        return self

    @classmethod
    def from_states(cls, states, times) -> Trajectory:
        """The cubic chain through ``states`` (n + 1, 4) at absolute ``times`` (n + 1,)."""
        states = as_states(states, "states")
        times = as_array(times, "times")
        if states.ndim != 2 or states.shape[0] < 2:
            raise InvalidInputError(f"states: expected shape (n + 1, 4) with n >= 1, got {states.shape}")
        if times.shape != (states.shape[0],):
            raise InvalidInputError(f"times: expected shape ({states.shape[0]},) to match states, got {times.shape}")
        steps = np.diff(times)
        if np.any(steps < 0.0):
            k = int(np.argmax(steps < 0.0))
            raise InvalidInputError(f"times: expected non-decreasing times, got {times[k]!r} then {times[k + 1]!r}")
        if not np.all(np.isfinite(steps)):
            raise InvalidInputError(f"times: expected durations float64 can hold, got a span of {describe(times)}")
        with np.errstate(all="ignore"):  # a step too short overflows; refused just below
            coeffs = hermite_coeffs(states[:-1], states[1:], steps)
        ok = representable(coeffs, steps)
        if not np.all(ok):
            k = int(np.argmin(ok))
            raise InvalidInputError(
                f"times: expected steps long enough for float64 to hold the cubic between the states, got a "
                f"step of {steps[k]!r} s from {describe(states[k])} to {describe(states[k + 1])}"
            )
        return cls._trusted(times, coeffs)

    @classmethod
    def hold(cls, state, t0: float = 0.0, duration: float = 0.0) -> Trajectory:
        """Constant-velocity motion from ``state`` (at rest if its velocity is zero)."""
        state = as_states(state, "state")
        if state.shape != (4,):
            raise InvalidInputError(f"state: expected shape (4,), got {state.shape}")
        t0 = finite_float(t0, "t0")
        duration = nonnegative_float(duration, "duration")
        knots, c = hold_arrays(state, t0, duration)
        if not (np.isfinite(knots[1]) and representable(c, np.array([duration]))[0]):
            raise InvalidInputError(
                f"duration: expected a span float64 can hold from t0 = {t0!r} at velocity {describe(state[2:])}, "
                f"got {duration!r}"
            )
        return cls._trusted(knots, c)

    @staticmethod
    def concatenate(parts: Sequence[Trajectory]) -> Trajectory:
        """Chain trajectories end to start. Each part must start when the previous ends."""
        if isinstance(parts, Trajectory) or not isinstance(parts, Sequence) or isinstance(parts, (str, bytes)):
            raise InvalidInputError(f"parts: expected a sequence of Trajectory, got {describe(parts)}")
        if not parts:
            raise InvalidInputError("parts: expected at least one trajectory, got none")
        for i, part in enumerate(parts):
            if not isinstance(part, Trajectory):
                raise InvalidInputError(f"parts[{i}]: expected a Trajectory, got {describe(part)}")
        for a, b in zip(parts[:-1], parts[1:]):
            if abs(a.t_end - b.t0) > 1e-9 * max(1.0, abs(a.t_end)):
                raise InvalidInputError(
                    f"parts: expected each part to start when the previous ends, got {a.t_end} then {b.t0}"
                )
        knots = np.concatenate([parts[0].knots] + [p.knots[1:] for p in parts[1:]])
        coeffs = np.concatenate([p.coeffs for p in parts])
        return Trajectory._trusted(knots, coeffs)

    # -- properties --------------------------------------------------------------------

    @property
    def knots(self) -> np.ndarray:
        """Absolute edge-boundary times, shape (n + 1,) [s]."""
        return self._knots

    @property
    def coeffs(self) -> np.ndarray:
        """Cubic coefficients per edge and axis, shape (n, 2, 4)."""
        return self._coeffs

    @property
    def t0(self) -> float:
        return float(self._knots[0])

    @property
    def t_end(self) -> float:
        return float(self._knots[-1])

    @property
    def duration(self) -> float:
        return float(self._knots[-1] - self._knots[0])

    @property
    def n_edges(self) -> int:
        return int(self._coeffs.shape[0])

    @property
    def start(self) -> np.ndarray:
        return self.state(self.t0)

    @property
    def end(self) -> np.ndarray:
        return self.state(self.t_end)

    def __repr__(self) -> str:
        return f"Trajectory(t0={self.t0:.4g}, duration={self.duration:.4g}, edges={self.n_edges})"

    # -- evaluation --------------------------------------------------------------------

    def _locate(self, t) -> tuple[np.ndarray, np.ndarray]:
        t = as_array(t, "t", finite=False)
        if np.any(np.isnan(t)):
            raise InvalidInputError(f"t: expected times (inf clamps to an end), got {describe(t)}")
        t = np.clip(t, self._knots[0], self._knots[-1])
        k = np.searchsorted(self._knots, t, side="right") - 1
        k = np.clip(k, 0, self.n_edges - 1)
        return k, t - self._knots[k]

    def state(self, t) -> np.ndarray:
        """State ``[x, y, vx, vy]`` at absolute times ``t`` (...,) -> (..., 4).

        Times outside ``[t0, t_end]`` are clamped to it.
        """
        if isinstance(t, (float, int)) and not isinstance(t, bool) and t == t:
            return self._state_at(float(t))
        k, s = self._locate(t)
        pos, vel, _ = _poly_eval(self._coeffs[k], s)
        return np.concatenate([pos, vel], axis=-1)

    def _states_at(self, t: np.ndarray) -> np.ndarray:
        """:meth:`state` at finite float64 times ``t`` (n,), without the input checks (the
        runtime's predictions read the reference at a grid of times every tick)."""
        knots = self._knots
        t = np.clip(t, knots[0], knots[-1])
        k = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, self._coeffs.shape[0] - 1)
        pos, vel, _ = _poly_eval(self._coeffs[k], t - knots[k])
        return np.concatenate([pos, vel], axis=-1)

    def _state_at(self, t: float) -> np.ndarray:
        """:meth:`state` at one time, in scalar arithmetic (the control loop asks for one
        state several times a tick; the same operations in the same order as
        :func:`_poly_eval`, so the same floats)."""
        knots = self._knots
        t = min(max(t, float(knots[0])), float(knots[-1]))
        k = min(max(int(np.searchsorted(knots, t, side="right")) - 1, 0), self._coeffs.shape[0] - 1)
        s = t - float(knots[k])
        (x0, x1, x2, x3), (y0, y1, y2, y3) = self._coeffs[k].tolist()
        return np.array(
            [
                x0 + s * (x1 + s * (x2 + s * x3)),
                y0 + s * (y1 + s * (y2 + s * y3)),
                x1 + s * (2.0 * x2 + 3.0 * s * x3),
                y1 + s * (2.0 * y2 + 3.0 * s * y3),
            ]
        )

    def control(self, t) -> np.ndarray:
        """Acceleration input ``u`` at absolute times ``t`` (...,) -> (..., 2), clamped."""
        k, s = self._locate(t)
        return _poly_eval(self._coeffs[k], s)[2]

    def sample(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Times at spacing ``dt`` (knots included) and the states there."""
        dt = nonnegative_float(dt, "dt")
        if dt == 0.0:
            raise InvalidInputError("dt: expected a finite number > 0, got 0.0")
        if self.duration / dt > MAX_SAMPLES:
            raise InvalidInputError(
                f"dt: expected at most {MAX_SAMPLES} samples over the {self.duration:.6g} s trajectory, "
                f"got dt = {dt!r} s ({self.duration / dt:.3g} samples)"
            )
        t = np.union1d(np.arange(self.t0, self.t_end, dt), self._knots)
        return t, self.state(t)

    # -- exact functionals ---------------------------------------------------------------

    def edge_durations(self) -> np.ndarray:
        return np.diff(self._knots)

    def cost(self, r: float) -> float:
        """Exact ``∫(1 + r|u|²) dt`` over the whole trajectory (paper eq. for c(π)).

        ``u`` is affine on each edge, so ``∫|u|²`` is ``h (|u_a|² + u_a·u_b + |u_b|²) / 3``.
        """
        r = nonnegative_float(r, "r")
        h = self.edge_durations()
        if r == 0.0:
            return float(np.sum(h))
        with np.errstate(over="ignore", invalid="ignore"):  # a cost beyond float64 is inf
            ua = 2.0 * self._coeffs[:, :, 2]
            ub = ua + 6.0 * self._coeffs[:, :, 3] * h[:, None]
            effort = h * np.sum(ua * ua + ua * ub + ub * ub, axis=-1) / 3.0
            total = float(np.sum(h) + r * np.sum(effort))
        return total if not np.isnan(total) else np.inf

    def max_control(self) -> float:
        """Exact ``max |u(t)|`` (Euclidean norm): ``u`` is affine per edge, so at an end."""
        h = self.edge_durations()
        with np.errstate(over="ignore"):
            ua = 2.0 * self._coeffs[:, :, 2]
            ub = ua + 6.0 * self._coeffs[:, :, 3] * h[:, None]
            out = float(max(np.linalg.norm(ua, axis=-1).max(), np.linalg.norm(ub, axis=-1).max()))
        if np.isfinite(out):
            return out
        # Accelerations beyond 1e154 overflow when squared: hypot, with c3 h formed first.
        ub = ua + 6.0 * (self._coeffs[:, :, 3] * h[:, None])
        return float(max(np.hypot(ua[:, 0], ua[:, 1]).max(), np.hypot(ub[:, 0], ub[:, 1]).max()))

    def max_speed(self) -> float:
        """Exact ``max |v(t)|``: per edge at an end or where ``v·u = 0`` (a cubic in s)."""
        # Lazy import: the exact-speed kernel (~10 ms of import) loads only when asked for.
        from ._edges import edge_max_speed

        return float(edge_max_speed(self._coeffs, self.edge_durations()).max())

    # -- re-timing -----------------------------------------------------------------------

    def shifted(self, dt: float) -> Trajectory:
        """The same motion, ``dt`` seconds later."""
        dt = finite_float(dt, "dt")
        with np.errstate(over="ignore"):  # refused just below
            knots = self._knots + dt
        if not np.all(np.isfinite(knots)):
            raise InvalidInputError(f"dt: expected a shift that keeps the knots finite, got {dt!r}")
        return Trajectory._trusted(knots, self._coeffs)

    def after(self, t: float) -> Trajectory:
        """The remainder from absolute time ``t`` (clamped to the trajectory) to the end.

        The edge that contains ``t`` is re-expanded about ``t`` so the remainder is exact.
        """
        t = float(np.clip(finite_float(t, "t"), self._knots[0], self._knots[-1]))
        k = int(np.clip(np.searchsorted(self._knots, t, side="right") - 1, 0, self.n_edges - 1))
        s = t - self._knots[k]
        c = self._coeffs[k]
        # Taylor re-expansion of the cubic about s.
        first = np.stack(
            [
                c[:, 0] + s * (c[:, 1] + s * (c[:, 2] + s * c[:, 3])),
                c[:, 1] + s * (2.0 * c[:, 2] + 3.0 * s * c[:, 3]),
                c[:, 2] + 3.0 * s * c[:, 3],
                c[:, 3],
            ],
            axis=-1,
        )
        knots = np.concatenate([[t], self._knots[k + 1 :]])
        coeffs = np.concatenate([first[None], self._coeffs[k + 1 :]])
        if knots.size == 1:  # t at the very end: a zero-length stub
            knots = np.array([t, t])
        return Trajectory._trusted(knots, coeffs)
