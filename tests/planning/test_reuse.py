"""Replanning with the previous plan: re-timed, re-checked, never worse than its remainder."""

import numpy as np
import pytest

import kinoplan as kp
from conftest import R, check_solution, check_tree
from kinoplan.experiments.bench_planner import scenario

CFG = kp.PlannerConfig(tree_size=40, try_direct=False)


@pytest.mark.parametrize("seed", range(12))
def test_replan_is_never_worse_than_the_remainder(warm_planner, seed):
    world, start, goal = scenario(300 + seed)
    first = kp.plan(world, start, goal, CFG, rng=seed)
    assert first
    t1 = first.start_time + 1.0 / 3.0
    state = first.trajectory.state(t1)
    remainder = first.trajectory.after(t1).cost(R)
    again = kp.plan(world, state, goal, CFG, rng=seed + 100, start_time=t1, previous=first)
    assert again.stats.seeds > 0
    assert again
    check_solution(world, again, state, goal, R, t1)
    check_tree(world, again.tree, R, t1)
    # The remainder is re-found (optimal edges have optimal tails), so the replan can
    # only improve on it.
    assert again.cost <= remainder * (1 + 1e-9)


def test_replanning_along_the_whole_trajectory(warm_planner):
    """Ruckig-style: replan from intermediate states of the plan being followed."""
    world, start, goal = scenario(42)
    result = kp.plan(world, start, goal, CFG, rng=0)
    assert result
    t = 0.0
    for step in range(1, 40):
        t = step * 0.5
        if t >= result.trajectory.t_end:
            break
        state = result.trajectory.state(t)
        nxt = kp.plan(world, state, goal, CFG, rng=step, start_time=t, previous=result)
        assert nxt, f"replan at t = {t} failed"
        check_solution(world, nxt, state, goal, R, t)
        result = nxt
    assert step > 5


def test_previous_as_trajectory_and_flag_off(warm_planner):
    world, start, goal = scenario(5)
    first = kp.plan(world, start, goal, CFG, rng=1)
    t1 = 0.5
    state = first.trajectory.state(t1)
    with_traj = kp.plan(world, state, goal, CFG, rng=2, start_time=t1, previous=first.trajectory)
    with_result = kp.plan(world, state, goal, CFG, rng=2, start_time=t1, previous=first)
    np.testing.assert_array_equal(with_traj.tree.states, with_result.tree.states)
    off = kp.plan(
        world,
        state,
        goal,
        kp.PlannerConfig(tree_size=40, try_direct=False, reuse_previous=False),
        rng=2,
        start_time=t1,
        previous=first,
    )
    assert off.stats.seeds == 0 and with_traj.stats.seeds > 0


def test_stale_or_failed_previous_plans(warm_planner):
    world, start, goal = scenario(6)
    first = kp.plan(world, start, goal, CFG, rng=1)
    late = first.trajectory.t_end + 1.0
    state = np.array([0.0, 0.0, 0.0, 0.0])
    res = kp.plan(world, state, goal, CFG, rng=2, start_time=late, previous=first)
    assert res.stats.seeds == 0  # nothing of it remains
    # A failed plan offers its partial route.
    wall = [kp.MovingCircle((0.0, float(y)), (0.0, 0.0), 0.5) for y in np.arange(-7.0, 7.01, 0.8)]
    blocked = kp.World(wall, kp.Field.msl())
    failed = kp.plan(blocked, start, goal, CFG, rng=3)
    assert not failed and failed.partial is not None
    res = kp.plan(blocked, start, goal, CFG, rng=4, previous=failed)
    assert res.stats.seeds == failed.partial.n_edges
    check_tree(blocked, res.tree, R, 0.0)


def test_previous_with_a_moved_obstacle_is_rechecked(warm_planner):
    """If the world changed, the old route is re-checked and dropped where it now collides."""
    world, start, goal = scenario(8)
    first = kp.plan(world, start, goal, CFG, rng=1)
    t1 = 1.0
    mid = first.trajectory.state(t1 + 2.0)
    # A new robot standing right on the old route.
    changed = kp.World([*world.obstacles, kp.MovingCircle(tuple(mid[:2]), (0.0, 0.0), 0.4)], world.field)
    state = first.trajectory.state(t1)
    res = kp.plan(changed, state, goal, CFG, rng=2, start_time=t1, previous=first)
    check_tree(changed, res.tree, R, t1)
    if res:
        check_solution(changed, res, state, goal, R, t1)
