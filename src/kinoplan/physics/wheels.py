r"""Kinematics of an omni-wheel base: body twist <-> wheel speeds.

Wheel ``i`` sits at angle ``δ_i`` on a circle of radius ``R`` (``wheel_base``) about the
robot's centre and drives along the tangent ``t_i = (-sin δ_i, cos δ_i)``; its rollers
let it slide freely along the radius. The rim speed it must turn at for the body-frame
twist ``[u, v, r]`` is the velocity of its contact point along ``t_i``:

.. math::

    s_i = -\sin δ_i\, u + \cos δ_i\, v + R\, r, \qquad ω_i = s_i / ρ

(``ρ`` the wheel radius), i.e. ``s = J [u, v, r]`` with the ``n x 3`` matrix ``J`` of rows
``[-sin δ_i, cos δ_i, R]`` (Rojas & Förster, "Holonomic control of a robot with an
omnidirectional drive", KI 2006). The body twist from measured wheel speeds is the
least-squares inverse ``J⁺ s`` (exact for three wheels; four wheels are redundant).

A command that needs more than the wheel speed limit on any wheel is scaled down as a
whole (all wheels by the same factor), so the robot still drives in the commanded
direction and turns in proportion, only slower.
"""

from __future__ import annotations

import numpy as np

from .config import PhysicsConfig

__all__ = ["OmniKinematics"]


class OmniKinematics:
    """Inverse and forward kinematics of the base described by a :class:`PhysicsConfig`.

    Examples
    --------
    >>> kin = OmniKinematics(PhysicsConfig())
    >>> s = kin.rim_speeds([1.0, 0.0, 0.0])      # 1 m/s forward (+x of the body)
    >>> np.round(s, 4).tolist()
    [-1.0, 0.5, 0.5]
    >>> bool(np.allclose(kin.twist(s), [1.0, 0.0, 0.0], rtol=0.0, atol=1e-12))  # back (a zero may come signed)
    True
    """

    __slots__ = ("angles", "jacobian", "max_rim_speed", "pseudo_inverse", "wheel_radius")

    def __init__(self, physics: PhysicsConfig):
        angles = np.array(physics.wheel_angles())
        self.angles = angles
        self.jacobian = np.column_stack([-np.sin(angles), np.cos(angles), np.full(angles.size, physics.wheel_base)])
        self.pseudo_inverse = np.linalg.pinv(self.jacobian)
        self.wheel_radius = physics.wheel_radius
        self.max_rim_speed = physics.max_wheel_speed * physics.wheel_radius

    def rim_speeds(self, twist) -> np.ndarray:
        """Rim speeds ``s = J [u, v, r]`` (n,) [m/s] for the body twist (m/s, m/s, rad/s)."""
        return self.jacobian @ np.asarray(twist, dtype=np.float64)

    def wheel_commands(self, twist) -> tuple[np.ndarray, float]:
        """Rim-speed set-points for ``twist`` within the wheel speed limit, and the factor
        in ``(0, 1]`` the whole command was scaled by to respect it."""
        s = self.rim_speeds(twist)
        peak = float(np.max(np.abs(s)))
        if peak <= self.max_rim_speed:
            return s, 1.0
        scale = self.max_rim_speed / peak
        return s * scale, scale

    def twist(self, rim_speeds) -> np.ndarray:
        """Body twist ``[u, v, r]`` from rim speeds (least squares for 4 wheels)."""
        return self.pseudo_inverse @ np.asarray(rim_speeds, dtype=np.float64)
