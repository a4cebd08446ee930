"""Named scenarios: cases that broke, or would break, a first-contact check."""

from __future__ import annotations

import math

import numpy as np
import pytest
from world_oracle import check_reported, oracle_first_contact, paper_chord_check

import kinoplan as kp

METHODS = ["jit", "numpy"]


def _line(p, v, t0=0.0, duration=1.0):
    return kp.Trajectory.hold([p[0], p[1], v[0], v[1]], t0=t0, duration=duration)


@pytest.mark.parametrize("method", METHODS)
def test_tunnelling_crosser(method):
    """Robot at 3 m/s east, an obstacle at 3 m/s north through the same point at t = 0.53;
    radius sum 1 cm: in contact for 4.7 ms. Ten chords per edge against snapshots miss it."""
    world = kp.World([kp.MovingCircle((1.59, -1.59), (0.0, 3.0), 0.005)], None, robot_radius=0.005)
    traj = _line((0.0, 0.0), (3.0, 0.0), duration=1.0)
    expected = 0.53 - 0.01 / (3.0 * math.sqrt(2.0))  # |(3t - 1.59)(1, -1)| = 0.01
    assert world.first_contact(traj, method=method) == pytest.approx(expected, abs=1e-9)
    assert not paper_chord_check(world, traj.coeffs[0], 0.0, 1.0)


@pytest.mark.parametrize("method", METHODS)
def test_root_on_a_subdivision_point(method):
    """f(s) = (s - 3)^2 - 1 on [0, 4]: roots at s = 2 (the first bisection point) and at the
    end, so every interval that ends at the root has b_6 = 0 exactly. Found: reported 1e-5 s
    early until the ``b_6 == 0`` rule; now exact."""
    world = kp.World([kp.MovingCircle((3.0, 0.0), radius=0.5)], None, robot_radius=0.5)
    assert world.first_contact(_line((0.0, 0.0), (1.0, 0.0), duration=4.0), method=method) == 2.0


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("offset", [0.0, 1e-7, 1e-4, -1e-7, -1e-4])
def test_tangent_graze(method, offset):
    """Passing at (radius sum + offset): a touch, a near miss, or a shallow cut."""
    rsum = 0.5
    world = kp.World([kp.MovingCircle((2.0, rsum + offset), radius=0.25)], None, robot_radius=0.25)
    traj = _line((0.0, 0.0), (2.0, 0.0), duration=2.0)
    t = world.first_contact(traj, method=method)
    oracle = oracle_first_contact(world, traj.coeffs[0], 0.0, 2.0)
    assert check_reported(world, traj.coeffs[0], 0.0, 2.0, t, oracle) is None
    if offset < 0.0:
        assert t == pytest.approx(1.0 - math.sqrt(rsum**2 - (rsum + offset) ** 2) / 2.0, abs=1e-5)
    if offset >= 1e-4:
        assert t == math.inf


@pytest.mark.parametrize("method", METHODS)
def test_head_on_is_exact_and_never_late(method):
    """Gap 1 - 0.5 m closing at 1 m/s. Plain Illinois once stalled on such brackets when the
    end value was ~1e-16; steps kept tol/2 inside the bracket end it at once."""
    world = kp.World([kp.MovingCircle((1.0, 0.0), (-1.0, 0.0), 0.25)], None, robot_radius=0.25)
    t = world.first_contact(_line((0.0, 0.0), (0.0, 0.0), duration=1.0), method=method)
    assert t == pytest.approx(0.5, abs=1e-12) and t <= 0.5


@pytest.mark.parametrize("method", METHODS)
def test_first_of_several_obstacles_and_the_field(method):
    world = kp.World(
        [kp.MovingCircle((4.0, 0.0), radius=0.25), kp.MovingCircle((2.0, 0.0), radius=0.25)],
        kp.Field(length=5.0, width=5.0),
        robot_radius=0.25,
    )
    assert world.first_contact(_line((0.0, 0.0), (1.0, 0.0), duration=5.0), method=method) == pytest.approx(1.5)
    assert world.first_contact(_line((0.0, 0.0), (-1.0, 0.0), duration=5.0), method=method) == pytest.approx(2.5)


def test_edge_batch_shapes():
    world = kp.World([kp.MovingCircle((2.0, 0.0), radius=0.25)])
    c = np.zeros((3, 2, 4))
    c[:, 0, 1] = 1.0
    for method in METHODS:
        assert world.first_contact_edges(np.zeros((0, 2, 4)), np.zeros(0), np.zeros(0), method=method).shape == (0,)
        out = world.first_contact_edges(c, 0.0, [1.0, 2.0, 3.0], method=method)  # scalar t_start broadcasts
        assert out.shape == (3,) and out[0] == math.inf and out[1] == pytest.approx(1.5)
        assert isinstance(world.first_contact_edges(c[0], 0.0, 3.0, method=method), float)
