"""World.clearance: exact minimum surface distance, against dense sampling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from world_oracle import random_edge, random_obstacle, random_trajectory_obstacle, robot_position

import kinoplan as kp


def test_reference_values():
    # Passing a standing disc at 1 m: surface gap 1 - 0.5 at the closest approach, t = 2.
    world = kp.World([kp.MovingCircle((2.0, 1.0), radius=0.25)], robot_radius=0.25)
    traj = kp.Trajectory.hold([0.0, 0.0, 1.0, 0.0], duration=4.0)
    c = world.clearance(traj)
    assert c.distance == pytest.approx(0.5, abs=1e-12)
    assert c.time == pytest.approx(2.0, abs=1e-9)
    assert c.obstacle == 0
    # Overlap is negative: centres coincide at t = 2.
    world = kp.World([kp.MovingCircle((2.0, 0.0), radius=0.25)], robot_radius=0.25)
    assert world.clearance(traj).distance == pytest.approx(-0.5, abs=1e-9)
    # The closest approach may be at an end.
    short = kp.Trajectory.hold([0.0, 0.0, 1.0, 0.0], duration=1.0)
    assert world.clearance(short) == pytest.approx((0.5, 1.0, 0))
    # A growing radius counts: gap 2 - 0.5 - 0.1 t over [0, 5] is smallest at the end.
    world = kp.World([kp.MovingCircle((2.0, 0.0), radius=0.25, radius_growth=0.1)], robot_radius=0.25)
    c = world.clearance(kp.Trajectory.hold([0.0, 0.0, 0.0, 0.0], duration=5.0))
    assert (c.distance, c.time) == pytest.approx((1.0, 5.0))


def test_no_obstacles():
    traj = kp.Trajectory.hold([0.0, 0.0, 1.0, 0.0], t0=2.0, duration=1.0)
    assert kp.World([]).clearance(traj) == (math.inf, 2.0, -1)


def test_picks_the_closest_obstacle():
    world = kp.World(
        [kp.MovingCircle((5.0, 3.0), radius=0.3), kp.MovingCircle((3.0, -1.0), (0.0, 0.5), 0.3)], robot_radius=0.2
    )
    traj = kp.Trajectory.hold([0.0, 0.0, 1.0, 0.0], duration=6.0)
    c = world.clearance(traj)
    assert c.obstacle == 1
    # Relative motion (t - 3, 1 - 0.5 t): closest at t = 2.8 (d/dt = 0), gap sqrt(0.2) - 0.5.
    assert c.distance == pytest.approx(math.sqrt(0.2) - 0.5, abs=1e-12)
    assert c.time == pytest.approx(2.8, abs=1e-7)


@pytest.mark.parametrize("seed", range(4))
def test_against_dense_sampling(seed):
    rng = np.random.default_rng(100 + seed)
    for _ in range(100):
        c, t0, dur = random_edge(rng, pos=5.0, vel=4.0)
        obs = [random_obstacle(rng, growth=True) for _ in range(int(rng.integers(1, 6)))]
        obs += [random_trajectory_obstacle(rng, growth=True) for _ in range(int(rng.integers(0, 2)))]
        world = kp.World(obs, None, robot_radius=float(rng.uniform(0, 0.3)))
        traj = kp.Trajectory._trusted(np.array([t0, t0 + dur]), c[None])
        got = world.clearance(traj)
        t = t0 + dur * np.linspace(0.0, 1.0, 20_001)
        sampled = world.surface_distances(robot_position(c, t0, t), t)  # (T, K)
        lowest = float(sampled.min())
        # Exact minimum: never above any sample, and close to the best one.
        assert got.distance <= lowest + 1e-9
        assert got.distance >= lowest - 1e-4  # the grid's spacing bounds the gap
        # Self-consistent: the reported obstacle is that far away at the reported time.
        at = world.surface_distances(robot_position(c, t0, got.time), got.time)
        assert at[got.obstacle] == pytest.approx(got.distance, abs=1e-9)
        assert t0 <= got.time <= t0 + dur
