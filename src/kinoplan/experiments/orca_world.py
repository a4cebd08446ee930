"""A world kinoplan did not write: robots moved by ORCA (RVO2, through ``pyrvo``), a plain
acceleration-limited base, and contact checked by the world itself, swept between ticks.

A planner tuned against its own simulator is a toy. Here nothing of kinoplan's simulator
is used: the other robots are RVO2 agents that steer among themselves towards random
targets (they ignore our robot, as opponents do), our robot is a point mass whose
velocity follows the commanded one at up to ``max_accel`` and ``max_speed``, and every
contact is found from the exact closest approach of the straight tick-to-tick motions.

The same world drives ``kinoplan bench orca-world`` (kinoplan's Navigator against ORCA
steering the same robot) and the test that shows a robot loop of one's own is about
fifteen lines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["OrcaWorld", "run"]


@dataclass
class OrcaWorld:
    """Robots moved by ORCA among themselves, and one acceleration-limited base.

    Parameters
    ----------
    seed : int
    n : int
        Other robots.
    dt : float
        Tick [s].
    max_speed, max_accel : float
        The base's limits [m/s, m/s²] (norms).
    """

    seed: int = 0
    n: int = 8
    dt: float = 1.0 / 60.0
    max_speed: float = 3.0
    max_accel: float = 3.0
    radius: float = 0.25
    start: tuple = (-8.0, -5.0, 0.0)
    goal: tuple = (8.0, 5.0, 0.0)
    t: float = 0.0
    contacts: int = 0
    min_clearance: float = math.inf
    _touching: set = field(default_factory=set)

    def __post_init__(self):
        # Lazy import: optional extra (orca).
        import pyrvo

        self.rng = np.random.default_rng(self.seed)
        self.pose = np.array(self.start, dtype=float)
        self.vel = np.zeros(3)
        self.sim = pyrvo.RVOSimulator()
        self.sim.set_time_step(self.dt)
        self.sim.set_agent_defaults(5.0, 10, 1.5, 1.5, self.radius, 1.5)
        self.targets = []
        for _ in range(self.n):
            while True:  # between the corners, clear of the start and goal
                p = self.rng.uniform([-7.0, -5.0], [7.0, 5.0])
                if min(np.hypot(*(p - self.pose[:2])), np.hypot(*(p - np.array(self.goal[:2])))) > 2.5:
                    break
            self.sim.add_agent((float(p[0]), float(p[1])))
            self.targets.append(self._new_target())

    def _new_target(self) -> np.ndarray:
        return self.rng.uniform([-8.0, -5.5], [8.0, 5.5])

    def positions(self) -> np.ndarray:
        return np.array([self.sim.get_agent_position(i).to_tuple() for i in range(self.n)]).reshape(-1, 2)

    def velocities(self) -> np.ndarray:
        return np.array([self.sim.get_agent_velocity(i).to_tuple() for i in range(self.n)]).reshape(-1, 2)

    def observation(self) -> np.ndarray:
        """(n, 5) rows x, y, vx, vy, radius: what a perception system would report."""
        p, v = self.positions(), self.velocities()
        return np.column_stack([p, v, np.full(self.n, self.radius)])

    def step(self, world_command) -> None:
        """Advance one tick with the robot commanded at world-frame ``[vx, vy, ω]``."""
        before_p, before_robot = self.positions(), self.pose[:2].copy()
        for i in range(self.n):
            p = before_p[i]
            to = self.targets[i] - p
            d = float(np.hypot(*to))
            if d < 0.3:
                self.targets[i] = self._new_target()
                to = self.targets[i] - p
                d = float(np.hypot(*to))
            pref = to / max(d, 1e-9) * min(1.5, d)
            self.sim.set_agent_pref_velocity(i, (float(pref[0]), float(pref[1])))
        self.sim.do_step()
        # The base: velocity follows the command at bounded acceleration and speed.
        want = np.asarray(world_command[:2], dtype=float)
        speed = float(np.hypot(*want))
        if speed > self.max_speed:
            want *= self.max_speed / speed
        dv = want - self.vel[:2]
        mag = float(np.hypot(*dv))
        if mag > self.max_accel * self.dt:
            dv *= self.max_accel * self.dt / mag
        new_v = self.vel[:2] + dv
        self.pose[:2] += 0.5 * (self.vel[:2] + new_v) * self.dt
        self.pose[2] = (self.pose[2] + float(world_command[2]) * self.dt + math.pi) % (2 * math.pi) - math.pi
        self.vel = np.array([new_v[0], new_v[1], float(world_command[2])])
        self.t += self.dt
        self._contacts(before_robot, before_p)

    def _contacts(self, robot0: np.ndarray, others0: np.ndarray) -> None:
        """Exact closest approach of the linear tick-to-tick relative motion."""
        others1 = self.positions()
        r0 = others0 - robot0
        r1 = others1 - self.pose[:2]
        dr = r1 - r0
        a = np.sum(dr * dr, axis=1)
        s = np.where(a > 0.0, np.clip(-np.sum(r0 * dr, axis=1) / np.where(a > 0.0, a, 1.0), 0.0, 1.0), 0.0)
        closest = np.hypot(*(r0 + s[:, None] * dr).T) - 2.0 * self.radius
        if closest.size == 0:
            return
        self.min_clearance = min(self.min_clearance, float(closest.min()))
        touching = {i for i in range(self.n) if closest[i] < 0.0}
        self.contacts += len(touching - self._touching)
        self._touching = touching

    @property
    def distance_to_goal(self) -> float:
        return float(np.hypot(*(self.pose[:2] - np.array(self.goal[:2]))))


def run(controller_factory, seed: int, *, max_time: float = 30.0) -> dict:
    """One corner-to-corner episode: ``controller_factory()`` gives an object with the
    Navigator's ``set_goal`` / ``update`` / ``close``. Returns the world's own metrics."""
    world = OrcaWorld(seed=seed)
    ctl = controller_factory()
    reached = None
    try:
        ctl.set_goal(world.goal)
        k = 0
        while world.t < max_time:
            cmd = ctl.update(k * world.dt, world.pose, world.vel, world.observation())
            world.step(cmd.world)
            k += 1
            if reached is None and world.distance_to_goal < 0.15 and np.hypot(*world.vel[:2]) < 0.3:
                reached = world.t
            if reached is not None and world.t > reached + 0.3:
                break
    finally:
        ctl.close()
    return {
        "seed": seed,
        "reached_goal": reached is not None,
        "time_to_goal": reached,
        "collisions": world.contacts,
        "min_clearance": world.min_clearance,
    }
