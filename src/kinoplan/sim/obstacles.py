"""The other robots: moving obstacles that ignore the controlled robot's safety.

All obstacles advance together, vectorised over the crowd. Each tick:

1. every behaviour yields a desired velocity (see :class:`~kinoplan.sim.Behaviour`);
   targets are approached at ``min(cruise, sqrt(2 a_max d))`` so the robot can brake
   to a stop at them, chasers run at cruise speed;
2. the velocity moves toward it by at most ``obstacle_max_accel · dt`` (norm);
3. positions are integrated with the trapezoid rule;
4. centres are kept inside the field (less their radius): a robot reaching the boundary
   is put back on it and its outward velocity component reflected;
5. optionally, overlapping approaching pairs bounce elastically (equal masses; static
   robots immovable), and speeds are clipped to ``obstacle_max_speed``.

Steps 4-5 are impulsive (a bounce is a collision): only steering obeys the acceleration
limit. Speeds never exceed the limit.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .config import Behaviour, ObstacleSpec, SimConfig

__all__ = ["ObstacleCrowd"]

# Codes of the behaviours in the vectorised arrays.
_CODE = {b: i for i, b in enumerate(Behaviour)}
_WANDER, _CROSS, _CHASE, _STATIC, _CONSTANT = (_CODE[b] for b in Behaviour)

# A target counts as reached within this distance [m]; about one robot radius.
_ARRIVED = 0.25


class ObstacleCrowd:
    """Vectorised state and motion of the obstacle robots.

    Parameters
    ----------
    config : SimConfig
    specs : sequence of ObstacleSpec
        Initial positions, velocities, behaviours, radii and cruise speeds (checked).
    path : (2, 2) array
        The controlled robot's straight start-to-goal segment; crossers shuttle across it.
    rng : numpy.random.Generator
        Source of wander targets.
    """

    def __init__(self, config: SimConfig, specs: Sequence[ObstacleSpec], path: np.ndarray, rng: np.random.Generator):
        self._config = config
        n = len(specs)
        self.n = n
        self.behaviours = tuple(s.behaviour for s in specs)
        self.code = np.array([_CODE[b] for b in self.behaviours], dtype=np.int64)
        self.position = np.array([s.position for s in specs], dtype=np.float64).reshape(n, 2)
        self.velocity = np.array([s.velocity for s in specs], dtype=np.float64).reshape(n, 2)
        self.radius = np.array([config.obstacle_radius if s.radius is None else s.radius for s in specs]).reshape(n)
        self.cruise = np.array([config.obstacle_max_speed if s.speed is None else s.speed for s in specs]).reshape(n)
        self._bound = config.half_extent[None, :] - self.radius[:, None]
        self._inv_mass = np.where(self.code == _STATIC, 0.0, 1.0)
        self._pairs = np.triu_indices(n, k=1)

        # Crossers: two end points on the perpendicular through the projection of their
        # start onto the path; they head first for the farther one.
        start, goal = path
        along = goal - start
        length = float(np.hypot(*along))
        direction = along / length if length > 0.0 else np.array([1.0, 0.0])
        normal = np.array([-direction[1], direction[0]])
        offset = (self.position - start) @ direction
        centre = start + np.clip(offset, 0.0, length)[:, None] * direction
        half = config.cross_half_width
        margin = np.maximum(self._bound - 0.5, 0.5 * self._bound)
        self.ends = np.clip(
            np.stack([centre + half * normal, centre - half * normal], axis=1), -margin[:, None], margin[:, None]
        )
        far = np.linalg.norm(self.ends - self.position[:, None, :], axis=-1).argmax(axis=1)
        self.side = far

        self.target = self.position.copy()
        self.target[self.code == _CROSS] = self.ends[self.code == _CROSS, self.side[self.code == _CROSS]]
        self.target_age = np.zeros(n)
        self._new_wander_targets(self.code == _WANDER, rng)

    # -- targets ---------------------------------------------------------------------

    def _new_wander_targets(self, mask: np.ndarray, rng: np.random.Generator) -> None:
        k = int(mask.sum())
        if k == 0:
            return
        half = self._config.half_extent - self._config.target_margin
        self.target[mask] = rng.uniform(-half, half, size=(k, 2))
        self.target_age[mask] = 0.0

    def advance_targets(self, dt: float, rng: np.random.Generator) -> None:
        """Age the targets by ``dt`` [s]; wanderers that arrived (or timed out) draw new
        ones, crossers that arrived turn back. Step 1 of a tick; a physics simulator that
        moves the bodies itself calls it with the positions it measured."""
        self.target_age += dt
        dist = np.linalg.norm(self.target - self.position, axis=1)
        arrived = dist < _ARRIVED
        self._new_wander_targets(
            (self.code == _WANDER) & (arrived | (self.target_age > self._config.wander_timeout)), rng
        )
        flip = (self.code == _CROSS) & arrived
        if flip.any():
            self.side[flip] = 1 - self.side[flip]
            self.target[flip] = self.ends[flip, self.side[flip]]

    def desired_velocity(self, robot_position: np.ndarray) -> np.ndarray:
        """Velocity each obstacle steers toward, (n, 2) [m/s]."""
        cfg = self._config
        goal = np.where((self.code == _CHASE)[:, None], robot_position[None, :], self.target)
        to_goal = goal - self.position
        dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
        unit = to_goal / np.where(dist > 0.0, dist, 1.0)[:, None]
        brake = np.sqrt(2.0 * cfg.obstacle_max_accel * dist)
        speed = np.where(self.code == _CHASE, self.cruise, np.minimum(self.cruise, brake))
        desired = unit * speed[:, None]
        desired[self.code == _STATIC] = 0.0
        constant = self.code == _CONSTANT
        desired[constant] = self.velocity[constant]
        return desired

    # -- motion ----------------------------------------------------------------------

    def step(self, robot_position: np.ndarray, rng: np.random.Generator) -> None:
        """Advance one tick (see the module docstring)."""
        cfg = self._config
        dt = cfg.dt
        if self.n == 0:
            return
        # Targets first, so this tick already steers for the new one.
        self.advance_targets(dt, rng)
        change = self.desired_velocity(robot_position) - self.velocity
        norm = np.hypot(change[:, 0], change[:, 1])
        limit = cfg.obstacle_max_accel * dt
        change *= np.minimum(1.0, limit / np.where(norm > 0.0, norm, 1.0))[:, None]
        new_velocity = self.velocity + change
        position = self.position + 0.5 * dt * (self.velocity + new_velocity)

        # Field boundary: back onto it, outward component reflected.
        over = position > self._bound
        under = position < -self._bound
        position = np.clip(position, -self._bound, self._bound)
        new_velocity = np.where(over, -np.abs(new_velocity), np.where(under, np.abs(new_velocity), new_velocity))

        if cfg.obstacle_collisions and self.n > 1:
            new_velocity = self._bounce(position, new_velocity)
        speed = np.hypot(new_velocity[:, 0], new_velocity[:, 1])
        new_velocity *= np.minimum(1.0, cfg.obstacle_max_speed / np.where(speed > 0.0, speed, 1.0))[:, None]
        self.position = position
        self.velocity = new_velocity

    def _bounce(self, position: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """Elastic impulses for overlapping, approaching pairs (all pairs at once)."""
        i, j = self._pairs
        d = position[j] - position[i]
        dist = np.hypot(d[:, 0], d[:, 1])
        w_i, w_j = self._inv_mass[i], self._inv_mass[j]
        w = w_i + w_j
        normal = d / np.where(dist > 0.0, dist, 1.0)[:, None]
        closing = np.sum((velocity[j] - velocity[i]) * normal, axis=1)  # < 0: approaching
        hit = (dist < self.radius[i] + self.radius[j]) & (closing < 0.0) & (w > 0.0) & (dist > 0.0)
        if not hit.any():
            return velocity
        i, j, normal, closing, w_i, w_j, w = i[hit], j[hit], normal[hit], closing[hit], w_i[hit], w_j[hit], w[hit]
        # Restitution 1: the relative normal velocity is reversed, shared by inverse mass.
        impulse = (2.0 * closing / w)[:, None] * normal
        out = velocity.copy()
        np.add.at(out, i, w_i[:, None] * impulse)
        np.add.at(out, j, -w_j[:, None] * impulse)
        return out
