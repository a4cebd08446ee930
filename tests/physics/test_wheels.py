"""Omni-wheel kinematics: inverse and forward agree, limits scale the whole command."""

import dataclasses
import math

import numpy as np
import pytest

from kinoplan import InvalidInputError
from kinoplan.physics import OmniKinematics, PhysicsConfig


@pytest.mark.parametrize("n_wheels", [3, 4])
def test_forward_inverts_inverse(n_wheels):
    kin = OmniKinematics(PhysicsConfig(n_wheels=n_wheels))
    twists = np.random.default_rng(0).uniform(-3, 3, size=(500, 3))
    for twist in twists:
        np.testing.assert_allclose(kin.twist(kin.rim_speeds(twist)), twist, atol=1e-12)


def test_rim_speed_is_contact_point_velocity_along_drive_direction():
    physics = PhysicsConfig()
    kin = OmniKinematics(physics)
    u, v, r = 0.7, -1.2, 2.0
    for delta, s in zip(physics.wheel_angles(), kin.rim_speeds([u, v, r])):
        p = physics.wheel_base * np.array([math.cos(delta), math.sin(delta)])
        contact_velocity = np.array([u - r * p[1], v + r * p[0]])  # v + ω x p
        drive = np.array([-math.sin(delta), math.cos(delta)])
        assert s == pytest.approx(contact_velocity @ drive, abs=1e-12)


def test_pure_rotation_turns_every_wheel_alike():
    physics = PhysicsConfig(n_wheels=4)
    s = OmniKinematics(physics).rim_speeds([0.0, 0.0, 1.5])
    np.testing.assert_allclose(s, 1.5 * physics.wheel_base)


def test_speed_limit_scales_the_whole_command():
    physics = PhysicsConfig(max_wheel_speed=40.0)  # 2 m/s at the rim
    kin = OmniKinematics(physics)
    twist = np.array([3.0, 1.0, 2.0])
    rim, scale = kin.wheel_commands(twist)
    assert scale < 1.0
    assert np.max(np.abs(rim)) == pytest.approx(2.0)
    np.testing.assert_allclose(kin.twist(rim), scale * twist, atol=1e-12)  # same direction
    rim, scale = kin.wheel_commands([0.5, 0.0, 0.0])
    assert scale == 1.0


def test_default_gain_gives_the_lag_as_time_constant():
    physics = PhysicsConfig()
    kv = physics.speed_gain(0.06)
    # Translational damping of the wheel loops: kv * sum(t_i t_i^T) = kv * n/2 * I.
    t = np.array([[-math.sin(d), math.cos(d)] for d in physics.wheel_angles()])
    damping = kv * t.T @ t
    np.testing.assert_allclose(damping, kv * 1.5 * np.eye(2), atol=1e-9)
    assert physics.robot_mass / (kv * 1.5) == pytest.approx(0.06)
    assert dataclasses.replace(physics, wheel_gain=100.0).speed_gain(0.06) == 100.0


def test_rim_force_is_torque_or_traction_limited():
    assert PhysicsConfig().max_rim_force() == pytest.approx(3.5 / 0.05)
    slippery = PhysicsConfig(wheel_friction=0.1)
    assert slippery.max_rim_force() == pytest.approx(0.1 * 30.0 * 9.81 / 3)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [("n_wheels", 5, "n_wheels: expected 3 or 4"), ("robot_mass", -1.0, "robot_mass"), ("timestep", 0.0, "timestep")],
)
def test_bad_config_names_the_field(field, value, match):
    with pytest.raises(InvalidInputError, match=match):
        PhysicsConfig(**{field: value})
