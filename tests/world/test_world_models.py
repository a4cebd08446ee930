"""Obstacle models, the field, the World's small queries, and input validation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from world_oracle import random_obstacle, random_trajectory_obstacle

import kinoplan as kp
from kinoplan.world import MotionPieces, ObstacleModel


def _pieces_position(pieces: MotionPieces, t: np.ndarray):
    """Evaluate pieces at times t (the kernels' view of a model)."""
    out = np.full((*t.shape, 2), np.nan)
    rad = np.full(t.shape, np.nan)
    for j in range(pieces.lo.size):
        sel = (t >= pieces.lo[j]) & (t <= pieces.hi[j])
        u = t[sel][:, None] - pieces.origin[j]
        c = pieces.coeffs[j]
        out[sel] = c[:, 0] + u * (c[:, 1] + u * (c[:, 2] + u * c[:, 3]))
        rad[sel] = pieces.radius[j] + pieces.growth[j] * u[:, 0]
    return out, rad


@pytest.mark.parametrize("seed", range(20))
def test_motion_pieces_describe_the_model(seed):
    """Every model's pieces agree with its reference methods at every time (seam contract)."""
    rng = np.random.default_rng(seed)
    for ob in [random_obstacle(rng, growth=True), random_trajectory_obstacle(rng, growth=True)]:
        assert isinstance(ob, ObstacleModel)
        t = np.concatenate([rng.uniform(-5.0, 10.0, 500), [0.0], np.asarray(ob.motion_pieces().lo[1:])])
        pos, rad = _pieces_position(ob.motion_pieces(), t)
        np.testing.assert_allclose(pos, ob.position_at(t), atol=1e-9)
        np.testing.assert_allclose(rad, ob.radius_at(t), atol=1e-12)
        assert np.all(ob.motion_pieces().radius + 0 >= 0)


def test_moving_circle_prediction():
    ob = kp.MovingCircle((1.0, 2.0), (0.5, -1.0), 0.3)
    np.testing.assert_allclose(ob.position_at(2.0), [2.0, 0.0])
    assert ob.position_at(np.zeros((3, 5))).shape == (3, 5, 2)
    assert ob.radius_at(7.0) == 0.3
    assert kp.MovingCircle((0, 0)).velocity == (0.0, 0.0)
    grow = kp.MovingCircle((0, 0), radius=0.2, radius_growth=0.1)
    np.testing.assert_allclose(grow.radius_at([-1.0, 0.0, 2.0]), [0.2, 0.2, 0.4])
    # Frozen, hashable values; variants via dataclasses.replace.
    with pytest.raises(dataclasses.FrozenInstanceError):
        ob.radius = 1.0
    assert dataclasses.replace(ob, radius=0.5).radius == 0.5
    assert ob == kp.MovingCircle([1, 2], np.array([0.5, -1.0]), 0.3)
    assert hash(ob) == hash(kp.MovingCircle((1, 2), (0.5, -1), 0.3))


def test_trajectory_obstacle_holds_its_ends():
    mate = kp.Trajectory.from_states([[0, 0, 1, 0], [2, 1, 0, 0]], [1.0, 3.0])
    ob = kp.TrajectoryObstacle(mate, 0.3)
    np.testing.assert_allclose(ob.position_at([-5.0, 1.0]), [[0, 0], [0, 0]])
    np.testing.assert_allclose(ob.position_at([3.0, 100.0]), [[2, 1], [2, 1]])
    np.testing.assert_allclose(ob.position_at(2.0), mate.state(2.0)[:2])
    assert ob == kp.TrajectoryObstacle(mate, 0.3)


def test_field():
    f = kp.Field()
    assert (f.length, f.width, f.play_length, f.play_width) == (22.0, 14.0, 22.0, 14.0)
    m = kp.Field.msl()
    assert m.bounds == (-11.0, 11.0, -7.0, 7.0)
    assert m.play_bounds == (-9.0, 9.0, -6.0, 6.0)
    np.testing.assert_array_equal(m.contains([[10.9, 6.9], [11.0, 0.0], [0.0, -7.5]]), [True, False, False])


def test_world_queries():
    world = kp.World(
        [kp.MovingCircle((1.0, 0.0), (-1.0, 0.0), 0.25), kp.MovingCircle((-3.0, 0.0), radius=0.5, radius_growth=0.1)],
        kp.Field(length=10.0, width=10.0),
        robot_radius=0.25,
    )
    np.testing.assert_allclose(world.obstacle_positions(1.0), [[0.0, 0.0], [-3.0, 0.0]])
    assert world.obstacle_positions(np.zeros(4)).shape == (4, 2, 2)
    np.testing.assert_allclose(world.obstacle_radii(2.0), [0.25, 0.7])
    assert world.in_collision([1.4, 0.0], 0.0) is True
    assert world.in_collision([0.0, 0.0, 5.0, 5.0], 0.0) is False  # a state works too
    assert world.in_collision([0.0, 0.0], 0.6) is True  # the disc has come to it
    assert world.in_collision([5.0, 0.0]) is True  # on the field line
    np.testing.assert_array_equal(world.in_collision([[1.4, 0.0], [0.0, 3.0]], [0.0, 0.0]), [True, False])
    np.testing.assert_allclose(world.surface_distances([0.0, 0.0], 0.0), [0.5, 2.25])
    assert world.n_obstacles == 2
    assert kp.World([]).obstacle_positions(0.0).shape == (0, 2)
    assert kp.World([]).in_collision([0.0, 0.0]) is False


def test_world_variants():
    world = kp.World([kp.MovingCircle((2.0, 0.0), radius=0.5)], robot_radius=0.25)
    traj = kp.Trajectory.hold([0.0, 0.0, 0.0, 0.0], duration=1.0)
    assert world.first_contact(traj) == math.inf
    bigger = world.with_robot_radius(1.5)
    assert bigger.robot_radius == 1.5 and bigger.first_contact(traj) == 0.0
    assert dataclasses.replace(world, robot_radius=1.5).packed().piece_radius[0] == 2.0
    assert world.with_obstacles([]).n_obstacles == 0
    assert world.field == kp.Field.msl()
    assert isinstance(world.obstacles, tuple)


# ---------------------------------------------------------------------------------------
# Bad input: every one refused with a message that names the argument
# ---------------------------------------------------------------------------------------

_TRAJ = kp.Trajectory.hold([0.0, 0.0, 0.0, 0.0], duration=1.0)


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: kp.MovingCircle((0.0, 0.0), (0.0, 0.0), -0.1), "radius"),
        (lambda: kp.MovingCircle((0.0, 0.0), (0.0, 0.0), math.nan), "radius"),
        (lambda: kp.MovingCircle((0.0, 0.0), (0.0, 0.0), math.inf), "radius"),
        (lambda: kp.MovingCircle((0.0, math.nan)), "position"),
        (lambda: kp.MovingCircle((0.0, 0.0, 1.0)), "position"),
        (lambda: kp.MovingCircle("ab"), "position"),
        (lambda: kp.MovingCircle((0.0, 0.0), (1.0,)), "velocity"),
        (lambda: kp.MovingCircle((0.0, 0.0), (math.inf, 0.0)), "velocity"),
        (lambda: kp.MovingCircle((0.0, 0.0), radius_growth=-1.0), "radius_growth"),
        (lambda: kp.MovingCircle((0.0, 0.0), radius_growth=0.1, growth_limit=-0.5), "growth_limit"),
        (lambda: kp.TrajectoryObstacle("not a trajectory", 0.2), "trajectory"),
        (lambda: kp.TrajectoryObstacle(_TRAJ, -0.2), "radius"),
        (lambda: kp.Field(length=-1.0), "length"),
        (lambda: kp.Field(width=math.nan), "width"),
        (lambda: kp.Field(length=10.0, play_length=12.0), "play_length"),
        (lambda: kp.Field(play_width=0.0), "play_width"),
        (lambda: kp.World([kp.MovingCircle((0, 0))], robot_radius=-0.1), "robot_radius"),
        (lambda: kp.World([kp.MovingCircle((0, 0))], robot_radius=math.nan), "robot_radius"),
        (lambda: kp.World([(0.0, 0.0)]), "obstacles[0]"),
        (lambda: kp.World(kp.MovingCircle((0, 0))), "obstacles"),
        (lambda: kp.World([], field=(22.0, 14.0)), "field"),
        (lambda: kp.World([]).first_contact("traj"), "traj"),
        (lambda: kp.World([]).first_contact(np.zeros((1, 2, 4))), "traj"),
        (lambda: kp.World([]).first_contact(_TRAJ, method="fast"), "method"),
        (lambda: kp.World([]).clearance(None), "traj"),
        (lambda: kp.World([]).first_contact_edges(np.zeros((3, 2, 3)), 0.0, 1.0), "coeffs"),
        (lambda: kp.World([]).first_contact_edges(np.zeros((3, 2, 4)), np.zeros(2), 1.0), "t_start"),
        (lambda: kp.World([]).first_contact_edges(np.zeros((3, 2, 4)), 0.0, np.ones(4)), "durations"),
        (lambda: kp.World([]).first_contact_edges(np.zeros((3, 2, 4)), 0.0, -1.0), "durations"),
        (lambda: kp.World([]).first_contact_edges(np.full((3, 2, 4), np.nan), 0.0, 1.0), "coeffs"),
        (lambda: kp.World([]).first_contact_edges(np.zeros((3, 2, 4)), math.inf, 1.0), "t_start"),
        (lambda: kp.World([]).in_collision([1.0, 2.0, 3.0]), "state_or_position"),
        (lambda: kp.World([]).in_collision([1.0, 2.0], math.nan), "t"),
        (lambda: kp.World([]).in_collision(np.zeros((3, 2)), np.zeros(4)), "t"),
        (lambda: kp.World([]).obstacle_positions("now"), "t"),
    ],
)
def test_bad_input_is_refused(make, name):
    with pytest.raises(kp.InvalidInputError) as info:
        make()
    assert str(info.value).startswith(f"{name}:"), str(info.value)
    assert isinstance(info.value, ValueError)


class _BrokenModel:
    """Claims the protocol but describes its motion badly."""

    def position_at(self, t):
        return np.zeros((*np.shape(t), 2))

    def radius_at(self, t):
        return np.zeros(np.shape(t))

    def motion_pieces(self):
        return MotionPieces(np.array([1.0]), np.array([0.0]), np.zeros(1), np.zeros((1, 2, 4)), np.ones(1), np.zeros(1))


class _ShrinkingModel(_BrokenModel):
    """A radius that would turn negative before the end of its window."""

    def motion_pieces(self):
        inf = np.array([np.inf])
        return MotionPieces(-inf, inf, np.zeros(1), np.zeros((1, 2, 4)), np.ones(1), -np.ones(1))


@pytest.mark.parametrize("model", [_BrokenModel(), _ShrinkingModel()])
def test_custom_model_pieces_are_checked(model):
    assert isinstance(model, ObstacleModel)
    with pytest.raises(kp.InvalidInputError, match=r"^obstacles\[0\]\.motion_pieces\(\)"):
        kp.World([model])


def test_growth_stops_at_its_limit():
    ob = kp.MovingCircle((0.0, 0.0), (1.0, 0.0), 0.25, radius_growth=0.2, growth_limit=0.3)
    np.testing.assert_allclose(ob.radius_at([-1.0, 0.0, 1.0, 1.5, 10.0]), [0.25, 0.25, 0.45, 0.55, 0.55])
    pieces = ob.motion_pieces()
    # Split at t = 0 and at t_cap = 1.5 s; the radius is affine (and continuous) across them.
    np.testing.assert_allclose(pieces.lo, [-np.inf, 0.0, 1.5])
    np.testing.assert_allclose(pieces.growth, [0.0, 0.2, 0.0])
    # The robot waits 0.9 m beside the obstacle's path as it passes at t = 5 s: clear with the cap
    # (0.25 + 0.3 + 0.25 = 0.8 m < 0.9 m), in contact without it (0.25 + 1.0 + 0.25 = 1.5 m).
    world_cap = kp.World([ob], None, robot_radius=0.25)
    world_free = kp.World([kp.MovingCircle((0.0, 0.0), (1.0, 0.0), 0.25, radius_growth=0.2)], None, robot_radius=0.25)
    edge = kp.Trajectory.from_states([[5.0, 0.9, 0.0, 0.0], [5.0, 0.9, 0.0, 0.0]], [4.0, 6.0])
    assert np.isinf(world_cap.first_contact(edge))
    assert 4.0 <= world_free.first_contact(edge) <= 6.0


def test_packing_keeps_obstacle_order_when_models_mix():
    mate = kp.Trajectory.from_states([[0, 0, 0, 0], [2, 0, 0, 0]], [1.0, 3.0])
    obstacles = [
        kp.MovingCircle((1.0, 0.0), (0.5, 0.0), 0.3),
        kp.TrajectoryObstacle(mate, 0.2),
        kp.MovingCircle((5.0, 1.0), (0.0, 0.0), 0.4, radius_growth=0.1, growth_limit=0.3),
        kp.MovingCircle((-1.0, 2.0), (0.0, -1.0), 0.25),
    ]
    packed = kp.World(obstacles, robot_radius=0.25).packed()
    assert np.all(np.diff(packed.piece_owner) >= 0)
    for k, ob in enumerate(obstacles):
        mine = packed.piece_owner == k
        pieces = ob.motion_pieces()
        np.testing.assert_array_equal(packed.piece_lo[mine], pieces.lo)
        np.testing.assert_array_equal(packed.piece_coeffs[mine], pieces.coeffs)
        np.testing.assert_array_equal(packed.piece_radius[mine], pieces.radius + 0.25)
        np.testing.assert_array_equal(packed.piece_growth[mine], pieces.growth)
    grown = kp.World(obstacles, robot_radius=0.25).with_robot_radius(0.4)
    np.testing.assert_allclose(grown.packed().piece_radius, packed.piece_radius + 0.15)
    assert grown.robot_radius == 0.4 and grown.obstacles == kp.World(obstacles).obstacles
