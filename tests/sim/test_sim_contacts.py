"""Contact events and minimum clearance, on staged collisions and against brute force."""

import dataclasses
import math

import numpy as np
import pytest

from kinoplan.sim import ObstacleSpec, SimConfig, Simulator, paper_scenario

CONFIG = SimConfig()


def _staged(obstacles, pose=(0.0, 0.0, 0.0), config=CONFIG):
    return Simulator(config, pose, (5.0, 0.0), 0, obstacles=obstacles)


def test_driving_through_a_standing_robot_is_one_contact_with_negative_clearance():
    sim = _staged([ObstacleSpec(position=(2.0, 0.0))])
    for _ in range(300):  # 5 s at 1 m/s: in, through and out again
        sim.step([1.0, 0.0, 0.0])
    assert sim.contacts == 1
    assert sim.robot_pose[0] > 3.0  # it did come out the other side
    assert sim.min_clearance == pytest.approx(-0.5, abs=1e-3)  # centres met
    event = sim.contact_events[0]
    assert event.obstacle == 0
    h = sim.history()
    first_overlap = h.t[np.argmax(h.clearance < 0.0)]
    assert event.t == pytest.approx(first_overlap)


def test_pushing_into_an_obstacle_and_staying_is_still_one_contact():
    sim = _staged([ObstacleSpec(position=(2.0, 0.0))])
    for _ in range(120):
        sim.step([1.0, 0.0, 0.0])
    for _ in range(600):  # parked half inside it for 10 s
        sim.step([0.0, 0.0, 0.0])
    assert sim.contacts == 1
    assert sim.clearance < 0.0 and sim.history().clearance[-1] == sim.clearance


def test_leaving_and_coming_back_is_two_contacts():
    sim = _staged([ObstacleSpec(position=(2.0, 0.0))])
    for _ in range(300):
        sim.step([1.0, 0.0, 0.0])
    for _ in range(330):
        sim.step([-1.0, 0.0, 0.0])
    assert sim.robot_pose[0] < 1.0
    assert sim.contacts == 2
    assert [e.obstacle for e in sim.contact_events] == [0, 0]


def test_each_obstacle_touched_is_its_own_event():
    sim = _staged([ObstacleSpec(position=(2.0, 0.3)), ObstacleSpec(position=(2.0, -0.3))])
    for _ in range(300):
        sim.step([1.0, 0.0, 0.0])
    assert sim.contacts == 2
    assert sorted(e.obstacle for e in sim.contact_events) == [0, 1]


def test_a_graze_between_two_ticks_is_not_missed():
    """At 3 m/s and 4 Hz the robot jumps 0.75 m a tick; both ticks near the obstacle
    are 0.548 m from it (> 0.5), but the segment between passes 0.4 m from it."""
    config = dataclasses.replace(CONFIG, dt=0.25, lag=0.0, max_accel=1e6)
    sim = _staged([ObstacleSpec(position=(1.5, 0.4))], config=config)
    for _ in range(8):
        sim.step([3.0, 0.0, 0.0])
    h = sim.history()
    assert np.all(h.clearance > 0.04)  # every sample clear...
    assert sim.contacts == 1  # ...yet they touched between two of them
    assert sim.min_clearance == pytest.approx(0.4 - 0.5, abs=1e-12)
    assert sim.contact_events[0].t == pytest.approx(0.75)


def test_overlapping_at_the_start_counts_at_time_zero():
    sim = _staged([ObstacleSpec(position=(0.3, 0.0)), ObstacleSpec(position=(3.0, 0.0))])
    assert sim.contacts == 1 and sim.contact_events[0].t == 0.0
    assert sim.min_clearance == pytest.approx(-0.2)


def test_no_obstacles_means_infinite_clearance():
    sim = _staged([])
    sim.step([1.0, 0.0, 0.0])
    assert sim.contacts == 0 and sim.min_clearance == math.inf
    assert np.all(np.isinf(sim.history().clearance))


def test_clearance_equals_an_independent_geometric_computation():
    sim = paper_scenario(5)
    rng = np.random.default_rng(0)
    for k in range(900):  # 15 s of a random walk through the crowd
        if k % 30 == 0:
            command = np.array([rng.uniform(0, 3), rng.uniform(-1, 1), rng.uniform(-1, 1)])
        sim.step(command)
    h = sim.history()
    radii = sim.obstacle_radii + sim.config.robot_radius
    # Per sample, a plain loop.
    for k in range(0, len(h.t), 37):
        expected = min(
            math.hypot(*(h.robot_pose[k, :2] - h.obstacle_positions[k, i])) - radii[i] for i in range(len(radii))
        )
        assert h.clearance[k] == pytest.approx(expected, abs=1e-12)
    # Over the episode, densely sampling the straight motion between ticks.
    s = np.linspace(0.0, 1.0, 401)[:, None, None, None]
    robot = h.robot_pose[:-1, None, :2] + s * (h.robot_pose[1:, None, :2] - h.robot_pose[:-1, None, :2])
    obstacles = h.obstacle_positions[:-1] + s * (h.obstacle_positions[1:] - h.obstacle_positions[:-1])
    dense = (np.linalg.norm(robot - obstacles, axis=-1) - radii).min()
    assert sim.min_clearance <= dense + 1e-12
    assert sim.min_clearance == pytest.approx(dense, abs=5e-4)
    assert sim.min_clearance <= h.clearance.min()
    # And the events are the entries into overlap of the densely sampled motion.
    inside = np.linalg.norm(robot - obstacles, axis=-1) - radii < 0.0  # (s, tick, obstacle)
    entries = 0
    was = np.zeros(len(radii), dtype=bool)
    for tick in range(inside.shape[1]):
        for j in range(inside.shape[0]):
            entries += int(np.sum(inside[j, tick] & ~was))
            was = inside[j, tick]
    assert sim.contacts == entries
