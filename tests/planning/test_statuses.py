"""Every outcome is a status (reached here by a named scenario); bad input raises."""

import math
import threading

import numpy as np
import pytest

import kinoplan as kp
from conftest import R, check_solution, check_tree, dense_check

FIELD = kp.Field(length=12.0, width=8.0)
START = np.array([-5.0, 0.0, 0.0, 0.0])
GOAL = np.array([5.0, 0.0, 0.0, 0.0])
SMALL = kp.PlannerConfig(tree_size=30)


def _wall(x=0.0, radius=0.5):
    """Standing robots shoulder to shoulder across the whole field at ``x``."""
    ys = np.arange(-4.0, 4.01, 0.8)
    return [kp.MovingCircle((x, float(y)), (0.0, 0.0), radius) for y in ys]


def test_solved_among_moving_obstacles(warm_planner):
    world = kp.World([kp.MovingCircle((0.0, -2.0), (0.0, 1.0), 0.5)], FIELD)
    result = kp.plan(world, START, GOAL, SMALL, rng=0)
    assert result.status is kp.PlanStatus.SOLVED and bool(result) and bool(result.status)
    check_solution(world, result, START, GOAL, R, 0.0)


def test_direct_edge_is_returned_when_free(warm_planner):
    world = kp.World([], FIELD)
    result = kp.plan(world, START, GOAL, SMALL, rng=0)
    assert result.stats.direct and result.stats.stopped_by == "direct"
    assert result.tree_size == 1 and result.trajectory.n_edges == 1
    assert result.cost == pytest.approx(float(kp.DoubleIntegrator(R).cost(START, GOAL)), rel=1e-12)
    # Without it the tree cannot do better than the unconstrained optimum.
    grown = kp.plan(world, START, GOAL, kp.PlannerConfig(tree_size=30, try_direct=False), rng=0)
    assert grown.cost >= result.cost * (1 - 1e-12)


def test_start_equal_to_goal(warm_planner):
    world = kp.World([], FIELD)
    result = kp.plan(world, START, START, SMALL, rng=0)
    assert result and result.cost == 0.0 and result.trajectory.duration == 0.0


def test_no_solution_behind_a_wall(warm_planner):
    world = kp.World(_wall(), FIELD)
    result = kp.plan(world, START, GOAL, SMALL, rng=0)
    assert result.status is kp.PlanStatus.NO_SOLUTION and not result and not result.status
    assert result.trajectory is None and result.cost == math.inf
    assert result.tree_size == 30
    check_tree(world, result.tree, R, 0.0)
    # The best partial plan heads for the goal and is itself collision-free.
    assert result.partial is not None
    dense_check(world, result.partial)
    assert result.partial.t0 == 0.0
    end = result.partial.state(result.partial.t_end)
    assert np.hypot(*(end[:2] - GOAL[:2])) < np.hypot(*(START[:2] - GOAL[:2]))
    assert result.stats.stopped_by == "tree_size"


def test_no_solution_carries_a_braking_trajectory(warm_planner):
    world = kp.World(_wall(), FIELD)
    start = np.array([-5.0, 0.0, 2.0, 1.0])
    result = kp.plan(world, start, GOAL, kp.PlannerConfig(tree_size=10, brake_decel=2.0), rng=0)
    brake = result.braking
    assert brake.t0 == 0.0 and brake.knots[1] == pytest.approx(math.hypot(2.0, 1.0) / 2.0)
    np.testing.assert_allclose(brake.state(0.0), start, atol=1e-12)
    np.testing.assert_allclose(brake.state(brake.t_end)[2:], [0.0, 0.0], atol=1e-12)
    assert brake.max_control() == pytest.approx(2.0)
    # Capped by a hard acceleration limit.
    capped = kp.plan(world, start, GOAL, kp.PlannerConfig(tree_size=10, max_accel=1.0), rng=0)
    assert capped.braking.max_control() == pytest.approx(1.0)


def test_no_solution_when_stopped_before_the_first_iteration(warm_planner):
    world = kp.World(_wall(), FIELD)
    result = kp.plan(world, START, GOAL, SMALL, rng=0, termination=kp.Termination.iterations(0))
    assert result.status is kp.PlanStatus.NO_SOLUTION and result.partial is None
    assert result.stats.iterations == 0 and result.stats.stopped_by == "iterations"


@pytest.mark.parametrize(
    ("start", "start_time", "obstacles"),
    [
        ([0.0, 0.0, 0.0, 0.0], 0.0, [kp.MovingCircle((0.2, 0.0), (0.0, 0.0), 0.3)]),  # inside a robot
        ([0.0, 0.0, 0.0, 0.0], 2.0, [kp.MovingCircle((-2.0, 0.0), (1.0, 0.0), 0.3)]),  # there at start_time
        ([6.5, 0.0, 0.0, 0.0], 0.0, []),  # outside the field
        ([6.0, 0.0, 0.0, 0.0], 0.0, []),  # on the line
    ],
)
def test_invalid_start(warm_planner, start, start_time, obstacles):
    world = kp.World(obstacles, FIELD)
    result = kp.plan(world, start, GOAL, SMALL, rng=0, start_time=start_time)
    assert result.status is kp.PlanStatus.INVALID_START and not result
    assert result.trajectory is None and result.tree_size == 1 and result.stats.stopped_by == "invalid"
    assert result.braking is not None


def test_start_free_at_its_own_time_is_valid(warm_planner):
    # The robot is where the obstacle was at t = 0, but plans from t = 2 s.
    world = kp.World([kp.MovingCircle((0.0, 0.0), (1.0, 0.0), 0.3)], FIELD)
    result = kp.plan(world, [0.0, 0.0, 0.0, 0.0], [0.0, 3.0, 0.0, 0.0], SMALL, rng=0, start_time=2.0)
    assert result.status is kp.PlanStatus.SOLVED
    check_solution(world, result, [0.0, 0.0, 0.0, 0.0], [0.0, 3.0, 0.0, 0.0], R, 2.0)


@pytest.mark.parametrize(
    ("goal", "obstacles", "config"),
    [
        ([7.0, 0.0, 0.0, 0.0], [], SMALL),  # outside the field
        ([5.0, 0.0, 0.0, 0.0], [kp.MovingCircle((5.1, 0.0), (0.0, 0.0), 0.3)], SMALL),  # inside a standing robot
        ([5.0, 0.0, 3.0, 0.0], [], kp.PlannerConfig(tree_size=30, max_speed=2.0)),  # faster than allowed
    ],
)
def test_invalid_goal(warm_planner, goal, obstacles, config):
    world = kp.World(obstacles, FIELD)
    result = kp.plan(world, START, goal, config, rng=0)
    assert result.status is kp.PlanStatus.INVALID_GOAL and not result
    assert result.trajectory is None and result.stats.stopped_by == "invalid"


def test_goal_covered_by_a_passing_robot_is_valid(warm_planner):
    # The robot covers the goal at t = 0 but moves on: the goal is reachable later.
    world = kp.World([kp.MovingCircle((5.0, 0.0), (0.0, 1.0), 0.3)], FIELD)
    result = kp.plan(world, START, GOAL, SMALL, rng=0)
    assert result.status is kp.PlanStatus.SOLVED
    check_solution(world, result, START, GOAL, R, 0.0)


def test_repr_and_status_truthiness():
    assert bool(kp.PlanStatus.SOLVED)
    assert not any(bool(s) for s in kp.PlanStatus if s is not kp.PlanStatus.SOLVED)
    result = kp.plan(kp.World([], FIELD), START, GOAL, SMALL, rng=0)
    assert "SOLVED" in repr(result)


# -- bad input raises ----------------------------------------------------------------------

WORLD = kp.World([], FIELD)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"world": "field"}, "world: expected a kinoplan.World"),
        ({"start": [0.0, 0.0, 0.0]}, r"start: expected shape \(\.\.\., 4\)"),
        ({"start": [[0.0, 0.0, 0.0, 0.0]]}, r"start: expected one state"),
        ({"goal": [0.0, np.nan, 0.0, 0.0]}, "goal: expected finite values"),
        ({"goal": "here"}, "goal: expected an array of numbers"),
        ({"config": {"tree_size": 10}}, "config: expected a kinoplan.PlannerConfig"),
        ({"start_time": math.inf}, "start_time: expected a finite number"),
        ({"termination": 0.5}, "termination: expected a kinoplan.Termination"),
        ({"previous": [1, 2]}, "previous: expected a PlanResult"),
        ({"rng": "seed"}, "rng: expected None, an int seed or a numpy Generator"),
    ],
)
def test_bad_input_raises(kwargs, match):
    args = {"world": WORLD, "start": START, "goal": GOAL, "config": SMALL}
    args.update(kwargs)
    with pytest.raises(kp.InvalidInputError, match=match):
        kp.plan(args.pop("world"), args.pop("start"), args.pop("goal"), args.pop("config"), **args)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"tree_size": 0}, "tree_size: expected an integer >= 1, got 0"),
        ({"tree_size": 7.5}, "tree_size: expected an integer"),
        ({"goal_bias": 1.0}, r"goal_bias: expected a probability in \[0, 1\), got 1.0"),
        ({"goal_bias": -0.1}, "goal_bias"),
        ({"r": 0.0}, "r: expected a finite number > 0"),
        ({"sample_speed": -1.0}, "sample_speed"),
        ({"sample_margin": math.nan}, "sample_margin"),
        ({"neighbor_factor": 0.0}, "neighbor_factor"),
        ({"max_speed": -2.0}, "max_speed"),
        ({"max_accel": 0.0}, "max_accel"),
        ({"brake_decel": math.inf}, "brake_decel"),
        ({"try_direct": 1}, "try_direct: expected True or False, got 1"),
        ({"reuse_previous": "yes"}, "reuse_previous"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"chunk_iterations": 0}, "chunk_iterations"),
    ],
)
def test_bad_config_raises(kwargs, match):
    with pytest.raises(kp.InvalidInputError, match=match):
        kp.PlannerConfig(**kwargs)


def test_config_is_frozen_and_keyword_only():
    cfg = kp.PlannerConfig()
    with pytest.raises(AttributeError):
        cfg.tree_size = 10
    with pytest.raises(TypeError):
        kp.PlannerConfig(75)
    assert cfg.tree_size == 75 and cfg.goal_bias == 0.1 and cfg.r == 0.5
    assert cfg.iteration_cap == 30 * 75 + 200


def test_bad_termination_raises():
    with pytest.raises(kp.InvalidInputError, match="seconds"):
        kp.Termination.time(-1.0)
    with pytest.raises(kp.InvalidInputError, match="n: expected an integer"):
        kp.Termination.iterations(1.5)
    with pytest.raises(kp.InvalidInputError, match=r"signal: expected a threading\.Event or a callable"):
        kp.Termination.cancel(3)
    assert repr(kp.Termination.cancel(threading.Event())) == "Termination(cancel)"


def test_tree_size_is_capped():
    """Issue 10: tree_size = 10**10 was accepted and ended in a MemoryError."""
    from kinoplan.planning.config import MAX_TREE_SIZE

    with pytest.raises(
        kp.InvalidInputError, match=r"tree_size: expected at most MAX_TREE_SIZE = 10_000_000 .* got 10_000_000_000"
    ):
        kp.PlannerConfig(tree_size=10**10)
    assert kp.PlannerConfig(tree_size=MAX_TREE_SIZE).tree_size == MAX_TREE_SIZE


def test_huge_tree_size_allocates_as_the_tree_grows(warm_planner):
    """Issue 10, L8: with tree_size >= 1e7 the up-front allocation (~2 GB) ate a 50 ms
    time budget. The arrays now grow with the tree: memory follows the nodes planned."""
    import tracemalloc

    world = kp.World([kp.MovingCircle((0.0, 0.0), (0.0, 0.5), 0.3)], kp.Field.msl())
    cfg = kp.PlannerConfig(tree_size=10**7, try_direct=False)
    tracemalloc.start()
    try:
        result = kp.plan(world, [-8, -5, 0, 0], [8, 5, 0, 0], cfg, rng=0, termination=kp.Termination.iterations(1500))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert result.stats.stopped_by == "iterations" and result.tree_size > 1024  # crossed a growth step
    assert peak < 30e6, f"peak {peak / 1e6:.1f} MB"
    check_tree(world, result.tree, R, 0.0)
    assert result
    check_solution(world, result, [-8, -5, 0, 0], [8, 5, 0, 0], R, 0.0)
