"""World.first_contact: reference values, and thousands of random edges against the oracle.

A missed contact is a failure; a reported contact must be within 1 ms of the oracle's
first contact or at a time where the robot is within 1 mm of contact.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from world_oracle import (
    check_reported,
    crosser,
    oracle_first_contact,
    paper_chord_check,
    random_edge,
    random_field,
    random_obstacle,
    random_trajectory_obstacle,
)

import kinoplan as kp

METHODS = ["jit", "numpy"]


def _hold(p, v=(0.0, 0.0), t0=0.0, duration=3.0):
    return kp.Trajectory.hold([p[0], p[1], v[0], v[1]], t0=t0, duration=duration)


# ---------------------------------------------------------------------------------------
# Reference values
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
def test_head_on_closing(method):
    # Gap 3 - (0.3 + 0.2) = 2.5 m closing at 2 m/s: contact after 1.25 s.
    world = kp.World([kp.MovingCircle((3.0, 0.0), (-2.0, 0.0), 0.3)], None, robot_radius=0.2)
    assert world.first_contact(_hold((0, 0)), method=method) == pytest.approx(1.25, abs=1e-8)
    # The same edge starting later sees the obstacle where the prediction puts it then.
    assert world.first_contact(_hold((0, 0), t0=1.0), method=method) == pytest.approx(1.25, abs=1e-8)
    assert world.first_contact(_hold((0, 0), t0=1.5), method=method) == 1.5  # already inside
    assert world.first_contact(_hold((0, 0), duration=1.2), method=method) == math.inf


@pytest.mark.parametrize("method", METHODS)
def test_moving_robot_and_obstacle(method):
    # Robot at 1 m/s along x, obstacle crossing along y at 3 m/s, centres meet at (2, 0) at
    # t = 2; radius sum 0.5. Relative position (2 - t, 3(2 - t)) -> |.| = sqrt(10)|2 - t|.
    world = kp.World([kp.MovingCircle((2.0, -6.0), (0.0, 3.0), 0.25)], kp.Field(), robot_radius=0.25)
    expected = 2.0 - 0.5 / math.sqrt(10.0)
    traj = _hold((0, 0), (1.0, 0.0), duration=4.0)
    assert world.first_contact(traj, method=method) == pytest.approx(expected, abs=1e-8)
    assert world.first_contact(traj, method=method) <= expected + 1e-12  # never late (up to rounding)


@pytest.mark.parametrize("method", METHODS)
def test_field_exit(method):
    world = kp.World([], kp.Field(length=4.0, width=4.0))
    assert world.first_contact(_hold((0, 0), (1.0, 0.0), duration=5.0), method=method) == pytest.approx(2.0, abs=1e-8)
    assert world.first_contact(_hold((0, 0), (0.0, -0.5), duration=5.0), method=method) == pytest.approx(4.0, abs=1e-8)
    assert world.first_contact(_hold((0, 0), (1.0, 0.0), duration=1.9), method=method) == math.inf
    # Starting outside is a contact at once; an unbounded world has no lines.
    assert world.first_contact(_hold((3.0, 0.0), duration=1.0), method=method) == 0.0
    assert kp.World([], None).first_contact(_hold((30.0, 0.0)), method=method) == math.inf
    # A cubic that bulges out and back: x(s) = 3 s (1 - s) * 4 peaks at 3 m at s = 0.5.
    c = np.zeros((1, 2, 4))
    c[0, 0, 1], c[0, 0, 2] = 12.0, -12.0
    t = world.first_contact(kp.Trajectory._trusted(np.array([0.0, 1.0]), c), method=method)
    assert t == pytest.approx(0.5 - math.sqrt(1.0 / 12.0), abs=1e-8)  # 12 s - 12 s^2 = 2


@pytest.mark.parametrize("method", METHODS)
def test_msl_field_is_22_by_14(method):
    world = kp.World([], kp.Field.msl())
    assert world.first_contact(_hold((10.0, 0.0), (1.0, 0.0), duration=2.0), method=method) == pytest.approx(1.0)
    assert world.first_contact(_hold((0.0, 6.5), (0.0, 1.0), duration=2.0), method=method) == pytest.approx(0.5)


@pytest.mark.parametrize("method", METHODS)
def test_growing_radius(method):
    # Standing obstacle 2 m away, radius 0.25 + 0.1 t, robot radius 0.25: 0.5 + 0.1 t = 2 at t = 15.
    world = kp.World([kp.MovingCircle((2.0, 0.0), radius=0.25, radius_growth=0.1)], None, robot_radius=0.25)
    assert world.first_contact(_hold((0, 0), duration=20.0), method=method) == pytest.approx(15.0, abs=1e-7)
    # Growth counts prediction time from the snapshot (t = 0), not from the edge start.
    assert world.first_contact(_hold((0, 0), t0=-5.0, duration=25.0), method=method) == pytest.approx(15.0, abs=1e-7)
    assert world.first_contact(_hold((0, 0), t0=10.0, duration=10.0), method=method) == pytest.approx(15.0, abs=1e-7)
    # Growing while approaching: gap 3 - 0.5 closes at 1 + 0.5 m/s.
    world = kp.World([kp.MovingCircle((3.0, 0.0), (-1.0, 0.0), 0.25, radius_growth=0.5)], None, robot_radius=0.25)
    assert world.first_contact(_hold((0, 0)), method=method) == pytest.approx(2.5 / 1.5, abs=1e-8)


@pytest.mark.parametrize("method", METHODS)
def test_trajectory_obstacle(method):
    # A teammate at constant velocity -2 m/s from x = 5 (t = 1) to x = 1 (t = 3), then stops.
    mate = kp.Trajectory.from_states([[5.0, 0.0, -2.0, 0.0], [1.0, 0.0, -2.0, 0.0]], [1.0, 3.0])
    world = kp.World([kp.TrajectoryObstacle(mate, 0.25)], None, robot_radius=1.25)
    # Radius sum 1.5: contact when x = 1.5, at t = 1 + 3.5 / 2.
    assert world.first_contact(_hold((0, 0), duration=5.0), method=method) == pytest.approx(2.75, abs=1e-8)
    # Before t0 the teammate stands at its start: a robot passing x = 5 at t = 0.5 touches it.
    world = kp.World([kp.TrajectoryObstacle(mate, 0.25)], None, robot_radius=0.25)
    t = world.first_contact(_hold((0.0, 0.0), (10.0, 0.0), duration=1.0), method=method)
    assert t == pytest.approx(0.45, abs=1e-8)
    # After t_end it stands at x = 1 forever.
    t = world.first_contact(_hold((1.0, 3.0), (0.0, -1.0), t0=10.0, duration=5.0), method=method)
    assert t == pytest.approx(12.5, abs=1e-8)


@pytest.mark.parametrize("method", METHODS)
def test_zero_and_hundred_obstacles(method):
    traj = _hold((0.0, 0.0), (1.0, 0.5), duration=3.0)
    assert kp.World([]).first_contact(traj, method=method) == math.inf
    rng = np.random.default_rng(5)
    obs = [random_obstacle(rng) for _ in range(100)]
    world = kp.World(obs, kp.Field.msl(), robot_radius=0.2)
    t = world.first_contact(traj, method=method)
    oracle = oracle_first_contact(world, traj.coeffs[0], 0.0, 3.0)
    assert check_reported(world, traj.coeffs[0], 0.0, 3.0, t, oracle) is None
    assert t < math.inf  # 100 discs on the field: this path does meet one


@pytest.mark.parametrize("method", METHODS)
def test_multi_edge_trajectory_returns_earliest(method):
    rng = np.random.default_rng(11)
    states = np.concatenate([rng.uniform(-5, 5, (6, 2)), rng.uniform(-2, 2, (6, 2))], axis=1)
    traj = kp.Trajectory.from_states(states, np.cumsum([0.3, 0.8, 0.5, 1.2, 0.7, 0.9]))
    world = kp.World([random_obstacle(rng) for _ in range(15)], kp.Field.msl())
    per_edge = world.first_contact_edges(traj.coeffs, traj.knots[:-1], np.diff(traj.knots), method=method)
    assert world.first_contact(traj, method=method) == per_edge.min()


@pytest.mark.parametrize("method", METHODS)
def test_zero_duration_edge(method):
    world = kp.World([kp.MovingCircle((1.0, 0.0), radius=0.5)], None, robot_radius=0.5)
    assert world.first_contact(_hold((0.2, 0.0), duration=0.0), method=method) == 0.0
    assert world.first_contact(_hold((-0.2, 0.0), duration=0.0), method=method) == math.inf


@pytest.mark.parametrize("method", METHODS)
def test_touching_counts_as_contact(method):
    # Closed contact set: distance == radius sum is contact (conservative by zero width).
    world = kp.World([kp.MovingCircle((1.0, 0.0), radius=0.5)], None, robot_radius=0.5)
    assert world.first_contact(_hold((0.0, 0.0), duration=1.0), method=method) == 0.0


# ---------------------------------------------------------------------------------------
# Random property sweeps against the oracle
# ---------------------------------------------------------------------------------------


def _random_case(rng):
    c, t0, dur = random_edge(rng)
    obs = [random_obstacle(rng, growth=True) for _ in range(int(rng.integers(0, 11)))]
    obs += [random_trajectory_obstacle(rng, growth=True) for _ in range(int(rng.integers(0, 3)))]
    world = kp.World(obs, random_field(rng), robot_radius=float(rng.uniform(0.0, 0.3)))
    return world, c, t0, dur


def _crosser_case(rng):
    c, t0, dur = random_edge(rng, pos=5.0, vel=4.0, dur=(0.05, 2.0))
    rr = float(rng.uniform(0.0, 0.004))
    obs = [crosser(rng, c, t0, dur, robot_radius=rr) for _ in range(int(rng.integers(1, 4)))]
    obs += [random_obstacle(rng) for _ in range(int(rng.integers(0, 3)))]
    rng.shuffle(obs)
    return kp.World(obs, None, robot_radius=rr), c, t0, dur


def _field_case(rng):
    c, t0, dur = random_edge(rng, pos=4.0, vel=4.0)
    half = rng.uniform(2.0, 5.0, 2)
    field = kp.Field(length=float(2 * half[0]), width=float(2 * half[1]))
    return kp.World([random_obstacle(rng) for _ in range(int(rng.integers(0, 3)))], field), c, t0, dur


_KINDS = {"random": (_random_case, 900, 1), "crosser": (_crosser_case, 1500, 2), "field": (_field_case, 300, 3)}


@pytest.fixture(scope="module", params=sorted(_KINDS))
def cases(request):
    make, n, seed = _KINDS[request.param]
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        world, c, t0, dur = make(rng)
        out.append((world, c, t0, dur, oracle_first_contact(world, c, t0, dur)))
    return request.param, out


@pytest.mark.parametrize("method", METHODS)
def test_against_oracle(cases, method):
    kind, items = cases
    failures = []
    for i, (world, c, t0, dur, oracle) in enumerate(items):
        t = world.first_contact_edges(c, t0, dur, method=method)
        problem = check_reported(world, c, t0, dur, t, oracle)
        if problem:
            failures.append(f"{kind} case {i}: {problem}")
    assert not failures, "\n".join(failures[:10]) + f"\n({len(failures)} of {len(items)} failed)"


def test_sweeps_cover_contacts_grazes_and_tunnelling(cases):
    """The sweeps are not trivial: contacts and misses, near-grazes, and crossings that the
    paper's ten-chord check misses between its samples."""
    kind, items = cases
    hits = sum(o.t_hit < math.inf for *_, o in items)
    assert 0.2 * len(items) < hits < 0.9 * len(items)
    if kind == "crosser":
        grazes = sum(abs(o.min_margin) < 1e-3 for *_, o in items)
        assert grazes > 50
        tunnels = sum(o.t_hit < math.inf and not paper_chord_check(w, c, t0, dur) for w, c, t0, dur, o in items[:400])
        assert tunnels > 20
