"""Simulator: determinism, snapshots, history, the paper scenario, the World, bad input."""

import dataclasses
import math

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.sim import (
    PAPER_GOAL,
    PAPER_START_POSE,
    Behaviour,
    ObstacleSpec,
    SimConfig,
    Simulator,
    paper_config,
    paper_scenario,
)


def _episode(rng, steps=600, config=None):
    config = config or paper_config(velocity_noise=0.01, rate_noise=0.01)
    sim = Simulator(config, PAPER_START_POSE, PAPER_GOAL, rng)
    for k in range(steps):
        sim.step([1.5 * math.cos(0.01 * k), 0.5, 0.3 * math.sin(0.02 * k)])
    return sim


def _assert_same(a, b):
    ha, hb = a.history(), b.history()
    for field in dataclasses.fields(ha):
        np.testing.assert_array_equal(getattr(ha, field.name), getattr(hb, field.name))
    assert a.contact_events == b.contact_events and a.min_clearance == b.min_clearance


def test_the_same_seed_gives_the_same_episode_and_another_seed_another():
    _assert_same(_episode(7), _episode(7))
    _assert_same(_episode(np.random.default_rng(7)), _episode(7))
    a, b = _episode(7).history(), _episode(8).history()
    assert not np.array_equal(a.obstacle_positions[0], b.obstacle_positions[0])
    assert not np.array_equal(a.robot_pose, b.robot_pose)  # the noise differs too


def test_global_random_state_is_not_used():
    np.random.seed(1)  # noqa: NPY002 (the legacy global state, which must not matter)
    a = _episode(3, steps=120)
    np.random.seed(2)  # noqa: NPY002
    b = _episode(3, steps=120)
    _assert_same(a, b)


def test_history_shapes_and_time():
    sim = _episode(1, steps=90)
    h = sim.history()
    n = 8
    assert h.t.shape == (91,) and h.robot_pose.shape == (91, 3) and h.robot_velocity.shape == (91, 3)
    assert h.commands.shape == (90, 3)
    assert h.obstacle_positions.shape == (91, n, 2) and h.obstacle_velocities.shape == (91, n, 2)
    assert h.clearance.shape == (91,)
    assert sim.t == pytest.approx(1.5) and sim.steps == 90
    np.testing.assert_allclose(h.t, np.arange(91) / 60, atol=1e-12)
    assert sim.t == h.t[-1]
    np.testing.assert_array_equal(h.robot_pose[-1], sim.robot_pose)
    np.testing.assert_array_equal(h.obstacle_positions[-1], sim.obstacle_positions)
    with pytest.raises(ValueError):
        h.robot_pose[0, 0] = 1.0  # read-only


def test_snapshot_is_an_immutable_copy_of_now():
    sim = _episode(2, steps=30)
    snap = sim.snapshot()
    assert snap.t == sim.t
    np.testing.assert_array_equal(snap.robot_pose, sim.robot_pose)
    np.testing.assert_array_equal(snap.robot_velocity, sim.robot_velocity)
    np.testing.assert_array_equal(snap.obstacle_positions, sim.obstacle_positions)
    np.testing.assert_array_equal(snap.obstacle_velocities, sim.obstacle_velocities)
    np.testing.assert_array_equal(snap.obstacle_radii, sim.obstacle_radii)
    np.testing.assert_array_equal(snap.robot_state, sim.robot_state)
    np.testing.assert_array_equal(sim.robot_state, np.r_[sim.robot_pose[:2], sim.robot_velocity[:2]])
    with pytest.raises(ValueError):
        snap.obstacle_positions[0, 0] = 99.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        snap.t = 5.0
    before = snap.obstacle_positions.copy()
    sim.step([1.0, 0.0, 0.0])
    np.testing.assert_array_equal(snap.obstacle_positions, before)  # it does not follow the sim
    # Accessors return copies too.
    sim.robot_pose[0] = 1e3
    assert sim.robot_pose[0] != 1e3


def test_paper_scenario():
    sim = paper_scenario(0)
    np.testing.assert_array_equal(sim.start_pose, [-8.0, -5.0, 0.0])
    np.testing.assert_array_equal(sim.goal, [8.0, 5.0])
    np.testing.assert_array_equal(sim.robot_pose, [-8.0, -5.0, 0.0])
    behaviours = sim.obstacle_behaviours
    assert len(behaviours) == 8
    assert behaviours.count(Behaviour.CROSS) == 4
    assert behaviours.count(Behaviour.WANDER) == 3
    assert behaviours.count(Behaviour.CHASE) == 1
    assert sim.config.dt == pytest.approx(1 / 60)
    assert (sim.config.field_length, sim.config.field_width) == (22.0, 14.0)
    assert np.all(sim.obstacle_radii == 0.25) and sim.config.robot_radius == 0.25
    _assert_same(paper_scenario(4), paper_scenario(4))


def test_in_the_paper_scenario_robots_cross_the_straight_path():
    sim = paper_scenario(1)
    for _ in range(600):  # 10 s with the controlled robot waiting at its start
        sim.step([0.0, 0.0, 0.0])
    p = sim.history().obstacle_positions
    start, goal = np.array(PAPER_START_POSE[:2]), np.array(PAPER_GOAL)
    along = (goal - start) / np.linalg.norm(goal - start)
    normal = np.array([-along[1], along[0]])
    side = (p - start) @ normal
    proj = (p - start) @ along
    on_segment = (proj[1:] > 0) & (proj[1:] < np.linalg.norm(goal - start))
    crossed = np.any((np.sign(side[1:]) != np.sign(side[:-1])) & on_segment, axis=0)
    assert crossed.sum() >= 3
    assert crossed[np.array(sim.obstacle_behaviours) == Behaviour.CROSS].all()


def test_left_field_and_distance_to_goal():
    sim = Simulator(SimConfig(), (10.0, 0.0, 0.0), (0.0, 0.0), 0, obstacles=[])
    assert not sim.left_field and sim.distance_to_goal == pytest.approx(10.0)
    for _ in range(60):
        sim.step([2.0, 0.0, 0.0])
    assert sim.left_field  # the controlled robot is not held on the field; it is flagged


def test_world_is_the_planner_view_of_the_snapshot():
    pytest.importorskip("kinoplan.world.world")
    sim = paper_scenario(2)
    for _ in range(30):
        sim.step([1.0, 0.0, 0.0])
    world = sim.world()
    assert world.n_obstacles == 8
    np.testing.assert_allclose(world.obstacle_positions(0.0), sim.obstacle_positions)
    np.testing.assert_allclose(
        world.obstacle_positions(0.5), sim.obstacle_positions + 0.5 * sim.obstacle_velocities, atol=1e-12
    )
    assert world.robot_radius == 0.25
    # A constant-velocity obstacle is predicted exactly by the World.
    specs = [ObstacleSpec(position=(2.0, 0.0), behaviour="constant", velocity=(-1.0, 0.0))]
    sim = Simulator(SimConfig(), (0.0, 0.0, 0.0), (5.0, 0.0), 0, obstacles=specs)
    traj = kp.Trajectory.hold([0.0, 0.0, 0.0, 0.0], duration=3.0)
    assert sim.world().first_contact(traj) == pytest.approx(1.5)
    while sim.contacts == 0:
        sim.step([0.0, 0.0, 0.0])
    assert sim.contact_events[0].t == pytest.approx(1.5, abs=1 / 60)


# -- bad input ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"dt": 0.0}, "dt"),
        ({"dt": -1 / 60}, "dt"),
        ({"field_length": math.nan}, "field_length"),
        ({"lag": -0.1}, "lag"),
        ({"max_accel": 0.0}, "max_accel"),
        ({"velocity_noise": -0.1}, "velocity_noise"),
        ({"n_obstacles": -1}, "n_obstacles"),
        ({"n_obstacles": 2.5}, "n_obstacles"),
        ({"obstacle_max_speed": math.inf}, "obstacle_max_speed"),
        ({"behaviours": ("cross", "fly")}, "behaviours"),
        ({"behaviours": "cross"}, "behaviours"),
        ({"behaviours": ()}, "behaviours"),
        ({"obstacle_collisions": "yes"}, "obstacle_collisions"),
        ({"target_margin": 7.0}, "target_margin"),
        ({"robot_radius": 8.0}, "robot_radius"),
    ],
)
def test_bad_config_is_refused_by_name(kwargs, name):
    with pytest.raises(kp.InvalidInputError, match=name):
        SimConfig(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"position": (1.0, 2.0, 3.0)}, "position"),
        ({"position": (1.0, math.nan)}, "position"),
        ({"position": (0.0, 0.0), "behaviour": "dance"}, "behaviour"),
        ({"position": (0.0, 0.0), "velocity": 1.0}, "velocity"),
        ({"position": (0.0, 0.0), "radius": -0.25}, "radius"),
        ({"position": (0.0, 0.0), "speed": -1.0}, "speed"),
    ],
)
def test_bad_obstacle_spec_is_refused_by_name(kwargs, name):
    with pytest.raises(kp.InvalidInputError, match=name):
        ObstacleSpec(**kwargs)


def test_bad_simulator_input_is_refused_by_name():
    ok = dict(config=SimConfig(n_obstacles=2), start_pose=(0.0, 0.0, 0.0), goal=(5.0, 0.0), rng=0)
    cases = [
        ({"config": {"dt": 0.1}}, "config"),
        ({"start_pose": (0.0, 0.0)}, "start_pose"),
        ({"start_pose": (0.0, math.inf, 0.0)}, "start_pose"),
        ({"goal": (1.0, 2.0, 3.0)}, "goal"),
        ({"rng": "seed"}, "rng"),
        ({"rng": -3}, "rng"),
        ({"obstacles": ObstacleSpec(position=(1.0, 1.0))}, "obstacles"),
        ({"obstacles": [(1.0, 1.0)]}, r"obstacles\[0\]"),
        ({"obstacles": [ObstacleSpec(position=(12.0, 0.0))]}, r"obstacles\[0\].position"),
        ({"obstacles": [ObstacleSpec(position=(0.0, 0.0), velocity=(3.0, 0.0))]}, r"obstacles\[0\].velocity"),
        ({"obstacles": [ObstacleSpec(position=(0.0, 0.0), speed=2.0)]}, r"obstacles\[0\].speed"),
        ({"config": SimConfig(n_obstacles=400)}, "n_obstacles"),
    ]
    for override, name in cases:
        with pytest.raises(kp.InvalidInputError, match=name):
            Simulator(**{**ok, **override})
    sim = Simulator(**ok)
    for command in ([1.0, 0.0], [1.0, 0.0, math.nan], "forward"):
        with pytest.raises(kp.InvalidInputError, match="command"):
            sim.step(command)
    assert sim.steps == 0
    with pytest.raises(kp.InvalidInputError, match="config"):
        paper_scenario(0, config="paper")
    with pytest.raises(kp.InvalidInputError, match="overrides"):
        paper_config(tree_size=75)
