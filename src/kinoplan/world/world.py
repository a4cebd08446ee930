"""The world snapshot the planner plans in: predicted obstacles, the field, the robot's size."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from .._jit import JIT_ENABLED
from .._validation import as_array, describe, finite_float, nonnegative_float
from ..errors import InvalidInputError
from ..trajectory import Trajectory
from .clearance import clearance_batch
from .collision import PackedWorld, edges_first_contact, first_contact_batch
from .field import Field
from .obstacles import MotionPieces, MovingCircle, ObstacleModel, trusted_pieces, validate_obstacle

__all__ = ["Clearance", "World"]

Method = Literal["auto", "numpy", "jit"]


class Clearance(NamedTuple):
    """Smallest surface distance between robot and obstacles over a trajectory.

    Attributes
    ----------
    distance : float
        Centre distance minus both radii [m]; negative when they overlap; ``inf`` without
        obstacles.
    time : float
        Absolute time at which it occurs [s] (``t0`` without obstacles).
    obstacle : int
        Index of the obstacle, ``-1`` without obstacles.
    """

    distance: float
    time: float
    obstacle: int


def _default_field() -> Field:
    return Field.msl()


@dataclass(frozen=True)
class World:
    """Obstacles predicted from a snapshot at ``t = 0``, a field and the robot's radius.

    Parameters
    ----------
    obstacles : iterable of ObstacleModel
        E.g. :class:`~kinoplan.MovingCircle` (constant velocity, paper eqs. for ``D'(t)``)
        and :class:`~kinoplan.TrajectoryObstacle`. Zero obstacles is fine.
    field : Field or None
        The rectangle the robot's centre must stay in; default :meth:`Field.msl`
        (22 x 14 m). ``None``: unbounded.
    robot_radius : float
        Radius of the controlled robot [m]; default 0.25 (an MSL robot is about 50 cm
        across). The robot is checked as a point against discs grown by it (paper II-B).

    Examples
    --------
    >>> import kinoplan as kp
    >>> world = kp.World([kp.MovingCircle((2.0, 0.0), (-1.0, 0.0), 0.25)], kp.Field(), robot_radius=0.25)
    >>> traj = kp.Trajectory.hold([0.0, 0.0, 0.0, 0.0], duration=3.0)
    >>> round(world.first_contact(traj), 6)   # the gap of 2 - 0.5 m closes at 1 m/s
    1.5
    >>> world.obstacle_positions(1.0)
    array([[1., 0.]])
    >>> world.clearance(traj).distance
    -0.5
    """

    obstacles: Sequence[ObstacleModel] = ()  # any iterable in; stored as a tuple
    field: Field | None = dataclasses.field(default_factory=_default_field)
    robot_radius: float = 0.25
    _packed: PackedWorld = dataclasses.field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not isinstance(self.obstacles, (tuple, list)) and (
            isinstance(self.obstacles, ObstacleModel) or not isinstance(self.obstacles, Iterable)
        ):
            raise InvalidInputError(
                f"obstacles: expected an iterable of obstacle models, got {describe(self.obstacles)}"
            )
        obstacles = tuple(validate_obstacle(ob, f"obstacles[{k}]") for k, ob in enumerate(self.obstacles))
        if self.field is not None and not isinstance(self.field, Field):
            raise InvalidInputError(f"field: expected a kinoplan.Field or None, got {describe(self.field)}")
        robot_radius = nonnegative_float(self.robot_radius, "robot_radius")
        object.__setattr__(self, "obstacles", obstacles)
        object.__setattr__(self, "robot_radius", robot_radius)
        object.__setattr__(self, "_packed", self._pack())

    def _pack(self) -> PackedWorld:
        bounds = np.array(self.field.bounds if self.field is not None else (-math.inf, math.inf, -math.inf, math.inf))
        if not self.obstacles:
            empty = np.empty(0)
            return PackedWorld(empty, empty, empty, np.empty((0, 2, 4)), empty, empty, np.empty(0, np.int64), bounds)
        # Constant-velocity discs of constant radius (what the runtime makes every tick)
        # are one unbounded piece each, built together; the others describe themselves.
        simple, parts, owners = [], [], []
        for k, ob in enumerate(self.obstacles):
            if type(ob) is MovingCircle and (ob.radius_growth == 0.0 or ob.growth_limit == 0.0):
                simple.append((k, *ob.position, *ob.velocity, ob.radius))
            else:
                part = trusted_pieces(ob, f"obstacles[{k}].motion_pieces()")
                parts.append(part)
                owners.append(np.full(part.lo.shape[0], k, dtype=np.int64))
        if simple:
            rows = np.array(simple, dtype=np.float64)
            n = rows.shape[0]
            coeffs = np.zeros((n, 2, 4))
            coeffs[:, 0, 0], coeffs[:, 0, 1], coeffs[:, 1, 0], coeffs[:, 1, 1] = (
                rows[:, 1],
                rows[:, 3],
                rows[:, 2],
                rows[:, 4],
            )
            parts.append(
                MotionPieces(np.full(n, -math.inf), np.full(n, math.inf), np.zeros(n), coeffs, rows[:, 5], np.zeros(n))
            )
            owners.append(rows[:, 0].astype(np.int64))
        if len(parts) == 1:
            (part,), owner = parts, owners[0]
        else:  # back in obstacle order, as given
            owner = np.concatenate(owners)
            order = np.argsort(owner, kind="stable")
            owner = owner[order]
            part = MotionPieces(*(np.concatenate(arrays)[order] for arrays in zip(*parts)))
        packed = PackedWorld(
            piece_lo=part.lo,
            piece_hi=part.hi,
            piece_origin=part.origin,
            piece_coeffs=np.ascontiguousarray(part.coeffs),
            piece_radius=part.radius + self.robot_radius,
            piece_growth=part.growth,
            piece_owner=owner,
            field=bounds,
        )
        for arr in packed:
            arr.setflags(write=False)
        return packed

    # -- variants ----------------------------------------------------------------------

    def with_robot_radius(self, robot_radius: float) -> World:
        """The same world for a robot of another radius [m] (e.g. with a safety margin).

        The obstacles' pieces are shared: only the packed radii (which include the
        robot's) shift, so this costs a few microseconds.
        """
        robot_radius = nonnegative_float(robot_radius, "robot_radius")
        out = object.__new__(World)
        set_ = object.__setattr__
        set_(out, "obstacles", self.obstacles)
        set_(out, "field", self.field)
        set_(out, "robot_radius", robot_radius)
        radius = self._packed.piece_radius + (robot_radius - self.robot_radius)
        radius.setflags(write=False)
        set_(out, "_packed", self._packed._replace(piece_radius=radius))
        return out

    def with_obstacles(self, obstacles) -> World:
        """The same field and robot among other obstacles."""
        return dataclasses.replace(self, obstacles=obstacles)

    # -- small queries -----------------------------------------------------------------

    @property
    def n_obstacles(self) -> int:
        return len(self.obstacles)

    def packed(self) -> PackedWorld:
        """Obstacles and field as plain arrays for the Numba kernels (read-only).

        ``edge_first_contact(c, t_start, duration, *world.packed())``; see
        :mod:`kinoplan.world.collision`.
        """
        return self._packed

    def obstacle_positions(self, t=0.0) -> np.ndarray:
        """Predicted obstacle centres at absolute times ``t`` (...,) -> (..., K, 2) [m]."""
        t = as_array(t, "t")
        if not self.obstacles:
            return np.zeros((*t.shape, 0, 2))
        return np.stack([ob.position_at(t) for ob in self.obstacles], axis=-2)

    def obstacle_radii(self, t=0.0) -> np.ndarray:
        """Predicted obstacle radii at absolute times ``t`` (...,) -> (..., K) [m]."""
        t = as_array(t, "t")
        if not self.obstacles:
            return np.zeros((*t.shape, 0))
        return np.stack([np.broadcast_to(ob.radius_at(t), t.shape) for ob in self.obstacles], axis=-1)

    def surface_distances(self, state_or_position, t=0.0) -> np.ndarray:
        """Distance between the robot's surface and each obstacle's -> (..., K) [m].

        ``state_or_position`` is (..., 2) or (..., 4); ``t`` broadcasts against its batch shape.
        """
        p, t = self._points(state_or_position, t)
        if not self.obstacles:
            return np.zeros((*np.broadcast_shapes(p.shape[:-1], t.shape), 0))
        with np.errstate(over="ignore", invalid="ignore"):  # refused just below
            centres = self.obstacle_positions(t)
            gap = np.linalg.norm(p[..., None, :] - centres, axis=-1)
            out = gap - self.obstacle_radii(t) - self.robot_radius
        if np.any(np.isnan(out)):
            # A disc grown without limit and driven out of float64 at these times: its
            # centre and radius are both infinite, so no distance exists.
            raise InvalidInputError(
                f"t: expected times at which every obstacle's predicted centre and radius are finite, got {describe(t)}"
            )
        return out

    def in_collision(self, state_or_position, t=0.0) -> np.ndarray | bool:
        """Whether the robot at ``state_or_position`` (..., 2 or 4) at times ``t`` is in contact.

        Contact means what :meth:`first_contact` reports: the centre within (``<=``) the
        radius sum of an obstacle, or on or beyond a field line. Scalar in, ``bool`` out.
        """
        p, t = self._points(state_or_position, t)
        hit = np.any(self.surface_distances(p, t) <= 0.0, axis=-1)
        if self.field is not None:
            hit = hit | ~self.field.contains(p)
        return bool(hit) if np.ndim(hit) == 0 else hit

    def _points(self, state_or_position, t) -> tuple[np.ndarray, np.ndarray]:
        arr = as_array(state_or_position, "state_or_position")
        if arr.ndim == 0 or arr.shape[-1] not in (2, 4):
            raise InvalidInputError(f"state_or_position: expected shape (..., 2) or (..., 4), got {arr.shape}")
        t = as_array(t, "t")
        try:
            np.broadcast_shapes(arr.shape[:-1], t.shape)
        except ValueError:
            raise InvalidInputError(
                f"t: expected a shape that broadcasts with {arr.shape[:-1]}, got {t.shape}"
            ) from None
        return arr[..., :2], t

    # -- first contact -----------------------------------------------------------------

    def first_contact(self, traj: Trajectory, *, method: Method = "auto") -> float:
        """Earliest absolute time in ``[traj.t0, traj.t_end]`` at which the robot touches an
        obstacle or leaves the field, or ``math.inf``.

        Contact: ``|p(t) - c_k(t)| <= rho_k(t) + robot_radius`` for an obstacle ``k``, or the
        centre on or beyond a line of ``[-L/2, L/2] x [-W/2, W/2]``. Exact: every edge is
        bounded in Bernstein form against every obstacle (see
        :mod:`kinoplan.world.collision`), so no contact between samples is missed; a
        reported time is at most :data:`~kinoplan.world.collision.TIME_RESOLUTION` before
        the true first contact and never after it.

        Parameters
        ----------
        traj : Trajectory
        method : {"auto", "numpy", "jit"}, keyword-only
            Implementation: the compiled kernel, the vectorised numpy path, or ``"auto"``
            (the kernel when Numba is available). They agree up to rounding.

        Examples
        --------
        >>> import kinoplan as kp
        >>> world = kp.World([], kp.Field(length=4.0, width=4.0))
        >>> t = world.first_contact(kp.Trajectory.hold([0.0, 0.0, 1.0, 0.0], duration=5.0))
        >>> round(t, 9), t <= 2.0          # reaches x = 2 at t = 2; never reported late
        (2.0, True)
        >>> world.first_contact(kp.Trajectory.hold([0.0, 0.0, 1.0, 0.0], duration=1.0))
        inf
        """
        traj = _check_trajectory(traj)
        times = self._edges(traj.coeffs, traj.knots[:-1], np.diff(traj.knots), _check_method(method))
        return float(times.min())

    def first_contact_edges(self, coeffs, t_start, durations, *, method: Method = "auto") -> np.ndarray | float:
        """First contact of many edges at once: ``coeffs`` (M, 2, 4), times (M,) -> (M,).

        Parameters
        ----------
        coeffs : array_like, shape (M, 2, 4) or (2, 4)
            Power-basis cubic per edge and axis in local time ``s = t - t_start``, the
            layout of :attr:`Trajectory.coeffs`.
        t_start, durations : array_like, shape (M,) or scalars
            Absolute start time [s] and duration (>= 0) [s] of each edge; broadcast to (M,).
        method : {"auto", "numpy", "jit"}, keyword-only
            As for :meth:`first_contact`.

        Returns
        -------
        ndarray (M,) or float
            The earliest contact time of each edge, ``inf`` where there is none; a float
            for a single (2, 4) edge.

        Examples
        --------
        >>> import numpy as np, kinoplan as kp
        >>> world = kp.World([kp.MovingCircle((3.0, 0.0), radius=0.5)], robot_radius=0.5)
        >>> c = np.zeros((2, 2, 4)); c[:, 0, 1] = 1.0        # x = s: 1 m/s along x
        >>> world.first_contact_edges(c, [0.0, 0.0], [1.0, 4.0])
        array([inf,  2.])
        """
        c = as_array(coeffs, "coeffs")
        single = c.shape == (2, 4)
        if single:
            c = c[None]
        if c.ndim != 3 or c.shape[1:] != (2, 4):
            raise InvalidInputError(f"coeffs: expected shape (M, 2, 4) or (2, 4), got {c.shape}")
        m = c.shape[0]
        t0 = _edge_vector(t_start, "t_start", m)
        dur = _edge_vector(durations, "durations", m)
        if np.any(dur < 0.0):
            raise InvalidInputError(f"durations: expected values >= 0, got {describe(dur)}")
        out = self._edges(np.ascontiguousarray(c), t0, dur, _check_method(method))
        return float(out[0]) if single else out

    def _edges(self, coeffs: np.ndarray, t0: np.ndarray, dur: np.ndarray, method: str) -> np.ndarray:
        if method == "numpy" or (method == "auto" and not JIT_ENABLED):
            return first_contact_batch(coeffs, t0, dur, self._packed)
        return edges_first_contact(coeffs, t0, dur, *self._packed)

    # -- clearance ---------------------------------------------------------------------

    def _check_extent(self, traj: Trajectory) -> None:
        """Refuse geometry beyond :data:`MAX_EXTENT` (the answer would overflow to inf/NaN)."""
        with np.errstate(over="ignore", invalid="ignore"):
            h = traj.edge_durations()[:, None, None] ** np.arange(4)
            reach = float(np.max(np.sum(np.abs(traj.coeffs) * h, axis=-1)))
            for ob in self.obstacles:
                t = np.array([traj.t0, traj.t_end])
                reach = max(reach, float(np.max(np.abs(ob.position_at(t)))) + float(np.max(ob.radius_at(t))))
        if not reach <= MAX_EXTENT:
            raise InvalidInputError(
                f"traj: expected a trajectory and obstacles within {MAX_EXTENT:g} m of the origin over its times "
                f"(clearance forms fourth powers of distances), got a reach of {reach:.3g} m"
            )

    def clearance(self, traj: Trajectory) -> Clearance:
        """Smallest surface distance between robot and obstacles along ``traj``, exactly.

        On each edge and obstacle piece the squared centre distance ``q(t)`` is a degree-6
        polynomial and the radius sum ``R(t)`` is affine, so the minimum of
        ``sqrt(q) - R`` lies at an end or where ``q' = 2 R' sqrt(q)``, a root of
        ``q'^2 - 4 R'^2 q`` (of ``q'`` when ``R' = 0``); all roots are candidates.

        Examples
        --------
        >>> import kinoplan as kp
        >>> world = kp.World([kp.MovingCircle((2.0, 1.0), radius=0.25)], robot_radius=0.25)
        >>> traj = kp.Trajectory.hold([0.0, 0.0, 1.0, 0.0], duration=4.0)
        >>> c = world.clearance(traj)
        >>> round(c.distance, 9), round(c.time, 9), c.obstacle
        (0.5, 2.0, 0)
        """
        traj = _check_trajectory(traj)
        self._check_extent(traj)
        dist, time, owner = clearance_batch(traj.coeffs, traj.knots[:-1], np.diff(traj.knots), self._packed)
        if dist.size == 0 or not np.isfinite(dist).any():
            return Clearance(math.inf, traj.t0, -1)
        k = int(np.argmin(dist))
        return Clearance(float(dist[k]), float(time[k]), int(owner[k]))


#: Largest distance from the origin [m] of a trajectory or obstacle that :meth:`World.clearance`
#: accepts: it forms fourth powers of distances (the square of the squared-distance
#: polynomial's derivative), which overflow float64 beyond ~1e75 m. No field is near it.
MAX_EXTENT = 1e60


def _check_trajectory(traj) -> Trajectory:
    if not isinstance(traj, Trajectory):
        raise InvalidInputError(f"traj: expected a kinoplan.Trajectory, got {describe(traj)}")
    return traj


def _check_method(method) -> str:
    if method not in ("auto", "numpy", "jit"):
        raise InvalidInputError(f"method: expected 'auto', 'numpy' or 'jit', got {describe(method)}")
    return method


def _edge_vector(value, name: str, m: int) -> np.ndarray:
    arr = as_array(value, name)
    if arr.ndim == 0:
        return np.full(m, float(finite_float(arr, name)))
    if arr.shape != (m,):
        raise InvalidInputError(f"{name}: expected shape ({m},) to match coeffs, got {arr.shape}")
    return np.ascontiguousarray(arr)
