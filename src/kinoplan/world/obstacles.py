"""Obstacle models: how an obstacle's disc is predicted to move after the snapshot.

The paper predicts every obstacle at constant velocity (its eqs. for ``D'_x(t)`` and
``D'_y(t)``)::

    D'(t) = D'(0) + v_D t

with ``t = 0`` the time of the world snapshot. Prediction is a seam, the
:class:`ObstacleModel` protocol, so other models slot in beside it: a disc whose radius
grows with prediction time to cover velocity uncertainty (the paper's future work on
uncertain obstacle states), and :class:`TrajectoryObstacle`, a teammate whose planned
:class:`~kinoplan.trajectory.Trajectory` is known.

Every model describes itself to the collision kernels as :class:`MotionPieces`: time
windows on which the centre is a cubic and the radius is affine in time. A cubic robot
edge against such a piece gives a squared distance minus squared radius sum that is a
polynomial of degree 6 in time, which :mod:`kinoplan.world.collision` bounds exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from .._validation import as_array, as_vec2, describe, nonnegative_float
from ..errors import InvalidInputError
from ..trajectory import Trajectory

__all__ = ["MotionPieces", "MovingCircle", "ObstacleModel", "TrajectoryObstacle"]


class MotionPieces(NamedTuple):
    """Piecewise-polynomial description of one obstacle for the collision kernels.

    On piece ``j``, for absolute times ``lo[j] <= t <= hi[j]`` and local time
    ``u = t - origin[j]``::

        centre(t) = sum_k coeffs[j, :, k] u^k          (cubic per axis)
        radius(t) = radius[j] + growth[j] u            (affine, >= 0 on the window)

    Windows may be unbounded (``lo = -inf``, ``hi = inf``); ``origin`` is finite.
    Together the windows must cover every time the obstacle is queried at.

    Attributes
    ----------
    lo, hi, origin : ndarray, shape (P,)
        Window ends and local-time origin [s].
    coeffs : ndarray, shape (P, 2, 4)
        Power-basis centre coefficients per axis [m, m/s, m/s^2, m/s^3].
    radius : ndarray, shape (P,)
        Radius at ``t = origin`` [m].
    growth : ndarray, shape (P,)
        Rate of change of the radius [m/s].
    """

    lo: np.ndarray
    hi: np.ndarray
    origin: np.ndarray
    coeffs: np.ndarray
    radius: np.ndarray
    growth: np.ndarray


@runtime_checkable
class ObstacleModel(Protocol):
    """What the world needs from an obstacle: its prediction, sampled and as pieces.

    Implementations are immutable values. ``position_at`` and ``radius_at`` are the
    reference semantics (used by small queries and tests); ``motion_pieces`` must describe
    exactly the same motion for the kernels.
    """

    def position_at(self, t) -> np.ndarray:
        """Predicted centre at absolute times ``t`` (...,) -> (..., 2) [m]."""
        ...

    def radius_at(self, t) -> np.ndarray:
        """Predicted radius at absolute times ``t`` (...,) -> (...) [m]."""
        ...

    def motion_pieces(self) -> MotionPieces:
        """The same prediction as cubic-centre, affine-radius pieces."""
        ...


def _pieces(rows: list[tuple]) -> MotionPieces:
    """Stack ``(lo, hi, origin, coeffs (2, 4), radius, growth)`` rows into MotionPieces."""
    lo, hi, origin, coeffs, radius, growth = zip(*rows)
    return MotionPieces(
        np.array(lo, dtype=np.float64),
        np.array(hi, dtype=np.float64),
        np.array(origin, dtype=np.float64),
        np.array(coeffs, dtype=np.float64).reshape(len(rows), 2, 4),
        np.array(radius, dtype=np.float64),
        np.array(growth, dtype=np.float64),
    )


def _with_growth(rows: list[tuple], growth: float, limit: float = math.inf) -> list[tuple]:
    """Give constant-radius rows the radius ``radius + min(growth * max(t, 0), limit)``.

    Growth counts prediction time, which starts at the snapshot (``t = 0``), and stops at
    ``limit`` extra metres (reached at ``t_cap = limit / growth``); windows that straddle
    ``t = 0`` or ``t_cap`` are split there so the radius is affine on every piece.
    """
    if growth == 0.0 or limit == 0.0:
        return rows
    t_cap = limit / growth
    out = []
    for lo, hi, origin, c, radius, _ in rows:
        if lo < 0.0 < hi:
            out.append((lo, 0.0, origin, c, radius, 0.0))
            lo = 0.0
        if hi <= 0.0:
            out.append((lo, hi, origin, c, radius, 0.0))
            continue
        if lo < t_cap:
            # radius + growth * t = (radius + growth * origin) + growth * (t - origin)
            out.append((lo, min(hi, t_cap), origin, c, radius + growth * origin, growth))
        if hi > t_cap:
            out.append((max(lo, t_cap), hi, origin, c, radius + limit, 0.0))
    return out


@dataclass(frozen=True)
class MovingCircle:
    """A disc moving at constant velocity (paper eqs. for ``D'(t)``).

    Parameters
    ----------
    position : (float, float)
        Centre at the snapshot time ``t = 0`` [m].
    velocity : (float, float), optional
        Constant velocity [m/s]; zero (a standing robot) by default.
    radius : float, optional
        Radius [m]. Default 0.25: the paper's obstacles are MSL robots, about 50 cm across.
    radius_growth : float, optional, keyword-only
        Growth of the radius with prediction time [m/s]: the radius at time ``t`` is
        ``radius + radius_growth * max(t, 0)``. A bound on the velocity error turns the
        point prediction into a disc that surely holds the obstacle. Default 0 (the paper).
    growth_limit : float, optional, keyword-only
        The growth stops at this many extra metres [m] (default: never). Far-future
        predictions are replanned long before they are reached; an unbounded disc would
        only block the goal.

    Examples
    --------
    >>> import kinoplan as kp
    >>> ob = kp.MovingCircle((1.0, 0.0), (0.5, 0.0), 0.3, radius_growth=0.1)
    >>> ob.position_at(2.0)
    array([2., 0.])
    >>> float(ob.radius_at(2.0))
    0.5
    """

    position: tuple[float, float]
    velocity: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.25
    radius_growth: float = field(default=0.0, kw_only=True)
    growth_limit: float = field(default=math.inf, kw_only=True)

    def __post_init__(self):
        p = as_vec2(self.position, "position")
        v = as_vec2(self.velocity, "velocity")
        object.__setattr__(self, "position", (float(p[0]), float(p[1])))
        object.__setattr__(self, "velocity", (float(v[0]), float(v[1])))
        object.__setattr__(self, "radius", nonnegative_float(self.radius, "radius"))
        object.__setattr__(self, "radius_growth", nonnegative_float(self.radius_growth, "radius_growth"))
        object.__setattr__(self, "growth_limit", nonnegative_float(self.growth_limit, "growth_limit", allow_inf=True))

    def position_at(self, t=0.0) -> np.ndarray:
        """Centre at absolute times ``t`` (...,) -> (..., 2): ``D'(0) + v t``."""
        t = np.asarray(t, dtype=np.float64)[..., None]
        return np.asarray(self.position) + np.asarray(self.velocity) * t

    def radius_at(self, t=0.0) -> np.ndarray:
        """Radius at absolute times ``t`` (...,) -> (...): ``radius + min(growth * max(t, 0), limit)``."""
        t = np.asarray(t, dtype=np.float64)
        return self.radius + np.minimum(self.radius_growth * np.maximum(t, 0.0), self.growth_limit)

    def motion_pieces(self) -> MotionPieces:
        c = [[self.position[0], self.velocity[0], 0.0, 0.0], [self.position[1], self.velocity[1], 0.0, 0.0]]
        rows = [(-math.inf, math.inf, 0.0, c, self.radius, 0.0)]
        return _pieces(_with_growth(rows, self.radius_growth, self.growth_limit))


@dataclass(frozen=True, eq=False)
class TrajectoryObstacle:
    """A disc whose centre follows a known trajectory, e.g. a teammate's current plan.

    Before ``trajectory.t0`` it stands at the trajectory's start position, after
    ``trajectory.t_end`` at its end position (the teammate has arrived and stops).

    Parameters
    ----------
    trajectory : kinoplan.Trajectory
        The centre's motion in absolute time [s, m].
    radius : float, optional
        Radius [m]; default 0.25 as for :class:`MovingCircle`.
    radius_growth, growth_limit : float, optional, keyword-only
        Growth of the radius with prediction time [m/s] and its cap [m], as for
        :class:`MovingCircle`.

    Examples
    --------
    >>> import kinoplan as kp
    >>> mate = kp.Trajectory.from_states([[0, 0, 0, 0], [2, 0, 0, 0]], [1.0, 3.0])
    >>> ob = kp.TrajectoryObstacle(mate, 0.25)
    >>> ob.position_at([0.0, 2.0, 9.0])
    array([[0., 0.],
           [1., 0.],
           [2., 0.]])
    """

    trajectory: Trajectory
    radius: float = 0.25
    radius_growth: float = field(default=0.0, kw_only=True)
    growth_limit: float = field(default=math.inf, kw_only=True)

    def __post_init__(self):
        if not isinstance(self.trajectory, Trajectory):
            raise InvalidInputError(f"trajectory: expected a kinoplan.Trajectory, got {describe(self.trajectory)}")
        object.__setattr__(self, "radius", nonnegative_float(self.radius, "radius"))
        object.__setattr__(self, "radius_growth", nonnegative_float(self.radius_growth, "radius_growth"))
        object.__setattr__(self, "growth_limit", nonnegative_float(self.growth_limit, "growth_limit", allow_inf=True))

    def position_at(self, t=0.0) -> np.ndarray:
        """Centre at absolute times ``t`` (...,) -> (..., 2), held outside the trajectory."""
        return self.trajectory.state(t)[..., :2]

    def radius_at(self, t=0.0) -> np.ndarray:
        t = np.asarray(t, dtype=np.float64)
        return self.radius + np.minimum(self.radius_growth * np.maximum(t, 0.0), self.growth_limit)

    def motion_pieces(self) -> MotionPieces:
        traj = self.trajectory
        knots, coeffs = traj.knots, traj.coeffs
        start, end = traj.start[:2], traj.end[:2]
        hold_start = [[start[0], 0.0, 0.0, 0.0], [start[1], 0.0, 0.0, 0.0]]
        hold_end = [[end[0], 0.0, 0.0, 0.0], [end[1], 0.0, 0.0, 0.0]]
        rows = [(-math.inf, traj.t0, traj.t0, hold_start, self.radius, 0.0)]
        for k in range(traj.n_edges):
            rows.append((knots[k], knots[k + 1], knots[k], coeffs[k], self.radius, 0.0))
        rows.append((traj.t_end, math.inf, traj.t_end, hold_end, self.radius, 0.0))
        return _pieces(_with_growth(rows, self.radius_growth, self.growth_limit))

    def __eq__(self, other) -> bool:
        if not isinstance(other, TrajectoryObstacle):
            return NotImplemented
        return (
            self.radius == other.radius
            and self.radius_growth == other.radius_growth
            and self.growth_limit == other.growth_limit
            and np.array_equal(self.trajectory.knots, other.trajectory.knots)
            and np.array_equal(self.trajectory.coeffs, other.trajectory.coeffs)
        )

    __hash__ = None  # type: ignore[assignment]


def validate_obstacle(ob, name: str) -> ObstacleModel:
    """Refuse anything that is not an obstacle model (used by :class:`~kinoplan.World`)."""
    if type(ob) in _BUILT_IN:  # checked at construction; skips the Protocol's slow isinstance
        return ob
    if not isinstance(ob, ObstacleModel):
        raise InvalidInputError(
            f"{name}: expected an obstacle model (MovingCircle, TrajectoryObstacle or an ObstacleModel), "
            f"got {describe(ob)}"
        )
    return ob


#: Obstacle models whose pieces are right by construction (validated in __post_init__).
_BUILT_IN = (MovingCircle, TrajectoryObstacle)


def trusted_pieces(ob, name: str) -> MotionPieces:
    """``ob.motion_pieces()``, checked unless ``ob`` is a built-in model (whose pieces are
    right by construction; the check costs more than building them)."""
    pieces = ob.motion_pieces()
    return pieces if type(ob) in _BUILT_IN else pieces_array_check(pieces, name)


def pieces_array_check(pieces: MotionPieces, name: str) -> MotionPieces:
    """Check a model's pieces: shapes, finite origins and coefficients, ordered windows."""
    lo = as_array(pieces.lo, f"{name}.lo", finite=False)
    p = lo.shape[0] if lo.ndim == 1 else -1
    hi = as_array(pieces.hi, f"{name}.hi", finite=False)
    origin = as_array(pieces.origin, f"{name}.origin")
    coeffs = as_array(pieces.coeffs, f"{name}.coeffs")
    radius = as_array(pieces.radius, f"{name}.radius")
    growth = as_array(pieces.growth, f"{name}.growth")
    if p < 1 or hi.shape != (p,) or origin.shape != (p,) or radius.shape != (p,) or growth.shape != (p,):
        raise InvalidInputError(f"{name}: expected lo, hi, origin, radius, growth of one shape (P,) with P >= 1")
    if coeffs.shape != (p, 2, 4):
        raise InvalidInputError(f"{name}.coeffs: expected shape ({p}, 2, 4), got {coeffs.shape}")
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
        raise InvalidInputError(f"{name}: expected windows with lo <= hi (no NaN), got lo={lo}, hi={hi}")
    with np.errstate(invalid="ignore"):  # inf * 0 where growth is 0: no constraint
        ends = radius[:, None] + growth[:, None] * (np.stack([lo, hi], axis=1) - origin[:, None])
    if np.any(ends < 0.0):
        raise InvalidInputError(f"{name}: expected radii >= 0 over every window, got radius={radius}, growth={growth}")
    return MotionPieces(lo, hi, origin, coeffs, radius, growth)
