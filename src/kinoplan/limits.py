"""What the robot's base can do: :class:`RobotLimits` (core; numpy only).

Omnidirectional bases are limited in the *norm* of the translational velocity and
acceleration (the wheels share one motor budget whatever the direction), and separately
in turn rate and angular acceleration. The runtime (:class:`kinoplan.Navigator`) plans
within these limits by construction and saturates the tracker's commands at them.
"""

from __future__ import annotations

from dataclasses import dataclass

from ._validation import positive_float

__all__ = ["RobotLimits"]


@dataclass(frozen=True, kw_only=True)
class RobotLimits:
    """Limits of an omnidirectional base, as norms. Frozen; vary with ``dataclasses.replace``.

    Attributes
    ----------
    max_speed : float, default 3.0
        ``|v| <= max_speed`` [m/s]: about the top speed of an MSL robot.
    max_accel : float, default 3.0
        ``|a| <= max_accel`` [m/s²]: what an MSL base's wheels transmit without slip on
        carpet (roughly 0.3 g).
    max_rate : float, default 3.0
        ``|ω| <= max_rate`` [rad/s].
    max_angular_accel : float, default 6.0
        ``|ω̇| <= max_angular_accel`` [rad/s²].

    Examples
    --------
    >>> import kinoplan as kp
    >>> kp.RobotLimits(max_speed=2.5).max_accel
    3.0
    """

    max_speed: float = 3.0
    max_accel: float = 3.0
    max_rate: float = 3.0
    max_angular_accel: float = 6.0

    def __post_init__(self):
        for name in ("max_speed", "max_accel", "max_rate", "max_angular_accel"):
            value = positive_float(getattr(self, name), name)
            object.__setattr__(self, name, value)
