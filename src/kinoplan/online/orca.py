"""ORCA as a baseline controller (van den Berg, Guy, Lin & Manocha, "Reciprocal n-body
collision avoidance", ISRR 2009), through the RVO2 library's ``pyrvo`` binding.

ORCA is the standard *reactive* method: every tick it picks the velocity closest to a
preferred one (straight at the goal at top speed, slowing so it can stop there) among the
velocities that avoid every neighbour for ``time_horizon`` seconds, assuming constant
velocities. It plans nothing ahead and takes half of the responsibility for each
encounter (the reciprocal assumption), so robots that ignore it test it hard.

:class:`OrcaController` has the face of :class:`~kinoplan.online.navigator.Navigator`
(``set_goal``, ``update`` → :class:`~kinoplan.online.navigator.Command`, ``close``), so the
episode runner and ``kinoplan bench online`` drive it exactly like kinoplan. The optional
dependency is the ``orca`` extra (``pip install "kinoplan[orca]"``).
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import as_array
from ..errors import InvalidInputError
from ..limits import RobotLimits
from ..world.field import Field
from .navigator import Command, NavStatus

__all__ = ["OrcaController", "orca_available"]


def orca_available() -> bool:
    try:
        # Lazy import: optional extra (orca).
        import pyrvo  # noqa: F401
    except ImportError:
        return False
    return True


class OrcaController:
    """Drive to a goal with ORCA velocities (see the module docstring).

    Parameters
    ----------
    field : Field
    robot_radius : float
    limits : RobotLimits
    time_horizon : float
        ORCA's horizon against other robots [s]; 2 s is RVO2's usual setting for
        robots at a few m/s.
    margin : float
        Added to the robot's radius [m] (room for the base's lag).
    goal_tolerance, goal_speed_tolerance : float
        When the goal counts as reached [m, m/s].
    heading_gain : float
        Proportional gain of the heading command [1/s].
    """

    name = "orca"
    clock = "sim"
    reference = None
    worker_restarts = 0

    def __init__(
        self,
        field: Field | None = None,
        robot_radius: float = 0.25,
        limits: RobotLimits | None = None,
        *,
        time_horizon: float = 2.0,
        margin: float = 0.1,
        goal_tolerance: float = 0.15,
        goal_speed_tolerance: float = 0.3,
        heading_gain: float = 3.0,
    ):
        try:
            # Lazy import: optional extra (orca).
            import pyrvo
        except ImportError:  # pragma: no cover - depends on the install
            raise InvalidInputError(
                'planner: expected the optional ORCA dependency (pip install "kinoplan[orca]"), got no pyrvo'
            ) from None
        self._pyrvo = pyrvo
        self.field = field or Field.msl()
        self.robot_radius = float(robot_radius)
        self.limits = limits or RobotLimits()
        self.time_horizon = float(time_horizon)
        self.margin = float(margin)
        self.goal_tolerance = float(goal_tolerance)
        self.goal_speed_tolerance = float(goal_speed_tolerance)
        self.heading_gain = float(heading_gain)
        self._goal: np.ndarray | None = None
        self._t_prev: float | None = None
        self.on_plan = None
        self.plans: list = []
        self.last_plan = None

    def set_goal(self, goal) -> None:
        g = as_array(goal, "goal")
        if g.shape != (3,):
            raise InvalidInputError(f"goal: expected shape (3,) [x, y, theta], got shape {g.shape}")
        self._goal = g.copy()

    def preferred_velocity(self, position: np.ndarray) -> np.ndarray:
        """Straight at the goal at top speed, slowing so it can stop there (v² = 2 a d)."""
        if self._goal is None:
            raise InvalidInputError("goal: expected set_goal() before preferred_velocity(), got no goal")
        to = self._goal[:2] - position
        d = float(np.hypot(*to))
        if d < 1e-9:
            return np.zeros(2)
        speed = min(self.limits.max_speed, math.sqrt(2.0 * 0.8 * self.limits.max_accel * d))
        return to / d * speed

    def velocity(self, dt: float, pose, velocity, obstacles: np.ndarray) -> np.ndarray:
        """ORCA's new world-frame velocity for the robot (2,)."""
        pyrvo = self._pyrvo
        r = self.robot_radius + self.margin
        sim = pyrvo.RVOSimulator()
        sim.set_time_step(max(dt, 1e-3))
        n = int(obstacles.shape[0])
        # Defaults: neighbour distance, max neighbours, horizons, radius, max speed.
        sim.set_agent_defaults(12.0, max(n, 1) + 1, self.time_horizon, self.time_horizon, r, self.limits.max_speed)
        me = sim.add_agent((float(pose[0]), float(pose[1])))
        sim.set_agent_velocity(me, (float(velocity[0]), float(velocity[1])))
        sim.set_agent_pref_velocity(me, tuple(self.preferred_velocity(np.asarray(pose[:2])).tolist()))
        for row in obstacles:
            k = sim.add_agent((float(row[0]), float(row[1])))
            sim.set_agent_radius(k, float(row[4]))
            sim.set_agent_velocity(k, (float(row[2]), float(row[3])))
            sim.set_agent_pref_velocity(k, (float(row[2]), float(row[3])))
            sim.set_agent_max_speed(k, max(float(np.hypot(row[2], row[3])), 1e-3) * 1.01)
        # Field edges as ORCA's static obstacles (a counter-clockwise polygon inside out).
        x0, x1, y0, y1 = self.field.bounds
        m = self.robot_radius
        sim.add_obstacle([(x0 + m, y0 + m), (x0 + m, y1 - m), (x1 - m, y1 - m), (x1 - m, y0 + m)])
        sim.process_obstacles()
        sim.do_step()
        return np.array(sim.get_agent_velocity(me).to_tuple())

    def update(self, t, pose, velocity, obstacles=None, obstacle_ids=None) -> Command:
        pose = as_array(pose, "pose")
        velocity = as_array(velocity, "velocity")
        rows = np.zeros((0, 5)) if obstacles is None else as_array(obstacles, "obstacles").reshape(-1, 5)
        dt = 1.0 / 60.0 if self._t_prev is None else float(t) - self._t_prev
        self._t_prev = float(t)
        if self._goal is None:
            return Command(t=float(t), body=np.zeros(3), world=np.zeros(3), status=NavStatus.IDLE)
        near = float(np.hypot(*(pose[:2] - self._goal[:2]))) <= self.goal_tolerance
        slow = float(np.hypot(*velocity[:2])) <= self.goal_speed_tolerance
        v = self.velocity(dt, pose, velocity, rows)
        e = (self._goal[2] - pose[2] + math.pi) % (2.0 * math.pi) - math.pi
        w = float(np.clip(self.heading_gain * e, -self.limits.max_rate, self.limits.max_rate))
        world = np.array([v[0], v[1], w])
        c, s = math.cos(pose[2]), math.sin(pose[2])
        body = np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], w])
        status = NavStatus.ARRIVED if near and slow else NavStatus.DRIVING
        return Command(t=float(t), body=body, world=world, status=status)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
