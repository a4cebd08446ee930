"""Configuration of the simulator: the robot's actuator, the field and the other robots."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from .._validation import as_vec2, describe, nonnegative_float, positive_float, positive_int
from ..errors import InvalidInputError

__all__ = ["Behaviour", "ObstacleSpec", "SimConfig"]


class Behaviour(StrEnum):
    """How an obstacle robot moves. Obstacles ignore the controlled robot's safety.

    ``WANDER``: drives to random targets on the play area, one after another.
    ``CROSS``: shuttles back and forth across the controlled robot's straight
    start-to-goal path, perpendicular to it.
    ``CHASE``: heads at the controlled robot's current position at cruise speed (an
    attacker; it does not brake for it).
    ``STATIC``: stands still.
    ``CONSTANT``: keeps its initial velocity (bouncing off the field boundary), exactly
    the planner's constant-velocity obstacle model (paper eqs. 3-4).
    """

    WANDER = "wander"
    CROSS = "cross"
    CHASE = "chase"
    STATIC = "static"
    CONSTANT = "constant"


def _behaviour(value, name: str) -> Behaviour:
    try:
        return Behaviour(value)
    except ValueError:
        options = ", ".join(repr(b.value) for b in Behaviour)
        raise InvalidInputError(f"{name}: expected one of {options}, got {describe(value)}") from None


@dataclass(frozen=True, kw_only=True, slots=True)
class SimConfig:
    """Parameters of :class:`~kinoplan.sim.Simulator`. Frozen; vary with ``dataclasses.replace``.

    Attributes
    ----------
    dt : float, default 1/60
        Tick [s]; the paper's simulator and controller both run at 60 Hz.
    field_length, field_width : float, default 22.0, 14.0
        The field [m], centred at the origin: the MSL carpet including the run-off area
        around the 18 x 12 m lines. Obstacles are kept inside it.
    target_margin : float, default 2.0
        Wander targets lie this far inside the field edge [m]: 2 m gives the 18 x 12 m
        play area.
    robot_radius : float, default 0.25
        Radius of the controlled robot [m] (an MSL robot fits a 0.5 m square).
    lag : float, default 0.06
        Time constant of the first-order actuator lag [s], between the command and the
        realised velocity (a wheel-speed loop of ~0.05-0.1 s).
    max_accel : float, default 3.5
        Limit on the norm of the realised translational acceleration [m/s²].
    max_angular_accel : float, default 6.0
        Limit on ``|ω̇|`` [rad/s²].
    max_speed : float, default 4.0
        The base's top speed [m/s]; commands beyond it are clipped (the tracker's own
        limit, 3 m/s, is below it).
    max_rate : float, default 6.0
        The base's top turn rate [rad/s].
    velocity_noise : float, default 0.0
        Standard deviation of zero-mean Gaussian noise added to each world axis of the
        realised velocity every tick [m/s] (slip, uneven carpet). 0 for none.
    rate_noise : float, default 0.0
        The same for the turn rate [rad/s].
    n_obstacles : int, default 8
        Number of other robots when they are placed at random (the paper's experiment
        had the field's other robots moving about; 8 is a full opposing side plus one).
    obstacle_radius : float, default 0.25
        Radius of each other robot [m], the same size as the controlled one.
    obstacle_max_speed : float, default 1.5
        Speed limit of the other robots [m/s]; each cruises at a speed drawn in
        ``[0.6, 1] x`` this when placed at random.
    obstacle_max_accel : float, default 2.0
        Limit on the norm of their steering acceleration [m/s²].
    behaviours : tuple of Behaviour, default (cross, wander, cross, wander, chase)
        Behaviours of randomly placed obstacles, cycled: 8 obstacles get 4 crossers,
        3 wanderers and 1 chaser.
    cross_half_width : float, default 3.0
        A crosser shuttles between points this far either side of the path [m].
    wander_timeout : float, default 10.0
        A wanderer that has not reached its target after this long picks a new one [s]
        (so one blocked by a static robot does not push against it for ever).
    obstacle_collisions : bool, default True
        Whether obstacles bounce off each other (elastic, equal masses; static ones are
        immovable). False lets them pass through each other. Either way they bounce off
        the field boundary and never react to the controlled robot.
    clearance_from_start : float, default 2.0
        Randomly placed obstacles start at least this far (centre to centre) from the
        robot's start and goal [m].
    """

    dt: float = 1.0 / 60.0
    field_length: float = 22.0
    field_width: float = 14.0
    target_margin: float = 2.0
    robot_radius: float = 0.25
    lag: float = 0.06
    max_accel: float = 3.5
    max_angular_accel: float = 6.0
    max_speed: float = 4.0
    max_rate: float = 6.0
    velocity_noise: float = 0.0
    rate_noise: float = 0.0
    n_obstacles: int = 8
    obstacle_radius: float = 0.25
    obstacle_max_speed: float = 1.5
    obstacle_max_accel: float = 2.0
    behaviours: tuple[Behaviour, ...] = (
        Behaviour.CROSS,
        Behaviour.WANDER,
        Behaviour.CROSS,
        Behaviour.WANDER,
        Behaviour.CHASE,
    )
    cross_half_width: float = 3.0
    wander_timeout: float = 10.0
    obstacle_collisions: bool = True
    clearance_from_start: float = 2.0

    def __post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        for name in (
            "dt",
            "field_length",
            "field_width",
            "robot_radius",
            "max_accel",
            "max_angular_accel",
            "max_speed",
            "max_rate",
            "obstacle_radius",
            "obstacle_max_speed",
            "obstacle_max_accel",
            "cross_half_width",
            "wander_timeout",
        ):
            put(name, positive_float(getattr(self, name), name))
        for name in ("lag", "velocity_noise", "rate_noise", "target_margin", "clearance_from_start"):
            put(name, nonnegative_float(getattr(self, name), name))
        put("n_obstacles", positive_int(self.n_obstacles, "n_obstacles", minimum=0))
        if isinstance(self.behaviours, str) or not hasattr(self.behaviours, "__iter__"):
            raise InvalidInputError(
                f"behaviours: expected a sequence of behaviour names, got {describe(self.behaviours)}"
            )
        behaviours = tuple(_behaviour(b, "behaviours") for b in self.behaviours)
        if not behaviours:
            raise InvalidInputError("behaviours: expected at least one behaviour, got none")
        put("behaviours", behaviours)
        if not isinstance(self.obstacle_collisions, bool | np.bool_):
            raise InvalidInputError(
                f"obstacle_collisions: expected True or False, got {describe(self.obstacle_collisions)}"
            )
        put("obstacle_collisions", bool(self.obstacle_collisions))
        if 2.0 * self.target_margin >= min(self.field_length, self.field_width):
            raise InvalidInputError(
                f"target_margin: expected less than half the field's smaller side "
                f"{min(self.field_length, self.field_width) / 2}, got {self.target_margin}"
            )
        for name in ("robot_radius", "obstacle_radius"):
            if 2.0 * getattr(self, name) >= min(self.field_length, self.field_width):
                raise InvalidInputError(f"{name}: expected a robot that fits on the field, got {getattr(self, name)}")

    @property
    def half_extent(self) -> np.ndarray:
        """``[L/2, W/2]`` of the field [m]."""
        return np.array([0.5 * self.field_length, 0.5 * self.field_width])


@dataclass(frozen=True, kw_only=True, slots=True)
class ObstacleSpec:
    """One obstacle robot placed by hand (staged scenarios, tests).

    Attributes
    ----------
    position : (2,) floats
        Initial centre [m]; must lie on the field.
    behaviour : Behaviour or str, default "static"
    velocity : (2,) floats, default (0, 0)
        Initial velocity [m/s]; its norm must not exceed ``SimConfig.obstacle_max_speed``.
    radius : float, optional
        [m]; ``SimConfig.obstacle_radius`` when omitted.
    speed : float, optional
        Cruise speed [m/s] for wander / cross / chase, at most
        ``SimConfig.obstacle_max_speed`` (the default).
    """

    position: tuple[float, float]
    behaviour: Behaviour = Behaviour.STATIC
    velocity: tuple[float, float] = (0.0, 0.0)
    radius: float | None = None
    speed: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "position", tuple(as_vec2(self.position, "position").tolist()))
        object.__setattr__(self, "velocity", tuple(as_vec2(self.velocity, "velocity").tolist()))
        object.__setattr__(self, "behaviour", _behaviour(self.behaviour, "behaviour"))
        if self.radius is not None:
            object.__setattr__(self, "radius", positive_float(self.radius, "radius"))
        if self.speed is not None:
            object.__setattr__(self, "speed", nonnegative_float(self.speed, "speed"))


def _check_spec_fits(spec: ObstacleSpec, config: SimConfig, index: int) -> None:
    """Cross-checks of one spec against the config (raises InvalidInputError)."""
    name = f"obstacles[{index}]"
    radius = config.obstacle_radius if spec.radius is None else spec.radius
    half = config.half_extent - radius
    if np.any(half <= 0.0):
        raise InvalidInputError(f"{name}.radius: expected a robot that fits on the field, got {radius}")
    if np.any(np.abs(spec.position) > half + 1e-12):
        raise InvalidInputError(
            f"{name}.position: expected a centre within ±{half.tolist()} m (on the field), got {list(spec.position)}"
        )
    speed = math.hypot(*spec.velocity)
    if speed > config.obstacle_max_speed + 1e-12:
        raise InvalidInputError(
            f"{name}.velocity: expected a speed <= obstacle_max_speed {config.obstacle_max_speed} m/s, got {speed:.4g}"
        )
    if spec.speed is not None and spec.speed > config.obstacle_max_speed + 1e-12:
        raise InvalidInputError(
            f"{name}.speed: expected at most obstacle_max_speed {config.obstacle_max_speed} m/s, got {spec.speed}"
        )
