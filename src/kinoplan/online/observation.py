"""What the runtime knows of the other robots: per-id velocity estimates and pursuit.

Perception delivers positions with ids, rarely velocities. :class:`ObstacleTracker` keeps
one constant-velocity Kalman filter per id (the white-noise-acceleration model of
Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to Tracking and Navigation*,
§6.3.2), so the planner's constant-velocity prediction (paper eqs. 3-4) has a velocity
to predict with. When the caller does give velocities they are used as they are.

It also scores every id for *pursuit*: a robot whose velocity keeps pointing at us (the
chasing attacker of the paper's field) is not well predicted by a straight line, and the
runtime predicts it with :func:`kinoplan.online.prediction.pursuit_path` instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ObstacleTracker"]


@dataclass
class _Track:
    x: np.ndarray  # (4,) x, y, vx, vy
    P: np.ndarray  # (2, 2) covariance of (p, v), the same for both axes
    t: float
    radius: float
    pursuit: float = 0.0  # exponential average of the pursuit indicator, in [0, 1]
    seen: int = 1
    t_score: float | None = None
    accel: tuple[float, float] = (0.0, 0.0)  # smoothed dv/dt [m/s²]
    top_speed: float = 0.0  # the fastest it has been seen to move [m/s]


class ObstacleTracker:
    """Velocity estimates per obstacle id, and which obstacles pursue the robot.

    Parameters
    ----------
    accel_noise : float
        Standard deviation of the unmodelled acceleration [m/s²] (robots brake and turn
        at up to ~2-3 m/s², but rarely; 1 m/s² trades a 0.1 m/s noise for ~0.3 s of lag).
    position_noise : float
        Standard deviation of a position measurement [m].
    forget_after : float
        An id not seen for this long [s] is dropped.
    pursuit_time : float
        Time constant [s] of the pursuit score's average.
    pursuit_range : float
        Robots farther than this [m] are never scored as pursuers.
    accel_time : float
        Time constant [s] of the acceleration estimate's average.

    Examples
    --------
    >>> tr = ObstacleTracker()
    >>> for k in range(30):
    ...     t = k / 60
    ...     rows = tr.update(t, [7], np.array([[1.0 + 0.5 * t, 2.0]]), np.array([0.25]))
    >>> np.round(rows[0, 2:4], 2)
    array([0.5, 0. ])
    """

    def __init__(
        self,
        *,
        accel_noise: float = 1.0,
        position_noise: float = 0.01,
        forget_after: float = 0.5,
        pursuit_time: float = 0.4,
        pursuit_range: float = 6.0,
        accel_time: float = 0.15,
    ):
        self.q = float(accel_noise) ** 2
        self.r = float(position_noise) ** 2
        self.forget_after = float(forget_after)
        self.pursuit_time = float(pursuit_time)
        self.pursuit_range = float(pursuit_range)
        self.accel_time = float(accel_time)
        self._tracks: dict[int, _Track] = {}

    def reset(self) -> None:
        self._tracks.clear()

    def _filter(self, tr: _Track, t: float, z) -> None:
        dt = t - tr.t
        F = np.array([[1.0, dt], [0.0, 1.0]])
        Q = self.q * np.array([[dt**3 / 3.0, dt**2 / 2.0], [dt**2 / 2.0, dt]])
        P = F @ tr.P @ F.T + Q
        # Both axes share P: predict and correct x and y with the same gain.
        px = tr.x[0] + dt * tr.x[2]
        py = tr.x[1] + dt * tr.x[3]
        s = P[0, 0] + self.r
        k0, k1 = P[0, 0] / s, P[1, 0] / s
        ex, ey = z[0] - px, z[1] - py
        tr.x = np.array([px + k0 * ex, py + k0 * ey, tr.x[2] + k1 * ex, tr.x[3] + k1 * ey])
        tr.P = P - np.outer([k0, k1], P[0])
        tr.t = t

    def update(self, t: float, ids, positions: np.ndarray, radii: np.ndarray, velocities=None, robot_xy=None):
        """Fold in one observation at time ``t``; return the estimate rows (K, 5).

        Parameters
        ----------
        t : float
            Observation time [s], not earlier than the previous one.
        ids : sequence of int, length K
        positions : (K, 2) array
        radii : (K,) array
        velocities : (K, 2) array, optional
            Measured velocities; when given they are used as they are (no filtering).
        robot_xy : (2,) array, optional
            The robot's position, for the pursuit score.

        Returns
        -------
        (K, 5) array
            ``x, y, vx, vy, radius`` per observed obstacle, in the order given.
        """
        rows = np.empty((len(ids), 5))
        # Plain floats per obstacle (numpy's per-call cost on 2-vectors was most of this).
        pos, rad = np.asarray(positions, dtype=np.float64).tolist(), np.asarray(radii, dtype=np.float64).tolist()
        vel = None if velocities is None else np.asarray(velocities, dtype=np.float64).tolist()
        robot = None if robot_xy is None else (float(robot_xy[0]), float(robot_xy[1]))
        for k, oid in enumerate(ids):
            oid = int(oid)
            zx, zy = pos[k]
            tr = self._tracks.get(oid)
            if vel is not None:
                vx, vy = vel[k]
                if tr is None:
                    tr = self._tracks[oid] = _Track(
                        x=np.array([zx, zy, vx, vy]), P=np.zeros((2, 2)), t=t, radius=rad[k]
                    )
                else:
                    _, _, ox, oy = tr.x.tolist()
                    self._fold_accel(tr, ox, oy, vx, vy, t - tr.t)
                    tr.x, tr.t, tr.seen = np.array([zx, zy, vx, vy]), t, tr.seen + 1
            elif tr is None or t - tr.t > self.forget_after:
                # A new id: position known, velocity unknown (prior: standing, σ = 2 m/s).
                tr = self._tracks[oid] = _Track(
                    x=np.array([zx, zy, 0.0, 0.0]), P=np.diag([self.r, 4.0]), t=t, radius=rad[k]
                )
            elif t > tr.t:
                _, _, ox, oy = tr.x.tolist()
                dt = t - tr.t
                self._filter(tr, t, (zx, zy))
                self._fold_accel(tr, ox, oy, float(tr.x[2]), float(tr.x[3]), dt)
                tr.seen += 1
            tr.radius = rad[k]
            x = tr.x.tolist()
            tr.top_speed = max(tr.top_speed, float(np.hypot(x[2], x[3])))
            rows[k, :4] = x
            rows[k, 4] = tr.radius
            if robot is not None:
                self._score_pursuit(tr, x, robot, t)
        stale = [oid for oid, tr in self._tracks.items() if t - tr.t > self.forget_after]
        for oid in stale:
            del self._tracks[oid]
        return rows

    def _fold_accel(self, tr: _Track, ox: float, oy: float, nx: float, ny: float, dt: float) -> None:
        """Exponential average (time constant ``accel_time``) of the velocity's rate of
        change, from ``(ox, oy)`` to ``(nx, ny)`` over ``dt``."""
        if dt <= 0.0:
            return
        w = 1.0 - math.exp(-dt / self.accel_time)
        ax, ay = tr.accel
        tr.accel = (ax + w * ((nx - ox) / dt - ax), ay + w * ((ny - oy) / dt - ay))

    def accelerations(self, ids) -> np.ndarray:
        """(K, 2) smoothed accelerations [m/s²] of ``ids`` (zeros for unknown ids)."""
        out = np.zeros((len(ids), 2))
        for k, oid in enumerate(ids):
            tr = self._tracks.get(int(oid))
            if tr is not None:
                out[k] = tr.accel
        return out

    def top_speeds(self, ids) -> np.ndarray:
        """(K,) the fastest each of ``ids`` has been seen to move [m/s]."""
        return np.array([getattr(self._tracks.get(int(oid)), "top_speed", 0.0) for oid in ids])

    def _score_pursuit(self, tr: _Track, x: list, robot: tuple[float, float], t: float) -> None:
        dx, dy = robot[0] - x[0], robot[1] - x[1]
        dist = math.hypot(dx, dy)
        speed = math.hypot(x[2], x[3])
        indicator = 0.0
        if 1e-9 < dist <= self.pursuit_range and speed > 0.3:
            cos = (dx * x[2] + dy * x[3]) / (dist * speed)
            indicator = 1.0 if cos > math.cos(math.radians(20.0)) else 0.0
        # The average's weight follows the time since the last score, whatever the tick rate.
        dt = 1.0 / 60.0 if tr.t_score is None else max(t - tr.t_score, 0.0)
        w = 1.0 - math.exp(-dt / self.pursuit_time)
        tr.pursuit += w * (indicator - tr.pursuit)
        tr.t_score = t

    def pursuing(self, ids, threshold: float = 0.8) -> np.ndarray:
        """Whether each id in ``ids`` has kept heading at the robot (score > threshold)."""
        out = np.zeros(len(ids), dtype=bool)
        for k, oid in enumerate(ids):
            tr = self._tracks.get(int(oid))
            out[k] = tr is not None and tr.pursuit > threshold
        return out

    def __len__(self) -> int:
        return len(self._tracks)
