"""Hard limits |v| <= max_speed and |u| <= max_accel hold on every edge when set."""

import math

import numpy as np
import pytest
from conftest import check_solution, check_tree, random_state, random_world

import kinoplan as kp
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


# The planner filters optimal edges by the limits, it does not reshape them, so the input
# weight r has to suit the limit: at r = 0.5 the optimal edges between sampled states
# mostly exceed 1 m/s², at r = 2 most fit.
@pytest.mark.parametrize(("max_speed", "max_accel", "r"), [(2.0, math.inf, 0.5), (math.inf, 1.0, 2.0), (2.5, 1.5, 2.0)])
def test_plans_respect_limits(warm_planner, max_speed, max_accel, r):
    solved = 0
    for seed in range(150):
        rng = np.random.default_rng(seed)
        world = random_world(rng, n_obstacles=int(rng.integers(0, 5)))
        start = random_state(rng, world, max_speed=min(max_speed, 2.0) * 0.9)
        goal = random_state(rng, world, max_speed=min(max_speed, 2.0) * 0.9)
        cfg = kp.PlannerConfig(r=r, tree_size=25, max_speed=max_speed, max_accel=max_accel, try_direct=bool(seed % 2))
        result = kp.plan(world, start, goal, cfg, rng=seed)
        if result.status in (kp.PlanStatus.INVALID_START, kp.PlanStatus.INVALID_GOAL):
            continue
        tree = result.tree
        check_tree(world, tree, r, 0.0)
        edges = tree.edge_coeffs[1:]
        assert np.all(edge_max_speed(edges, tree.edge_durations[1:]) <= max_speed * (1 + 1e-9))
        assert np.all(edge_max_control(edges, tree.edge_durations[1:]) <= max_accel * (1 + 1e-9))
        assert np.all(np.hypot(tree.states[:, 2], tree.states[:, 3]) <= max_speed * (1 + 1e-9))
        if result:
            solved += 1
            check_solution(world, result, start, goal, r, 0.0)
            assert result.trajectory.max_speed() <= max_speed * (1 + 1e-9)
            assert result.trajectory.max_control() <= max_accel * (1 + 1e-9)
    assert solved > 75


def test_limits_bind(warm_planner):
    """A speed limit below the unconstrained optimum's peak speed rules out the direct
    edge; the tree finds a slower route of several shorter edges."""
    world = kp.World([], kp.Field())
    start, goal = np.array([-8.0, 0.0, 0.0, 0.0]), np.array([8.0, 0.0, 0.0, 0.0])
    free = kp.plan(world, start, goal, kp.PlannerConfig(tree_size=60), rng=0)
    vmax = free.trajectory.max_speed()
    cfg = kp.PlannerConfig(tree_size=150, max_speed=0.8 * vmax)
    limited = kp.plan(world, start, goal, cfg, rng=0)
    assert not limited.stats.direct and limited.stats.limit_rejections > 0
    assert limited
    assert limited.trajectory.max_speed() <= 0.8 * vmax * (1 + 1e-9)
    assert limited.cost > free.cost
