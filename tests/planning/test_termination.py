"""Termination by iterations (exact), by time, by cancel, and their combination with ``|``."""

import threading
import time

import numpy as np

import kinoplan as kp
from conftest import R, check_solution, check_tree
from kinoplan.experiments.bench_planner import scenario

BIG = kp.PlannerConfig(tree_size=20_000, try_direct=False, max_iterations=10**9)


def _world():
    return scenario(7)


def test_iterations_are_exact_and_reproducible(warm_planner):
    world, start, goal = _world()
    cfg = kp.PlannerConfig(tree_size=500, try_direct=False, chunk_iterations=7)
    a = kp.plan(world, start, goal, cfg, rng=1, termination=kp.Termination.iterations(123))
    assert a.stats.iterations == 123 and a.stats.stopped_by == "iterations"
    # The chunking does not change the result: only the iteration count matters.
    b = kp.plan(
        world,
        start,
        goal,
        kp.PlannerConfig(tree_size=500, try_direct=False),
        rng=1,
        termination=kp.Termination.iterations(123),
    )
    np.testing.assert_array_equal(a.tree.states, b.tree.states)
    np.testing.assert_array_equal(a.tree.arrival_times, b.tree.arrival_times)
    check_tree(world, a.tree, R, 0.0)


def test_max_iterations_in_the_config(warm_planner):
    world, start, goal = _world()
    cfg = kp.PlannerConfig(tree_size=500, try_direct=False, max_iterations=40)
    result = kp.plan(world, start, goal, cfg, rng=1)
    assert result.stats.iterations == 40 and result.stats.stopped_by == "max_iterations"


def test_time_budget_is_anytime(warm_planner):
    world, start, goal = _world()
    result = kp.plan(world, start, goal, BIG, rng=2, termination=kp.Termination.time(0.3))
    assert result.stats.stopped_by == "time"
    assert result.tree_size > 1  # it did grow, and returns what it has
    check_tree(world, result.tree, R, 0.0, recheck_edges=False)
    if result:
        check_solution(world, result, start, goal, R, 0.0)
    zero = kp.plan(world, start, goal, BIG, rng=2, termination=kp.Termination.time(0.0))
    assert zero.stats.iterations == 0 and zero.stats.stopped_by == "time"


def test_cancel_by_event_from_another_thread(warm_planner):
    world, start, goal = _world()
    stop = threading.Event()
    timer = threading.Timer(0.05, stop.set)
    timer.start()
    try:
        result = kp.plan(world, start, goal, BIG, rng=3, termination=kp.Termination.cancel(stop))
    finally:
        timer.cancel()
    assert result.stats.stopped_by == "cancel" and stop.is_set()
    assert result.tree_size > 1


def test_cancel_by_callable(warm_planner):
    world, start, goal = _world()
    calls = []

    def cancelled():
        calls.append(1)
        return len(calls) > 3

    cfg = kp.PlannerConfig(tree_size=5000, try_direct=False, chunk_iterations=10)
    result = kp.plan(world, start, goal, cfg, rng=3, termination=kp.Termination.cancel(cancelled))
    assert result.stats.stopped_by == "cancel"
    assert result.stats.iterations == 30  # three chunks of ten ran before the fourth poll


def test_combined_with_or(warm_planner):
    world, start, goal = _world()
    never = threading.Event()
    term = kp.Termination.time(60.0) | kp.Termination.iterations(50) | kp.Termination.cancel(never)
    assert term.max_iterations == 50
    t0 = time.perf_counter()
    result = kp.plan(world, start, goal, BIG, rng=4, termination=term)
    assert time.perf_counter() - t0 < 60.0
    assert result.stats.stopped_by == "iterations" and result.stats.iterations == 50
    assert kp.Termination.never().reason(elapsed_s=1e9, iterations=10**9) is None
    # The tree size still ends the run when it comes first.
    small = kp.plan(world, start, goal, kp.PlannerConfig(tree_size=20, try_direct=False), rng=4, termination=term)
    assert small.stats.stopped_by == "tree_size" and small.tree_size == 20
