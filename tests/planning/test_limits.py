"""Hard limits |v| <= max_speed and |u| <= max_accel hold on every edge when set."""

import math

import numpy as np
import pytest

import kinoplan as kp
from conftest import check_solution, check_tree, random_state, random_world
from kinoplan.dynamics import cruise_profile
from kinoplan.dynamics.limits import (
    edge_max_control,
    edge_max_control_scalar,
    edge_max_speed,
    edge_max_speed_scalar,
    edge_within_limits_scalar,
)
from kinoplan.trajectory import hermite_coeffs


def _random_edges(rng, n):
    x0 = rng.normal(0.0, 3.0, (n, 4))
    x1 = rng.normal(0.0, 3.0, (n, 4))
    discrete = rng.random(n) < 0.3
    x0[discrete] = rng.integers(-1, 2, (discrete.sum(), 4))
    x1[discrete] = rng.integers(-1, 2, (discrete.sum(), 4))
    tau = rng.choice([0.0, 1e-6, 0.5, 3.0, 10.0], n) * rng.random(n)
    return hermite_coeffs(x0, x1, tau), tau


def test_scalar_limits_match_vectorised():
    rng = np.random.default_rng(0)
    c, tau = _random_edges(rng, 4000)
    vs = edge_max_speed(c, tau)
    vc = edge_max_control(c, tau)
    for k in range(c.shape[0]):
        assert edge_max_speed_scalar(c[k], tau[k]) == pytest.approx(vs[k], rel=1e-9, abs=1e-12)
        assert edge_max_control_scalar(c[k], tau[k]) == pytest.approx(vc[k], rel=1e-12, abs=1e-12)


def test_scalar_max_speed_against_dense_sampling():
    rng = np.random.default_rng(1)
    c, tau = _random_edges(rng, 500)
    for k in range(c.shape[0]):
        s = np.linspace(0.0, tau[k], 2001)
        v = c[k, :, 1, None] + s * (2 * c[k, :, 2, None] + 3 * s * c[k, :, 3, None])
        dense = np.hypot(*v).max()
        exact = edge_max_speed_scalar(c[k], tau[k])
        assert exact >= dense * (1 - 1e-12)
        assert exact <= dense * (1 + 1e-4) + 1e-12


def test_within_limits_scalar():
    c = np.zeros((2, 4))
    c[0, 1] = 1.0  # 1 m/s along x
    c[0, 2] = 0.5  # u = 1 m/s^2
    assert edge_within_limits_scalar(c, 1.0, math.inf, math.inf)
    assert edge_within_limits_scalar(c, 1.0, 2.0, 1.0)
    assert not edge_within_limits_scalar(c, 1.0, 1.9, 1.0)  # v(1) = 2
    assert not edge_within_limits_scalar(c, 1.0, 3.0, 0.9)


# Edges are fitted to the limits (smallest fitting duration >= tau*), not only filtered,
# so tight limits at the paper's r = 0.5 plan too (filtering alone solved 0 of 150 at
# max_accel = 1).
@pytest.mark.parametrize(
    ("max_speed", "max_accel", "r"),
    [(2.0, math.inf, 0.5), (math.inf, 1.0, 0.5), (2.5, 1.5, 0.5), (3.0, 3.0, 0.05), (math.inf, 1.0, 2.0)],
)
def test_plans_respect_limits(warm_planner, max_speed, max_accel, r):
    solved = valid = 0
    for seed in range(150):
        rng = np.random.default_rng(seed)
        world = random_world(rng, n_obstacles=int(rng.integers(0, 5)))
        start = random_state(rng, world, max_speed=min(max_speed, 2.0) * 0.9)
        goal = random_state(rng, world, max_speed=min(max_speed, 2.0) * 0.9)
        cfg = kp.PlannerConfig(r=r, tree_size=25, max_speed=max_speed, max_accel=max_accel, try_direct=bool(seed % 2))
        result = kp.plan(world, start, goal, cfg, rng=seed)
        if result.status in (kp.PlanStatus.INVALID_START, kp.PlanStatus.INVALID_GOAL):
            continue
        valid += 1
        tree = result.tree
        check_tree(world, tree, r, 0.0, max_speed=max_speed, max_accel=max_accel)
        edges = tree.edge_coeffs[1:]
        assert np.all(edge_max_speed(edges, tree.edge_durations[1:]) <= max_speed * (1 + 1e-9))
        assert np.all(edge_max_control(edges, tree.edge_durations[1:]) <= max_accel * (1 + 1e-9))
        assert np.all(np.hypot(tree.states[:, 2], tree.states[:, 3]) <= max_speed * (1 + 1e-9))
        if result:
            solved += 1
            check_solution(world, result, start, goal, r, 0.0)
            assert result.trajectory.max_speed() <= max_speed * (1 + 1e-9)
            assert result.trajectory.max_control() <= max_accel * (1 + 1e-9)
    assert solved >= 0.85 * valid, (solved, valid)  # the unlimited planner: 0.90 to 1.0


def test_tight_accel_limit_solves(warm_planner):
    """The issue's case: r = 0.5 with max_accel = 1 m/s² solved 0 of 150 plans when edges
    were only filtered; with fitted edges most solve (129 of 147), within the limit."""
    solved = valid = 0
    for seed in range(150):
        rng = np.random.default_rng(10_000 + seed)
        world = random_world(rng, n_obstacles=int(rng.integers(0, 5)))
        start = random_state(rng, world, max_speed=1.8)
        goal = random_state(rng, world, max_speed=1.8)
        cfg = kp.PlannerConfig(r=0.5, tree_size=40, max_accel=1.0)
        result = kp.plan(world, start, goal, cfg, rng=seed)
        if result.status in (kp.PlanStatus.INVALID_START, kp.PlanStatus.INVALID_GOAL):
            continue
        valid += 1
        if result:
            solved += 1
            assert result.trajectory.max_control() <= 1.0 + 1e-9
    # Some starts cannot stop in time at 1 m/s² (1.6 m at 1.8 m/s) before a line or robot.
    assert valid > 100 and solved >= 0.8 * valid, (solved, valid)


def test_fast_measured_start_may_slow_down(warm_planner):
    """A start above max_speed is no error: its edges may keep its own speed."""
    world = kp.World([], kp.Field())
    start, goal = np.array([-4.0, 0.0, 3.0, 0.0]), np.array([4.0, 0.0, 0.0, 0.0])
    result = kp.plan(world, start, goal, kp.PlannerConfig(tree_size=40, max_speed=2.0, max_accel=3.0), rng=0)
    assert result
    assert result.trajectory.max_speed() <= 3.0 * (1 + 1e-9)
    assert result.trajectory.max_control() <= 3.0 * (1 + 1e-9)


def test_limits_bind(warm_planner):
    """A speed limit below the unconstrained optimum's peak speed makes the direct edge
    slower (fitted): it is no longer returned at once as optimal, the tree grows on and
    the plan keeps the limit."""
    world = kp.World([], kp.Field())
    start, goal = np.array([-8.0, 0.0, 0.0, 0.0]), np.array([8.0, 0.0, 0.0, 0.0])
    free = kp.plan(world, start, goal, kp.PlannerConfig(tree_size=60), rng=0)
    assert free.stats.direct and free.stats.stopped_by == "direct"
    vmax = free.trajectory.max_speed()
    cfg = kp.PlannerConfig(tree_size=150, max_speed=0.8 * vmax)
    limited = kp.plan(world, start, goal, cfg, rng=0)
    assert not limited.stats.direct and limited.stats.limit_fits > 0
    assert limited.stats.first_solution_iteration == 0  # the fitted direct edge, first
    assert limited.tree_size == 150
    assert limited
    assert limited.trajectory.max_speed() <= 0.8 * vmax * (1 + 1e-9)
    assert limited.cost > free.cost
    fitted_direct = kp.DoubleIntegrator(0.5, max_speed=0.8 * vmax).fit(start, goal)[1]
    assert limited.cost <= fitted_direct * (1 + 1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_trapezoid_seeds_plan_near_time_optimal(warm_planner, seed):
    """Seeded with the accelerate-cruise-brake profile, the limited planner drives it: a
    single cubic would need 1.5 d / v (9.4 s here), the trapezoid d / v + v / a (7.3 s)."""
    world = kp.World([], kp.Field.msl())
    start, goal = np.array([-8.0, -5.0, 0.0, 0.0]), np.array([8.0, 5.0, 0.0, 0.0])
    v, a = 3.0, 3.0
    d = float(np.hypot(*(goal[:2] - start[:2])))
    assert d == pytest.approx(18.87, abs=0.01)
    seed_traj = cruise_profile(start, goal[:2], max_speed=v, max_accel=a)
    cfg = kp.PlannerConfig(r=0.02, max_speed=v, max_accel=a)
    result = kp.plan(world, start, goal, cfg, rng=seed, previous=seed_traj)
    assert result and result.stats.seeds == 2
    assert result.trajectory.duration <= 1.02 * (d / v + v / a)
    assert result.trajectory.max_speed() <= v * (1 + 1e-9)
    assert result.trajectory.max_control() <= a * (1 + 1e-9)
    check_solution(world, result, start, goal, 0.02, 0.0)
    check_tree(world, result.tree, 0.02, 0.0, max_speed=v, max_accel=a)
