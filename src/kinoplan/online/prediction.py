"""Obstacle prediction for planning: constant velocity (paper eqs. 3-4) and pursuit.

Both produce :class:`~kinoplan.world.obstacles.ObstacleModel` members for a
:class:`~kinoplan.World` whose ``t = 0`` is the observation time, so the planner's exact
time-space collision check applies to either without change (the ``ObstacleModel`` seam).

*Pursuit*. A chasing robot steers at where we are, at its own speed. Predicting it at
constant velocity sends it on along a straight line through our old position, so a
robot that brakes or turns away is predicted to be safe from it when it is not. The
pursuit model integrates the chase instead: the pursuer keeps its speed and turns at up
to ``max_accel`` towards our *expected* position, read from the reference we are about to
drive, and the path is kept as a :class:`~kinoplan.world.obstacles.TrajectoryObstacle`
(cubic Hermite pieces through the integrated states).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..trajectory import Trajectory, hermite_coeffs
from ..world.field import Field
from ..world.obstacles import MovingCircle, ObstacleModel, TrajectoryObstacle
from ..world.world import World

__all__ = ["inflate", "observed_world", "pursuer_worlds", "pursuit_path", "pursuit_states", "turning_path"]


def pursuit_states(row: np.ndarray, goals: np.ndarray, dt: float, *, max_accel: float = 2.0) -> np.ndarray:
    """Integrated pursuit of ``M`` targets at once: ``goals`` (M, n, 2) are the target
    positions at ``n`` instants ``dt`` apart; returns the pursuer's states (M, n, 4).

    The pursuer keeps its speed and turns its velocity towards the target at up to
    ``max_accel`` [m/s²] (pure pursuit with a turn-rate limit ``max_accel / speed``); once
    within a step of the target it stays on it.
    """
    m, n = goals.shape[0], goals.shape[1]
    if m == 1:
        return _pursuit_one(row, goals[0], dt, max_accel)[None]
    p = np.broadcast_to(np.asarray(row[:2], dtype=np.float64), (m, 2)).copy()
    v = np.broadcast_to(np.asarray(row[2:4], dtype=np.float64), (m, 2)).copy()
    speed = float(np.hypot(row[2], row[3]))
    out = np.empty((m, n, 4))
    out[:, 0, :2], out[:, 0, 2:] = p, v
    limit = max_accel * dt
    for k in range(1, n):
        to = goals[:, k - 1] - p
        dist = np.hypot(to[:, 0], to[:, 1])
        if speed > 1e-9:
            desired = to / np.maximum(dist, 1e-12)[:, None] * speed
            dv = desired - v
            mag = np.hypot(dv[:, 0], dv[:, 1])
            dv *= np.minimum(1.0, limit / np.maximum(mag, 1e-12))[:, None]
            v = v + dv
            v *= (speed / np.maximum(np.hypot(v[:, 0], v[:, 1]), 1e-12))[:, None]  # it keeps its speed
        caught = dist <= speed * dt
        p = np.where(caught[:, None], goals[:, k - 1], p + v * dt)
        out[:, k, :2], out[:, k, 2:] = p, v
    return out


def _pursuit_one(row: np.ndarray, goals: np.ndarray, dt: float, max_accel: float) -> np.ndarray:
    """:func:`pursuit_states` for one target (n, 2) -> (n, 4), in scalar arithmetic: the
    runtime predicts each pursuer every tick, where numpy's per-call overhead on (1, 2)
    arrays cost ~15x the arithmetic."""
    px, py, vx, vy = (float(x) for x in row[:4])
    speed = math.hypot(vx, vy)
    limit = max_accel * dt
    out = np.empty((goals.shape[0], 4))
    out[0] = px, py, vx, vy
    for k, (gx, gy) in enumerate(goals[:-1].tolist(), start=1):
        tx, ty = gx - px, gy - py
        dist = math.hypot(tx, ty)
        if speed > 1e-9:
            d = max(dist, 1e-12)
            dvx, dvy = tx / d * speed - vx, ty / d * speed - vy
            cut = min(1.0, limit / max(math.hypot(dvx, dvy), 1e-12))
            vx, vy = vx + dvx * cut, vy + dvy * cut
            keep = speed / max(math.hypot(vx, vy), 1e-12)
            vx, vy = vx * keep, vy * keep
        if dist <= speed * dt:
            px, py = gx, gy
        else:
            px, py = px + vx * dt, py + vy * dt
        out[k] = px, py, vx, vy
    return out


def pursuit_path(
    row: np.ndarray, target: Trajectory, t0: float, horizon: float, *, max_accel: float = 2.0, step: float = 0.1
) -> Trajectory:
    """The predicted path of a pursuer ``row`` ``[x, y, vx, vy, radius]`` chasing ``target``.

    Times are in the world frame whose 0 is the observation; ``target`` is read at
    ``t0 + s`` (it is in the caller's absolute time base). See :func:`pursuit_states`;
    integrated in steps of ``step`` seconds over ``horizon``.
    """
    n = max(2, math.ceil(horizon / step) + 1)
    times = np.linspace(0.0, horizon, n)
    goals = target._states_at(t0 + times)[None, :, :2]
    states = pursuit_states(row, goals, times[1] - times[0], max_accel=max_accel)[0]
    return _chain(states, times)


def _chain(states: np.ndarray, times: np.ndarray) -> Trajectory:
    """The cubic Hermite chain through integrated ``states`` at increasing ``times``
    (finite by construction: :meth:`Trajectory.from_states` without its checks)."""
    return Trajectory._trusted(times, hermite_coeffs(states[:-1], states[1:], np.diff(times)))


def pursuer_worlds(
    world: World, pursuers: np.ndarray, rows: np.ndarray, candidates: list, horizon: float, step: float = 0.1
) -> list[World]:
    """One world per candidate trajectory (the world's time frame), in which every pursuer
    chases *that* candidate: a swerve is judged against a chaser that follows it."""
    idx = np.flatnonzero(pursuers)
    if idx.size == 0 or not candidates:
        return [world] * len(candidates)
    n = max(2, math.ceil(horizon / step) + 1)
    times = np.linspace(0.0, horizon, n)
    goals = np.stack([traj.state(times)[:, :2] for traj in candidates])  # (M, n, 2)
    paths = {k: pursuit_states(rows[k], goals, times[1] - times[0]) for k in idx}
    out = []
    for m in range(len(candidates)):
        obstacles = list(world.obstacles)
        for k in idx:
            obstacles[k] = TrajectoryObstacle._trusted(_chain(paths[k][m], times), rows[k, 4])
        out.append(world.with_obstacles(obstacles))
    return out


def turning_path(row: np.ndarray, accel: np.ndarray, top_speed: float, *, accel_time: float = 1.0) -> Trajectory:
    """A robot seen accelerating keeps its acceleration ``accel`` (2,) [m/s²] for up to
    ``accel_time`` seconds or until its speed reaches ``top_speed`` [m/s], then drives on
    at constant velocity: a braking or turning robot (a crosser turning back, a wanderer
    heading for a new target) is predicted where it is going, not along its old line."""
    p0, v0, a = np.asarray(row[:2], float), np.asarray(row[2:4], float), np.asarray(accel, float)
    # The first time |v0 + a s| reaches top_speed, if before accel_time.
    aa, bb, cc = a @ a, 2.0 * (v0 @ a), v0 @ v0 - top_speed * top_speed
    t1 = accel_time
    if aa > 0.0 and cc < 0.0:
        t1 = min(t1, (-bb + math.sqrt(bb * bb - 4.0 * aa * cc)) / (2.0 * aa))
    t1 = max(t1, 1e-3)
    p1, v1 = p0 + v0 * t1 + 0.5 * a * t1 * t1, v0 + a * t1
    c = np.zeros((2, 2, 4))
    c[0, :, 0], c[0, :, 1], c[0, :, 2] = p0, v0, 0.5 * a
    c[1, :, 0], c[1, :, 1] = p1, v1
    return Trajectory._trusted(np.array([0.0, t1, t1 + 1e4]), c)


def observed_world(
    rows: np.ndarray,
    field: Field,
    robot_radius: float,
    *,
    pursuers: np.ndarray | None = None,
    target: Trajectory | None = None,
    t0: float = 0.0,
    horizon: float = 3.0,
    accelerations: np.ndarray | None = None,
    top_speeds: np.ndarray | None = None,
    min_accel: float = 0.5,
) -> World:
    """The world of one observation: ``rows`` (K, 5) ``x, y, vx, vy, radius``.

    Rows flagged in ``pursuers`` are predicted by :func:`pursuit_path` against ``target``
    (the reference the robot drives, absolute time base, observation at ``t0``); rows whose
    ``accelerations`` (K, 2) exceed ``min_accel`` [m/s²] by :func:`turning_path` (up to
    their ``top_speeds``, at least their current speed); the others move at constant
    velocity (paper eqs. 3-4).
    """
    obstacles: list[ObstacleModel] = []
    turning = np.zeros(len(rows), dtype=bool)
    if accelerations is not None and len(rows):
        turning = np.hypot(accelerations[:, 0], accelerations[:, 1]) > min_accel
    for k, (x, y, vx, vy, radius) in enumerate(rows.tolist()):
        if pursuers is not None and target is not None and pursuers[k]:  # chased: needs both
            path = pursuit_path(rows[k], target, t0, horizon, step=0.2)
            obstacles.append(TrajectoryObstacle._trusted(path, radius))
        elif accelerations is not None and turning[k]:
            cap = max(math.hypot(vx, vy), 0.0 if top_speeds is None else float(top_speeds[k]))
            path = turning_path(rows[k], accelerations[k], cap)
            obstacles.append(TrajectoryObstacle._trusted(path, radius))
        else:
            obstacles.append(MovingCircle._trusted((x, y), (vx, vy), radius))
    return World(obstacles=obstacles, field=field, robot_radius=robot_radius)


def inflate(world: World, margin: float, growth: float, growth_limit: float) -> World:
    """``world`` with every radius grown by ``margin`` [m] plus ``growth`` [m/s] of
    prediction time, capped at ``growth_limit`` extra metres (the paper's future work on
    uncertainty)."""
    if margin == 0.0 and growth == 0.0:
        return world
    grown: list[ObstacleModel] = []
    for ob in world.obstacles:
        # The runtime's worlds hold built-in models, which all have these three fields.
        radius, rate, cap = ob.radius + margin, ob.radius_growth + growth, min(ob.growth_limit, growth_limit)  # type: ignore[attr-defined]
        if isinstance(ob, MovingCircle):
            grown.append(MovingCircle._trusted(ob.position, ob.velocity, radius, rate, cap))
        elif isinstance(ob, TrajectoryObstacle):
            grown.append(TrajectoryObstacle._trusted(ob.trajectory, radius, rate, cap))
        else:
            grown.append(replace(ob, radius=radius, radius_growth=rate, growth_limit=cap))  # type: ignore[type-var]
    return world.with_obstacles(grown)
