"""Shared helpers for the planner tests: random scenarios and oracles independent of the planner."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.dynamics.double_integrator import solve_tau

R = 0.5
ROBOT_RADIUS = 0.25


def random_world(rng: np.random.Generator, *, n_obstacles=None, field=None, speed=1.5, static_fraction=0.2):
    """A random world: moving (some standing) robots anywhere on the field."""
    field = field or kp.Field(length=rng.uniform(6.0, 22.0), width=rng.uniform(5.0, 14.0))
    n = int(rng.integers(0, 9)) if n_obstacles is None else n_obstacles
    obstacles = []
    for _ in range(n):
        p = rng.uniform([-field.length / 2, -field.width / 2], [field.length / 2, field.width / 2])
        v = np.zeros(2) if rng.random() < static_fraction else rng.uniform(-speed, speed, 2)
        obstacles.append(kp.MovingCircle(tuple(p), tuple(v), float(rng.uniform(0.1, 0.6))))
    return kp.World(obstacles, field, robot_radius=ROBOT_RADIUS)


def random_state(rng: np.random.Generator, world: kp.World, *, max_speed=2.0) -> np.ndarray:
    """A state inside the field (margin 0.3 m) with a random velocity; the discrete
    {-1, 0, 1} distribution hits zeros and ties, as Ruckig's tests do."""
    x_min, x_max, y_min, y_max = world.field.bounds
    p = rng.uniform([x_min + 0.3, y_min + 0.3], [x_max - 0.3, y_max - 0.3])
    if rng.random() < 0.3:
        v = rng.integers(-1, 2, 2).astype(float)
    else:
        s = max_speed * math.sqrt(rng.random())
        a = 2 * math.pi * rng.random()
        v = np.array([s * math.cos(a), s * math.sin(a)])
    return np.concatenate([p, v])


def dense_check(world: kp.World, traj: kp.Trajectory, dt: float = 1e-3, slack: float = 1e-9) -> None:
    """Independent oracle: sample ``traj`` every ``dt`` seconds (knots included) and test
    the distance to every obstacle at those real times, and the field lines."""
    t = np.union1d(np.arange(traj.t0, traj.t_end, dt), traj.knots)
    p = traj.state(t)[:, :2]
    for k, ob in enumerate(world.obstacles):
        centre = ob.position_at(t)
        gap = np.hypot(*(p - centre).T) - (ob.radius_at(t) + world.robot_radius)
        assert gap.min() > -slack, f"contact with obstacle {k} at t = {t[np.argmin(gap)]:.4f}: gap {gap.min():.3g}"
    if world.field is not None:
        half = np.array([world.field.length, world.field.width]) / 2
        assert np.all(np.abs(p) < half + slack), "trajectory leaves the field"


def check_continuity(traj: kp.Trajectory, tol: float = 1e-9) -> None:
    """Position and velocity agree at every inner knot (left edge end == right edge start)."""
    c, h = traj.coeffs, np.diff(traj.knots)
    for k in range(traj.n_edges - 1):
        s = h[k]
        pos = c[k, :, 0] + s * (c[k, :, 1] + s * (c[k, :, 2] + s * c[k, :, 3]))
        vel = c[k, :, 1] + s * (2 * c[k, :, 2] + 3 * s * c[k, :, 3])
        np.testing.assert_allclose(pos, c[k + 1, :, 0], atol=tol * max(1.0, np.abs(pos).max()))
        np.testing.assert_allclose(vel, c[k + 1, :, 1], atol=tol * max(1.0, np.abs(vel).max()))


def check_tree(
    world: kp.World,
    tree,
    r: float,
    start_time: float,
    *,
    recheck_edges=True,
    max_speed=math.inf,
    max_accel=math.inf,
) -> None:
    """Every node's time and cost recomputed from the root; every edge optimal (fitted to
    the limits, when given) and free.

    Walks the tree from the root (parents first), recomputing arrival times and costs
    from the edge solutions (``solve_tau``, the vectorised solver, not the planner's
    compiled one), and re-checks every edge at the times the tree stores with the
    vectorised numpy first-contact path: no stale time or cost may survive a rewire.
    """
    n = len(tree)
    assert tree.parents[0] == -1
    assert tree.arrival_times[0] == start_time
    assert tree.costs[0] == 0.0
    order = [0]
    children = {i: [] for i in range(n)}
    for i in range(1, n):
        assert 0 <= tree.parents[i] < n and tree.parents[i] != i
        children[int(tree.parents[i])].append(i)
    for i in order:
        order.extend(children[i])
    assert sorted(order) == list(range(n)), "the parent links do not form one tree"
    if tree.goal_index >= 0:
        assert not children[tree.goal_index], "the goal must be a leaf"
    t = np.empty(n)
    c = np.empty(n)
    t[0], c[0] = start_time, 0.0
    par = tree.parents[1:]
    if math.isinf(max_speed) and math.isinf(max_accel):
        tau, cost = solve_tau(tree.states[par], tree.states[1:], r)
    else:
        model = kp.DoubleIntegrator(r, max_speed=max_speed, max_accel=max_accel)
        tau, cost = model.fit(tree.states[par], tree.states[1:])
    # A fitted duration is found to a tolerance on the limit (FIT_TOL), not on tau: from
    # tau* rounded differently (compiled and array solvers) it can differ by ~1e-8.
    rtol = 1e-9 if math.isinf(max_speed) and math.isinf(max_accel) else 1e-7
    np.testing.assert_allclose(tree.edge_durations[1:], tau, rtol=rtol, atol=1e-12)
    np.testing.assert_allclose(tree.edge_costs[1:], cost, rtol=rtol, atol=1e-12)
    for i in order[1:]:
        p = tree.parents[i]
        t[i] = t[p] + tree.edge_durations[i]
        c[i] = c[p] + tree.edge_costs[i]
    np.testing.assert_allclose(tree.arrival_times, t, rtol=0, atol=1e-9 * max(1.0, abs(start_time)))
    np.testing.assert_allclose(tree.costs, c, rtol=1e-12, atol=1e-12)
    if recheck_edges and n > 1:
        hit = world.first_contact_edges(tree.edge_coeffs[1:], t[par], tree.edge_durations[1:], method="numpy")
        assert np.all(np.isinf(hit)), (
            f"tree edge in contact at its stored time: nodes {np.nonzero(np.isfinite(hit))[0] + 1}"
        )


def check_solution(world: kp.World, result, start, goal, r: float, start_time: float) -> None:
    """Everything a SOLVED result promises, checked independently of the planner."""
    traj = result.trajectory
    assert traj is not None
    assert traj.t0 == start_time
    np.testing.assert_allclose(traj.state(traj.t0), start, atol=1e-9)
    np.testing.assert_allclose(traj.state(traj.t_end), goal, atol=1e-7)
    check_continuity(traj)
    dense_check(world, traj)
    assert result.cost == pytest.approx(traj.cost(r), rel=1e-9, abs=1e-12)
    tree = result.tree
    chain = [tree.goal_index]
    while tree.parents[chain[-1]] >= 0:
        chain.append(int(tree.parents[chain[-1]]))
    assert result.cost == pytest.approx(float(np.sum(tree.edge_costs[chain])), rel=1e-12)
    np.testing.assert_allclose(traj.knots, tree.arrival_times[chain[::-1]], rtol=0, atol=0)


@pytest.fixture(scope="session")
def warm_planner():
    """Compile (or load) the planner once per session."""
    world = kp.World([kp.MovingCircle((0.0, 0.0), (0.0, 0.3), 0.3)], kp.Field(length=10.0, width=8.0))
    kp.plan(world, [-4, 0, 0, 0], [4, 0, 0, 0], kp.PlannerConfig(tree_size=10, try_direct=False), rng=0)
    return True
