"""Termination by iterations and nodes (exact), by time, by cancel, at the first solution,
and their combinations with ``|`` and ``&``."""

import threading

import numpy as np
import pytest

import kinoplan as kp
from conftest import R, check_solution, check_tree
from kinoplan.experiments.bench_planner import scenario
from kinoplan.planning.termination import Progress
from kinoplan.status import StopReason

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
    assert term.next_poll(Progress(iterations=7)) == 50
    result = kp.plan(world, start, goal, BIG, rng=4, termination=term)
    assert result.stats.stopped_by is StopReason.ITERATIONS and result.stats.iterations == 50
    assert kp.Termination.never().reason(Progress(elapsed_s=1e9, iterations=10**9, solved=True)) is None
    # The tree size still ends the run when it comes first.
    small = kp.plan(world, start, goal, kp.PlannerConfig(tree_size=20, try_direct=False), rng=4, termination=term)
    assert small.stats.stopped_by == "tree_size" and small.tree_size == 20


def test_nodes_are_exact(warm_planner):
    world, start, goal = _world()
    cfg = kp.PlannerConfig(tree_size=500, try_direct=False, chunk_iterations=16)
    result = kp.plan(world, start, goal, cfg, rng=5, termination=kp.Termination.nodes(37))
    assert result.stats.stopped_by == "nodes" and result.tree_size == 37
    check_tree(world, result.tree, R, 0.0)


def test_first_solution_stops_early(warm_planner):
    world, start, goal = _world()
    cfg = kp.PlannerConfig(tree_size=3000, try_direct=False, chunk_iterations=8)
    full = kp.plan(world, start, goal, cfg, rng=6)
    first = kp.plan(world, start, goal, cfg, rng=6, termination=kp.Termination.solution())
    assert full and first and first.stats.stopped_by is StopReason.SOLUTION
    # It stops within one chunk of the first solution, long before the tree is full.
    assert first.stats.first_solution_iteration >= 0
    assert first.stats.iterations <= first.stats.first_solution_iteration + 8 < full.stats.iterations
    check_solution(world, first, start, goal, R, 0.0)


def test_all_of_waits_for_every_member(warm_planner):
    world, start, goal = _world()
    cfg = kp.PlannerConfig(tree_size=3000, try_direct=False, chunk_iterations=8)
    first = kp.plan(world, start, goal, cfg, rng=6, termination=kp.Termination.solution())
    late = first.stats.iterations + 100
    both = kp.Termination.solution() & kp.Termination.iterations(late)
    result = kp.plan(world, start, goal, cfg, rng=6, termination=both)
    assert result.stats.stopped_by is StopReason.ITERATIONS and result.stats.iterations == late
    assert result and result.cost <= first.cost + 1e-9  # the tree went on improving it


def test_predicates_compose():
    t, n = kp.Termination.time(1.0), kp.Termination.iterations(10)
    done = Progress(elapsed_s=2.0, iterations=10, nodes=5, solved=True)
    assert (t | n).reason(Progress(elapsed_s=0.5, iterations=10)) is StopReason.ITERATIONS
    assert (t & n).reason(Progress(elapsed_s=0.5, iterations=10)) is None
    assert (t & n).reason(done) is StopReason.ITERATIONS  # "t, and then n": the last member's
    assert (n & t).reason(done) is StopReason.TIME
    never = kp.Termination.never()
    assert (t | never).reason(done) is StopReason.TIME and (t & never).reason(done) is None
    assert repr(t | n | kp.Termination.solution()) == "Termination(time(1 s) | iterations(10) | solution)"
    assert repr((t | n) & kp.Termination.nodes(3)) == "Termination((time(1 s) | iterations(10)) & nodes(3))"
    # Exact counts: the next poll lands on the count, and a node count cannot come sooner
    # than one node per iteration.
    nodes = kp.Termination.nodes(20)
    assert nodes.next_poll(Progress(iterations=4, nodes=5)) == 19
    assert nodes.next_poll(Progress(iterations=30, nodes=20)) is None
    assert (nodes | n).next_poll(Progress(iterations=4, nodes=5)) == 10
    # check() is reason() and next_poll() in one pass, for every kind of condition.
    fired = kp.Termination.cancel(lambda: True)
    for term in (t, n, nodes, fired, t | n, t & n, nodes | n | t, (t | nodes) & n, never, n | fired):
        for progress in (Progress(iterations=4, nodes=5), done, Progress(elapsed_s=3.0, iterations=2)):
            why = term.reason(progress)
            assert term.check(progress) == (why, None if why is not None else term.next_poll(progress))


def test_bad_arguments_are_named():
    with pytest.raises(kp.InvalidInputError, match=r"signal: expected a threading\.Event or a callable, got"):
        kp.Termination.cancel(3)
    with pytest.raises(kp.InvalidInputError, match=r"^n: "):
        kp.Termination.nodes(0)
    with pytest.raises(kp.InvalidInputError, match=r"^seconds: "):
        kp.Termination.time(-1.0)


class _AfterNodes(kp.Termination):
    """A condition of one's own: stop once the tree has a tenth of the iterations in nodes."""

    def reason(self, progress):
        return StopReason.NODES if progress.iterations >= 40 and progress.nodes * 10 >= progress.iterations else None


def test_a_subclass_is_a_condition(warm_planner):
    world, start, goal = _world()
    cfg = kp.PlannerConfig(tree_size=500, try_direct=False, chunk_iterations=8)
    term = _AfterNodes() | kp.Termination.iterations(400)
    result = kp.plan(world, start, goal, cfg, rng=7, termination=term)
    assert result.stats.stopped_by is StopReason.NODES and 40 <= result.stats.iterations < 400
    assert repr(term) == "Termination(_AfterNodes | iterations(400))"


def test_without_a_condition_the_loop_runs_unchunked_to_the_same_tree(warm_planner, monkeypatch):
    # No caller's condition: the compiled loop returns only for more samples (blocks of
    # 256); a condition that never holds polls every 8 iterations. Same tree either way.
    from kinoplan.planning import rrt_star

    calls = []
    grow = rrt_star.K.grow

    def counted(*args):
        calls.append(args[-1])
        return grow(*args)

    monkeypatch.setattr(rrt_star.K, "grow", counted)
    world, start, goal = _world()
    cfg = kp.PlannerConfig(tree_size=400, try_direct=False, chunk_iterations=8)
    free = kp.plan(world, start, goal, cfg, rng=3)
    n_free = len(calls)
    polled = kp.plan(world, start, goal, cfg, rng=3, termination=kp.Termination.time(1e6))
    n_polled = len(calls) - n_free
    iterations = free.stats.iterations
    assert iterations == polled.stats.iterations > 400
    assert n_free <= iterations // 256 + 2 < iterations // 8 <= n_polled
    np.testing.assert_array_equal(free.tree.states, polled.tree.states)
    np.testing.assert_array_equal(free.tree.parents, polled.tree.parents)
    assert free.cost == polled.cost
