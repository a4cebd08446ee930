"""The controlled robot's actuator model: paper eq. (1), first-order lag, limits, noise."""

import dataclasses
import math

import numpy as np
import pytest

from kinoplan.sim import SimConfig, Simulator

QUIET = SimConfig(n_obstacles=0)


def _sim(config=QUIET, pose=(0.0, 0.0, 0.0), rng=0):
    return Simulator(config, pose, (5.0, 0.0), rng, obstacles=[])


def test_small_steps_follow_the_exact_first_order_lag():
    translate, turn = _sim(), _sim()
    for k in range(1, 31):
        translate.step([0.01, 0.0, 0.0])  # small: the acceleration limits never bind
        turn.step([0.0, 0.0, 0.005])
        expected = 1.0 - math.exp(-k * QUIET.dt / QUIET.lag)
        assert translate.robot_velocity[0] == pytest.approx(0.01 * expected, rel=1e-12)
        assert turn.robot_velocity[2] == pytest.approx(0.005 * expected, rel=1e-12)
    # 63 % of the step after one time constant, the meaning of the lag.
    sim = _sim(dataclasses.replace(QUIET, lag=0.1, dt=0.001))
    for _ in range(100):
        sim.step([0.01, 0.0, 0.0])
    assert sim.robot_velocity[0] == pytest.approx(0.01 * (1 - math.exp(-1)), rel=1e-9)


def test_large_steps_are_acceleration_limited_in_norm_and_keep_direction():
    sim = _sim()
    dt = QUIET.dt
    previous = sim.robot_velocity
    direction = np.array([3.0, 1.5]) / np.hypot(3.0, 1.5)
    for _ in range(90):
        sim.step([3.0, 1.5, 4.0])
        v = sim.robot_velocity
        dv = v - previous
        assert np.hypot(*dv[:2]) <= QUIET.max_accel * dt * (1 + 1e-12)
        assert abs(dv[2]) <= QUIET.max_angular_accel * dt * (1 + 1e-12)
        previous = v
    # Early on the limit binds exactly; heading 0 at the start, so the push is along (3, 1.5).
    h = sim.history()
    first = h.robot_velocity[1, :2]
    np.testing.assert_allclose(first, QUIET.max_accel * dt * direction, rtol=1e-12)
    assert np.hypot(*np.diff(h.robot_velocity[:10, :2], axis=0).T).min() == pytest.approx(QUIET.max_accel * dt)


def test_body_frame_commands_map_to_the_world_by_the_heading():
    """Paper eq. (1): a robot facing +y commanded forward moves along +y; sideways (v>0) along -x."""
    config = dataclasses.replace(QUIET, lag=0.0, max_accel=1e6)
    sim = _sim(config, pose=(0.0, 0.0, math.pi / 2))
    sim.step([1.0, 0.0, 0.0])
    np.testing.assert_allclose(sim.robot_velocity, [0.0, 1.0, 0.0], atol=1e-12)
    sim.step([0.0, 1.0, 0.0])
    np.testing.assert_allclose(sim.robot_velocity, [-1.0, 0.0, 0.0], atol=1e-12)


def test_pose_integrates_the_realised_velocity():
    config = dataclasses.replace(QUIET, lag=0.0, max_accel=1e6, max_angular_accel=1e6)
    sim = _sim(config)
    for _ in range(60):
        sim.step([1.0, 0.0, 0.0])
    np.testing.assert_allclose(sim.robot_pose, [1.0 - 0.5 * config.dt, 0.0, 0.0], atol=1e-12)  # ramp in 1 tick
    for _ in range(60):
        sim.step([0.0, 0.0, 1.0])
    assert sim.robot_pose[2] == pytest.approx(1.0 - 0.5 * config.dt)


def test_top_speed_and_rate_clip_the_set_point():
    config = dataclasses.replace(QUIET, max_speed=2.0, max_rate=1.0)
    translate, turn = _sim(config), _sim(config)
    for _ in range(240):
        translate.step([5.0, 5.0, 0.0])
        turn.step([5.0, 5.0, 9.0])
    for sim in (translate, turn):
        h = sim.history()
        assert np.hypot(h.robot_velocity[:, 0], h.robot_velocity[:, 1]).max() <= 2.0 + 1e-12
        assert np.abs(h.robot_velocity[:, 2]).max() <= 1.0 + 1e-12
    assert np.hypot(*translate.robot_velocity[:2]) == pytest.approx(2.0, rel=1e-6)
    assert turn.robot_velocity[2] == pytest.approx(1.0, rel=1e-6)


def test_heading_stays_wrapped():
    sim = _sim(pose=(0.0, 0.0, 3.0))
    for _ in range(400):
        sim.step([0.0, 0.0, 1.5])
        assert -math.pi < sim.robot_pose[2] <= math.pi


def test_velocity_noise_is_seeded_and_has_the_configured_spread():
    config = dataclasses.replace(QUIET, lag=0.0, velocity_noise=0.02, rate_noise=0.01)
    runs = []
    for seed in (5, 5, 6):
        sim = _sim(config, rng=seed)
        for _ in range(3000):
            sim.step([0.0, 0.0, 0.0])
        runs.append(sim.history().robot_velocity)
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])
    # No lag: each tick's velocity is the zero set-point plus fresh noise.
    std = runs[0][1:].std(axis=0)
    assert std[0] == pytest.approx(0.02, rel=0.05)
    assert std[1] == pytest.approx(0.02, rel=0.05)
    assert std[2] == pytest.approx(0.01, rel=0.05)
