"""The tracker driving the simulated robot: lag compensation and a planned-style reference."""

import dataclasses

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.sim import SimConfig, Simulator
from kinoplan.tracking import PITracker, PoseReference, TrackerConfig


def _circle(radius=3.0, omega=0.5, duration=25.0):
    t = np.linspace(0.0, duration, 501)
    c, s = np.cos(omega * t), np.sin(omega * t)
    states = np.stack([radius * c, radius * s, -radius * omega * s, radius * omega * c], axis=-1)
    return kp.Trajectory.from_states(states, t)


def _track(ref, config, tracker_config, seconds, start):
    sim = Simulator(config, start, (0.0, 0.0), 0, obstacles=[])
    tracker = PITracker(tracker_config)
    errors = []
    for _ in range(int(seconds / config.dt)):
        command = tracker.update(sim.t, sim.robot_pose, ref, config.dt)
        errors.append(tracker.last_error)
        sim.step(command)
    return np.array(errors), sim


def test_feed_forward_look_ahead_compensates_the_actuator_lag():
    config = SimConfig(lag=0.08)
    ref = PoseReference(_circle(), heading=0.0)
    worst = {}
    for lookahead in (0.0, config.lag + config.dt / 2):
        errors, _ = _track(ref, config, TrackerConfig(feedforward_lookahead=lookahead), 20.0, (3.0, 0.0, 0.0))
        worst[lookahead] = np.abs(errors[300:, :2]).max()  # after the start-up transient
    assert worst[0.0] > 3e-3  # the lag alone costs millimetres at 1.5 m/s on a 3 m circle
    assert worst[config.lag + config.dt / 2] < 0.3 * worst[0.0]


def test_a_planned_style_reference_is_tracked_within_centimetres():
    rotation = pytest.importorskip("kinoplan.dynamics.rotation")
    states = [[-8.0, -5.0, 0.0, 0.0], [-4.0, -2.0, 1.5, 1.0], [0.0, 1.0, 1.2, -0.5], [4.0, 2.0, 0.0, 0.0]]
    traj = kp.Trajectory.from_states(states, [0.0, 4.0, 7.0, 11.0])
    heading = rotation.rotation_profile(0.0, 0.0, 2.0, max_rate=0.75, max_accel=0.75)
    ref = PoseReference(traj, heading)
    config = dataclasses.replace(SimConfig(), velocity_noise=0.0)
    errors, sim = _track(ref, config, TrackerConfig(), 14.0, (-8.0, -5.0, 0.0))
    assert np.abs(errors[:, :2]).max() < 0.05
    assert np.abs(errors[:, 2]).max() < 0.02
    np.testing.assert_allclose(sim.robot_pose, [4.0, 2.0, 2.0], atol=0.01)
