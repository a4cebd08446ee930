"""The controlled robot: an omnidirectional base driven by body-frame velocity commands.

Per tick of length ``dt``:

1. the command ``[u, v, r]`` is turned into a world-frame set-point with the current
   heading, ``[ẋ*, ẏ*] = B(θ) [u, v]`` (paper eq. 1, inverted), clipped to the base's
   top speed and turn rate;
2. the realised velocity follows the set-point through a first-order lag of time
   constant ``lag``, discretised exactly (``Δ = (set-point - v)(1 - e^{-dt/lag})``);
3. the change is clipped to the acceleration limits (translational as a norm, so the
   direction of the change is kept), i.e. the base is a point mass pushed by bounded
   force (paper eq. 2);
4. optional Gaussian velocity noise is added;
5. the pose is integrated with the trapezoid rule over the tick.

The lag and limits act on the world-frame velocity: the inertia a base must overcome
is in the world frame, and it keeps a constant-velocity drift exact while the robot
turns.
"""

from __future__ import annotations

import math

import numpy as np

from .config import SimConfig

__all__ = ["OmniRobot"]


class OmniRobot:
    """State and actuator model of the controlled robot (see the module docstring).

    Parameters
    ----------
    config : SimConfig
    pose : (3,) floats
        Initial ``[x, y, θ]`` (m, m, rad).
    velocity : (3,) floats, default zeros
        Initial world-frame ``[ẋ, ẏ, ω]`` (m/s, m/s, rad/s).
    """

    __slots__ = ("_alpha", "_config", "pose", "velocity")

    def __init__(self, config: SimConfig, pose, velocity=(0.0, 0.0, 0.0)):
        self._config = config
        self.pose = np.array(pose, dtype=np.float64)
        self.velocity = np.array(velocity, dtype=np.float64)
        # Exact discretisation of the lag; lag == 0 means the set-point is met at once.
        self._alpha = 1.0 if config.lag == 0.0 else -math.expm1(-config.dt / config.lag)

    def step(self, command: np.ndarray, rng: np.random.Generator) -> None:
        """Advance one tick under body-frame ``command`` ``[u, v, r]`` (trusted)."""
        cfg = self._config
        dt = cfg.dt
        theta = self.pose[2]
        c, s = math.cos(theta), math.sin(theta)
        u, v, r = command
        tx, ty = c * u - s * v, s * u + c * v
        speed = math.hypot(tx, ty)
        if speed > cfg.max_speed:
            tx, ty = tx * cfg.max_speed / speed, ty * cfg.max_speed / speed
        tr = min(max(r, -cfg.max_rate), cfg.max_rate)

        vx, vy, w = self.velocity
        dx, dy, dw = self._alpha * (tx - vx), self._alpha * (ty - vy), self._alpha * (tr - w)
        dv = math.hypot(dx, dy)
        limit = cfg.max_accel * dt
        if dv > limit:
            dx, dy = dx * limit / dv, dy * limit / dv
        limit_w = cfg.max_angular_accel * dt
        dw = min(max(dw, -limit_w), limit_w)
        new = np.array([vx + dx, vy + dy, w + dw])
        if cfg.velocity_noise > 0.0:
            new[:2] += rng.normal(0.0, cfg.velocity_noise, 2)
        if cfg.rate_noise > 0.0:
            new[2] += rng.normal(0.0, cfg.rate_noise)

        pose = self.pose + 0.5 * dt * (self.velocity + new)
        pose[2] = math.pi - (math.pi - pose[2]) % (2.0 * math.pi)
        self.pose = pose
        self.velocity = new
