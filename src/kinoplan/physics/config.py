"""Physical parameters of the MuJoCo episode: the MSL robot's base, its wheels, contacts."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._validation import describe, nonnegative_float, positive_float
from ..errors import InvalidInputError

__all__ = ["PhysicsConfig"]


@dataclass(frozen=True, kw_only=True, slots=True)
class PhysicsConfig:
    """Parameters of :class:`~kinoplan.physics.MujocoSimulator` beyond the shared
    :class:`~kinoplan.sim.SimConfig` (tick, field, obstacles). Frozen; vary with
    ``dataclasses.replace``.

    The defaults describe a typical RoboCup MSL robot: about 30 kg, a 0.5 m footprint,
    three omni wheels of 5 cm radius driven by ~150 W geared motors.

    Attributes
    ----------
    timestep : float, default 0.002
        Upper bound on the physics step [s]. Each tick of ``SimConfig.dt`` is split into
        ``ceil(dt / timestep)`` equal steps (9 steps of 1.85 ms at 60 Hz), so ticks and
        physics steps stay aligned.
    n_wheels : {3, 4}, default 3
        Omni wheels, evenly spaced; three at 90°, 210°, 330° (one at the robot's left,
        two at the back corners) or four at 45°, 135°, 225°, 315°.
    wheel_radius : float, default 0.05
        [m].
    wheel_base : float, default 0.2
        Distance from the robot's centre to each wheel's contact point [m].
    robot_mass : float, default 30.0
        [kg] (MSL robots weigh 25-40 kg).
    robot_inertia : float, default 0.94
        Moment of inertia about the vertical axis [kg m²]: a uniform 30 kg disc of
        radius 0.25 m.
    max_wheel_speed : float, default 80.0
        Wheel speed limit [rad/s] (4 m/s at the rim). A command that would need more on
        any wheel is scaled down as a whole, so its direction is kept.
    max_wheel_torque : float, default 3.5
        Torque limit of each wheel's motor after the gearbox [N m]: 70 N at the rim.
        With the drive's ramp (wheels kept in proportion, see
        :class:`~kinoplan.physics.MujocoSimulator`) three wheels give the base
        ``1.5 · 70 N / 30 kg = 3.5 m/s²`` along x (the kinematic simulator's
        ``max_accel``) and ``√3 · 70 N / 30 kg = 4.0 m/s²`` along y.
    wheel_gain : float, optional
        Proportional gain of each wheel's speed loop, as rim force per rim-speed error
        [N s/m]. By default it is chosen so that the base's translational velocity
        follows a step with the time constant ``SimConfig.lag``: for ``n`` evenly
        spaced wheels the drive directions sum to ``(n/2) I``, so the gain is
        ``2 m / (n · lag)`` (333 N s/m for 3 wheels and 60 ms).
    wheel_friction : float, default 0.8
        Coefficient of friction of a wheel on the carpet. A wheel's rim force is
        limited to ``min(max_wheel_torque / wheel_radius, wheel_friction · m g / n)``;
        beyond it the wheel would spin.
    rolling_damping : float, default 2.0
        Viscous resistance of the base on the carpet (the rollers' bearings and the
        carpet's give) [N s/m], also applied to the turn as ``rolling_damping ·
        wheel_base²`` [N m s]. Small beside the speed loop: it costs under 1 % of the
        commanded speed in steady state.
    obstacle_mass : float, default 30.0
        Mass of each obstacle robot [kg]; their steering force is limited to
        ``obstacle_mass · SimConfig.obstacle_max_accel``.
    contact_friction : float, default 0.3
        Sliding friction between robots and against the walls (painted plastic and
        aluminium covers).
    wall_height : float, default 0.5
        Height of the boards around the carpet [m]. MSL venues put boards at the outer
        edge of the run-off area; here they stand on the edge of the 22 x 14 m carpet.
    """

    timestep: float = 0.002
    n_wheels: int = 3
    wheel_radius: float = 0.05
    wheel_base: float = 0.2
    robot_mass: float = 30.0
    robot_inertia: float = 0.94
    max_wheel_speed: float = 80.0
    max_wheel_torque: float = 3.5
    wheel_gain: float | None = None
    wheel_friction: float = 0.8
    rolling_damping: float = 2.0
    obstacle_mass: float = 30.0
    contact_friction: float = 0.3
    wall_height: float = 0.5

    def __post_init__(self):
        for name in (
            "timestep",
            "wheel_radius",
            "wheel_base",
            "robot_mass",
            "robot_inertia",
            "max_wheel_speed",
            "max_wheel_torque",
            "wheel_friction",
            "obstacle_mass",
            "wall_height",
        ):
            object.__setattr__(self, name, positive_float(getattr(self, name), name))
        for name in ("rolling_damping", "contact_friction"):
            object.__setattr__(self, name, nonnegative_float(getattr(self, name), name))
        if self.wheel_gain is not None:
            object.__setattr__(self, "wheel_gain", positive_float(self.wheel_gain, "wheel_gain"))
        if isinstance(self.n_wheels, bool) or self.n_wheels not in (3, 4):
            raise InvalidInputError(f"n_wheels: expected 3 or 4, got {describe(self.n_wheels)}")
        object.__setattr__(self, "n_wheels", int(self.n_wheels))

    def wheel_angles(self) -> tuple[float, ...]:
        """Angular positions of the wheels on the base, counter-clockwise from the body's
        +x axis [rad]."""
        if self.n_wheels == 3:
            return tuple(math.radians(a) for a in (90.0, 210.0, 330.0))
        return tuple(math.radians(a) for a in (45.0, 135.0, 225.0, 315.0))

    def speed_gain(self, lag: float) -> float:
        """The wheel speed-loop gain [N s/m]: ``wheel_gain``, or the one that gives the
        translational time constant ``lag`` [s] (see ``wheel_gain``)."""
        if self.wheel_gain is not None:
            return self.wheel_gain
        lag = max(lag, 1e-3)  # lag = 0 (an ideal base) still needs a finite, stable gain
        return 2.0 * self.robot_mass / (self.n_wheels * lag)

    def max_rim_force(self, gravity: float = 9.81) -> float:
        """A wheel's rim force limit [N]: its motor's torque or its traction on the carpet."""
        traction = self.wheel_friction * self.robot_mass * gravity / self.n_wheels
        return min(self.max_wheel_torque / self.wheel_radius, traction)
