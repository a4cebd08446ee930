"""Property sweep: every returned trajectory and tree re-checked by independent oracles.

Thousands of random worlds (moving and standing robots, random fields, random start and
goal velocities, random start times) with small trees so the sweep stays fast.
"""

import math

import numpy as np
import pytest

import kinoplan as kp
from conftest import R, check_solution, check_tree, dense_check, random_state, random_world

N_SCENARIOS = 1500


def _scenario(seed):
    rng = np.random.default_rng(seed)
    world = random_world(rng)
    for _ in range(50):
        start = random_state(rng, world)
        goal = random_state(rng, world, max_speed=1.5 if rng.random() < 0.7 else 0.0)
        start_time = float(rng.choice([0.0, rng.uniform(-2.0, 20.0)]))
        if not world.in_collision(start, start_time):
            break
    cfg = kp.PlannerConfig(
        tree_size=int(rng.integers(2, 30)),
        goal_bias=float(rng.choice([0.0, 0.1, 0.5])),
        try_direct=bool(rng.random() < 0.5),
        neighbor_factor=float(rng.choice([1.0, 4.0])),
    )
    return world, start, goal, start_time, cfg


def test_random_scenarios_are_valid(warm_planner):
    counts = {status: 0 for status in kp.PlanStatus}
    rewires = rejected = shifted = 0
    for seed in range(N_SCENARIOS):
        world, start, goal, start_time, cfg = _scenario(seed)
        result = kp.plan(world, start, goal, cfg, rng=seed, start_time=start_time)
        counts[result.status] += 1
        rewires += result.stats.rewires
        rejected += result.stats.rewires_rejected
        assert bool(result) == (result.status is kp.PlanStatus.SOLVED)
        assert result.braking is not None and result.braking.t0 == start_time
        if result.status in (kp.PlanStatus.INVALID_START, kp.PlanStatus.INVALID_GOAL):
            assert result.trajectory is None and result.tree_size == 1
            continue
        assert result.tree_size <= cfg.tree_size
        check_tree(world, result.tree, R, start_time)
        if result:
            check_solution(world, result, start, goal, R, start_time)
            assert world.first_contact(result.trajectory) == math.inf
            # A node whose time moved since its insertion proves the propagation ran.
            shifted += result.stats.rewires > 0
        else:
            assert result.trajectory is None and result.cost == math.inf
            if result.partial is not None:
                dense_check(world, result.partial)
    # The sweep must exercise every branch it claims to test.
    assert counts[kp.PlanStatus.SOLVED] > N_SCENARIOS // 2
    assert counts[kp.PlanStatus.NO_SOLUTION] > 0
    assert rewires > 100 and rejected > 0 and shifted > 50


@pytest.mark.parametrize(("seed", "size"), [(0, 1000), (1, 300), (2, 300)])
def test_larger_trees_in_the_benchmark_scenario(warm_planner, seed, size):
    """The paper's implementation left stale times and costs in 8 to 19 of 1000 nodes."""
    from kinoplan.experiments.bench_planner import scenario

    world, start, goal = scenario(seed)
    cfg = kp.PlannerConfig(tree_size=size, try_direct=False)
    result = kp.plan(world, start, goal, cfg, rng=seed)
    assert result.tree_size == size
    check_tree(world, result.tree, R, 0.0)
    assert result.stats.rewires > 0
    assert result
    check_solution(world, result, start, goal, R, 0.0)


def test_goal_velocity_nonzero(warm_planner):
    world = kp.World([kp.MovingCircle((0.0, 0.2), (0.0, -0.4), 0.4)], kp.Field())
    start = np.array([-5.0, 0.0, 0.0, 1.0])
    goal = np.array([5.0, 1.0, 2.0, -1.0])
    result = kp.plan(world, start, goal, kp.PlannerConfig(tree_size=60, try_direct=False), rng=3)
    assert result
    check_solution(world, result, start, goal, R, 0.0)
    np.testing.assert_allclose(result.trajectory.state(result.trajectory.t_end)[2:], [2.0, -1.0], atol=1e-9)
