"""Obstacle prediction: pursuit (one target in scalar arithmetic, many at once in numpy),
turning robots, constant velocity, and the world they make."""

import math

import numpy as np

import kinoplan as kp
from kinoplan.online.prediction import (
    inflate,
    observed_world,
    pursuit_path,
    pursuit_states,
    turning_path,
)
from kinoplan.world.obstacles import MovingCircle, TrajectoryObstacle


def test_one_pursuit_target_integrates_like_many_at_once():
    rng = np.random.default_rng(3)
    for trial in range(200):
        row = np.r_[rng.normal(0, 3, 2), rng.normal(0, 2, 2), 0.25]
        if trial % 40 == 0:
            row[2:4] = 0.0  # a standing robot does not turn
        goals = np.cumsum(rng.normal(0, 0.3, (1, 16, 2)), axis=1) + rng.normal(0, 3, 2)
        one = pursuit_states(row, goals, 0.2)
        many = pursuit_states(row, np.concatenate([goals, goals[:, ::-1]]), 0.2)
        assert one.shape == (1, 16, 4)
        np.testing.assert_allclose(one[0], many[0], rtol=0, atol=1e-12)


def test_a_pursuer_keeps_its_speed_turns_at_most_max_accel_and_closes_in():
    row = np.array([0.0, 0.0, 2.0, 0.0, 0.25])  # heading +x at 2 m/s
    target = kp.Trajectory.hold([4.0, 3.0, 0.0, 0.0], duration=10.0)  # standing at (4, 3), 5 m away
    path = pursuit_path(row, target, 0.0, 3.0, max_accel=2.0, step=0.1)
    t = np.linspace(0.0, 3.0, 31)
    states = path.state(t)
    speeds = np.hypot(states[:, 2], states[:, 3])
    np.testing.assert_allclose(speeds[:25], 2.0, atol=1e-9)  # until it is on the target
    turn = np.abs(np.diff(np.unwrap(np.arctan2(states[:, 3], states[:, 2]))))
    assert turn.max() <= math.asin(2.0 * 0.1 / 2.0) + 1e-9  # a step of at most max_accel * dt, renormalised
    gap = np.hypot(states[:, 0] - 4.0, states[:, 1] - 3.0)
    assert gap[0] == 5.0 and gap[-1] < 0.2  # caught within 3 s at 2 m/s


def test_a_braking_robot_is_predicted_to_stop_turning_no_further():
    row = np.array([0.0, 0.0, 2.0, 0.0, 0.25])
    path = turning_path(row, np.array([-2.0, 0.0]), top_speed=2.0)
    assert np.allclose(path.state(0.5), [0.75, 0.0, 1.0, 0.0])
    end = path.state(3.0)
    assert np.allclose(end[2:], 0.0) and math.isclose(end[0], 1.0)


def test_observed_world_uses_each_model_where_it_applies():
    rows = np.array(
        [
            [0.0, 0.0, 1.0, 0.0, 0.25],  # constant velocity
            [3.0, 0.0, 0.0, 1.0, 0.30],  # turning (accelerating)
            [0.0, 3.0, 0.0, -1.0, 0.25],  # pursuer
        ]
    )
    accel = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 0.0]])
    target = kp.Trajectory.hold([0.0, -3.0, 0.0, 0.0], duration=10.0)
    world = observed_world(
        rows,
        kp.Field.msl(),
        0.25,
        pursuers=np.array([False, False, True]),
        target=target,
        t0=0.0,
        accelerations=accel,
        top_speeds=np.array([1.0, 1.0, 1.0]),
    )
    kinds = [type(ob) for ob in world.obstacles]
    assert kinds == [MovingCircle, TrajectoryObstacle, TrajectoryObstacle]
    assert [ob.radius for ob in world.obstacles] == [0.25, 0.30, 0.25]
    np.testing.assert_allclose(world.obstacle_positions(0.0), rows[:, :2])
    np.testing.assert_allclose(world.obstacle_positions(1.0)[0], [1.0, 0.0])


def test_inflating_by_a_margin_is_the_contact_test_of_a_robot_grown_by_it():
    rng = np.random.default_rng(5)
    rows = np.column_stack([rng.uniform(-5, 5, (8, 2)), rng.uniform(-2, 2, (8, 2)), np.full(8, 0.25)])
    bare = observed_world(rows, kp.Field.msl(), 0.25)
    inflated = inflate(bare, 0.1, 0.0, 0.0)
    grown = bare.with_robot_radius(0.35)
    for _ in range(50):
        states = np.column_stack([rng.uniform(-6, 6, (3, 2)), rng.uniform(-2, 2, (3, 2))])
        traj = kp.Trajectory.from_states(states, [0.0, 1.0, 2.5])
        assert math.isclose(inflated.first_contact(traj), grown.first_contact(traj), rel_tol=0, abs_tol=1e-9)
