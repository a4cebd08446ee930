"""The other robots: field bounds, speed and acceleration limits, and each behaviour."""

import dataclasses

import numpy as np
import pytest

from kinoplan.sim import Behaviour, ObstacleSpec, SimConfig, Simulator, swept_clearance

START, GOAL = (-8.0, -5.0, 0.0), (8.0, 5.0)


def _run(sim, steps, command=(0.0, 0.0, 0.0)):
    for _ in range(steps):
        sim.step(command)
    return sim.history()


def _alone(behaviour, position=(0.0, 2.0), velocity=(1.0, 0.5), speed=1.4, config=None, steps=1800, seed=0):
    spec = ObstacleSpec(position=position, behaviour=behaviour, velocity=velocity, speed=speed)
    sim = Simulator(config or SimConfig(), START, GOAL, seed, obstacles=[spec])
    return sim, _run(sim, steps)


@pytest.mark.parametrize("collisions", [True, False])
def test_a_crowd_stays_on_the_field_and_under_its_speed_limit(collisions):
    config = SimConfig(
        n_obstacles=16,
        obstacle_max_speed=1.5,
        obstacle_collisions=collisions,
        behaviours=tuple(Behaviour),
    )
    sim = Simulator(config, START, GOAL, 11)
    h = _run(sim, 3600, command=(1.0, 0.3, 0.2))  # the robot circles; chasers follow it
    bound = config.half_extent - config.obstacle_radius
    assert np.all(np.abs(h.obstacle_positions) <= bound + 1e-12)
    speed = np.linalg.norm(h.obstacle_velocities, axis=-1)
    assert speed.max() <= 1.5 * (1 + 1e-12)
    assert speed.max() > 1.0  # they do move


@pytest.mark.parametrize("behaviour", ["wander", "cross", "chase", "static"])
def test_steering_respects_the_acceleration_limit(behaviour):
    config = SimConfig(obstacle_max_accel=1.5)
    _, h = _alone(behaviour, config=config)
    accel = np.linalg.norm(np.diff(h.obstacle_velocities[:, 0], axis=0), axis=-1) / config.dt
    assert accel.max() <= 1.5 * (1 + 1e-9)


def test_a_chaser_closes_on_the_robot():
    sim, h = _alone("chase", position=(0.0, 2.0), velocity=(0.0, 0.0))
    gap = np.linalg.norm(h.obstacle_positions[:, 0] - h.robot_pose[:, :2], axis=-1)
    assert gap[0] > 9.0 and gap.min() < 0.3  # it runs into the (standing) robot
    assert sim.contacts >= 1


def test_a_crosser_crosses_the_start_goal_path_back_and_forth():
    _, h = _alone("cross", position=(1.0, -1.0), velocity=(0.0, 0.0))
    start, goal = np.array(START[:2]), np.array(GOAL)
    along = (goal - start) / np.linalg.norm(goal - start)
    normal = np.array([-along[1], along[0]])
    side = (h.obstacle_positions[:, 0] - start) @ normal
    projection = (h.obstacle_positions[:, 0] - start) @ along
    assert (np.diff(np.sign(side)) != 0).sum() >= 4  # 30 s: several crossings
    assert np.ptp(projection) < 0.5  # perpendicular to the path
    assert side.max() == pytest.approx(3.0, abs=0.4) and side.min() == pytest.approx(-3.0, abs=0.4)


def test_a_wanderer_visits_targets_on_the_play_area():
    config = SimConfig()
    _, h = _alone("wander", config=config, steps=3600, seed=4)
    p = h.obstacle_positions[:, 0]
    assert np.sum(np.linalg.norm(np.diff(p, axis=0), axis=-1)) > 20.0
    play = config.half_extent - config.target_margin
    assert np.all(np.abs(p) <= play + 1.0)  # targets inside the play area; braking overshoot only


def test_static_and_constant_obstacles():
    _, h = _alone("static", position=(2.0, 3.0), velocity=(0.0, 0.0), steps=120)
    assert np.all(h.obstacle_positions[:, 0] == [2.0, 3.0])
    _, h = _alone("constant", position=(0.0, 0.0), velocity=(1.0, 0.5), steps=300)
    t = h.t
    np.testing.assert_allclose(h.obstacle_positions[:, 0], np.outer(t, [1.0, 0.5]), atol=1e-9)


def test_constant_obstacles_bounce_off_the_field_boundary():
    config = SimConfig()
    _, h = _alone("constant", position=(10.0, 0.0), velocity=(1.5, 0.0), steps=120, config=config)
    x = h.obstacle_positions[:, 0, 0]
    assert x.max() == pytest.approx(11.0 - 0.25)
    assert h.obstacle_velocities[-1, 0, 0] == pytest.approx(-1.5)


def _head_on(collisions):
    config = SimConfig(obstacle_collisions=collisions)
    specs = [
        ObstacleSpec(position=(-2.0, 3.0), behaviour="constant", velocity=(1.0, 0.0)),
        ObstacleSpec(position=(2.0, 3.0), behaviour="constant", velocity=(-0.5, 0.0)),
    ]
    sim = Simulator(config, START, GOAL, 0, obstacles=specs)
    return _run(sim, 300)


def test_obstacles_bounce_elastically_or_pass_through():
    h = _head_on(True)
    # Equal masses, head on: they swap velocities and never overlap more than a tick's travel.
    np.testing.assert_allclose(h.obstacle_velocities[-1], [[-0.5, 0.0], [1.0, 0.0]], atol=1e-12)
    gap = np.linalg.norm(h.obstacle_positions[:, 1] - h.obstacle_positions[:, 0], axis=-1) - 0.5
    assert gap.min() > -1.5 * SimConfig().dt
    h = _head_on(False)
    np.testing.assert_allclose(h.obstacle_velocities[-1], [[1.0, 0.0], [-0.5, 0.0]], atol=1e-12)
    assert h.obstacle_positions[-1, 0, 0] > h.obstacle_positions[-1, 1, 0]  # passed through


def test_static_obstacles_are_immovable_in_a_bounce():
    specs = [
        ObstacleSpec(position=(0.0, 3.0), behaviour="static"),
        ObstacleSpec(position=(-3.0, 3.0), behaviour="constant", velocity=(1.0, 0.0)),
    ]
    sim = Simulator(SimConfig(), START, GOAL, 0, obstacles=specs)
    h = _run(sim, 300)
    assert np.all(h.obstacle_positions[:, 0] == [0.0, 3.0])
    np.testing.assert_allclose(h.obstacle_velocities[-1, 1], [-1.0, 0.0], atol=1e-12)


def test_random_placement_keeps_away_from_start_goal_and_each_other():
    config = SimConfig(n_obstacles=8)
    for seed in range(10):
        sim = Simulator(config, START, GOAL, seed)
        p = sim.obstacle_positions
        assert np.linalg.norm(p - np.array(START[:2]), axis=1).min() >= config.clearance_from_start
        assert np.linalg.norm(p - np.array(GOAL), axis=1).min() >= config.clearance_from_start
        d = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(8) * 1e9
        assert d.min() >= 0.8
        speeds = np.linalg.norm(sim.obstacle_velocities, axis=1)
        assert np.all((speeds >= 0.6 * 1.5 - 1e-12) & (speeds <= 1.5 + 1e-12))


def test_swept_clearance_matches_dense_sampling():
    rng = np.random.default_rng(2)
    d0 = rng.normal(0, 1.5, (2000, 2))
    d1 = d0 + rng.normal(0, 1.0, (2000, 2))
    radius = rng.uniform(0.2, 0.8, 2000)
    exact = swept_clearance(d0, d1, radius)
    s = np.linspace(0.0, 1.0, 2001)[:, None, None]
    dense = (np.linalg.norm(d0 + s * (d1 - d0), axis=-1) - radius).min(axis=0)
    assert np.all(exact <= dense + 1e-12)
    # The grid's spacing along the segment bounds how far its minimum can miss.
    assert np.all(exact >= dense - np.linalg.norm(d1 - d0, axis=-1) / 2000 - 1e-12)
    # A segment through the origin, and a zero-length one.
    assert swept_clearance(np.array([-1.0, 0.0]), np.array([1.0, 0.0]), 0.5) == pytest.approx(-0.5)
    assert swept_clearance(np.array([1.0, 1.0]), np.array([1.0, 1.0]), 0.5) == pytest.approx(np.sqrt(2) - 0.5)


def test_wander_timeout_picks_a_new_target():
    config = dataclasses.replace(SimConfig(), wander_timeout=0.5, obstacle_max_speed=0.1)
    spec = ObstacleSpec(position=(0.0, 2.0), behaviour="wander", speed=0.1)
    sim = Simulator(config, START, GOAL, 3, obstacles=[spec])
    h = _run(sim, 180)
    heading = np.arctan2(h.obstacle_velocities[1:, 0, 1], h.obstacle_velocities[1:, 0, 0])
    assert np.ptp(np.unwrap(heading)) > 0.5  # it turned toward new targets before reaching any
