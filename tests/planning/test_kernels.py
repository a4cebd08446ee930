"""The planner's compiled building blocks against brute force."""

import math

import numpy as np
import pytest

from kinoplan.dynamics.double_integrator import solve_tau
from kinoplan.experiments.bench_planner import _grown_run
from kinoplan.planning import _kernels as K


def _states(rng, n, scale=5.0, speed=3.0):
    x = np.empty((n, 4))
    x[:, :2] = rng.uniform(-scale, scale, (n, 2))
    x[:, 2:] = rng.uniform(-speed, speed, (n, 2))
    discrete = rng.random(n) < 0.25
    x[discrete] = rng.integers(-1, 2, (discrete.sum(), 4))
    return x


@pytest.mark.parametrize("r", [0.1, 0.5, 2.0])
def test_lower_bound_never_exceeds_the_cost(r):
    rng = np.random.default_rng(0)
    x0, x1 = _states(rng, 20000), _states(rng, 20000)
    _, cost = solve_tau(x0, x1, r)
    sqrt_r = math.sqrt(r)
    a = 3.0 / (32.0 * sqrt_r)
    scalar = np.array([K.cost_lower_bound(p, q, sqrt_r, a) for p, q in zip(x0[:3000], x1[:3000])])
    assert np.all(scalar <= cost[:3000] * (1 + 1e-9) + 1e-12)
    # The vectorised pass gives the same bound, in both directions.
    xt = np.ascontiguousarray(x0.T)
    to, frm = np.empty(len(x0)), np.empty(len(x0))
    for q in x1[:50]:
        K.lower_bounds(xt, len(x0), q, sqrt_r, a, to, frm)
        _, c_to = solve_tau(x0, q[None], r)
        _, c_from = solve_tau(q[None], x0, r)
        assert np.all(to <= c_to * (1 + 1e-9) + 1e-12)
        assert np.all(frm <= c_from * (1 + 1e-9) + 1e-12)
    K.lower_bounds(xt, 100, x1[0], sqrt_r, a, to, frm)
    scalar_to = [K.cost_lower_bound(p, x1[0], sqrt_r, a) for p in x0[:100]]
    scalar_from = [K.cost_lower_bound(x1[0], p, sqrt_r, a) for p in x0[:100]]
    np.testing.assert_allclose(to[:100], scalar_to, rtol=1e-12)
    np.testing.assert_allclose(frm[:100], scalar_from, rtol=1e-12)


def test_lower_bound_is_exact_rest_to_rest():
    x0 = np.array([0.0, 0.0, 0.0, 0.0])
    x1 = np.array([3.0, 4.0, 0.0, 0.0])
    r = 0.5
    _, cost = solve_tau(x0, x1, r)
    lb = K.cost_lower_bound(x0, x1, math.sqrt(r), 3.0 / (32.0 * math.sqrt(r)))
    assert lb == pytest.approx(float(cost), rel=1e-12)


@pytest.mark.parametrize("backward", [True, False])
def test_nearest_is_exact_knn(backward):
    rng = np.random.default_rng(1)
    r = 0.5
    sqrt_r, a = math.sqrt(r), 3.0 / (32.0 * math.sqrt(r))
    xs = _states(rng, 400)
    tree = K.new_tree(401)
    tree.xs[:400] = xs
    tree.xt[:, :400] = xs.T
    scratch = K.new_scratch(401)
    index = K.new_index(401)
    fp = np.array([r, math.inf, math.inf, 4.0, math.inf])  # (no index: the linear search)
    guess, counters = tree.guess, tree.counters
    for _ in range(60):
        x = _states(rng, 1)[0]
        k = int(rng.integers(1, 30))
        if rng.random() < 0.3:
            guess[:] = rng.choice([1e-3, 1.0, 100.0])  # a bad guess only costs time
        first = int(rng.integers(0, 3))
        n = int(rng.integers(first + 1, 400))
        # nearest() on the double-precision bounds it is given, through the planner's
        # entry (_neighbors, which the next test compiles too), without lists collected ahead.
        K.lower_bounds(tree.xt, n, x, sqrt_r, a, scratch.lb, scratch.lb2)
        scratch.ncand[:] = -1
        count = K._neighbors(tree, scratch, index, first, n, x, backward, fp, k, 0 if backward else 1, False)
        if backward:
            tau, cost = solve_tau(xs[first:n], x[None], r)
        else:
            tau, cost = solve_tau(x[None], xs[first:n], r)
        keys, idx = scratch.keys, scratch.idx
        cost = np.where(tau >= K.MIN_EDGE_DURATION, cost, np.inf)
        want = np.sort(cost)[: min(k, n - first)]
        assert count == min(k, int(np.isfinite(cost).sum()))
        np.testing.assert_allclose(keys[:count], want[:count], rtol=1e-12)
        np.testing.assert_allclose(cost[idx[:count] - first], keys[:count], rtol=1e-12)
    assert counters[K.SOLVES] < 0.5 * 60 * 200  # the bound skipped most exact solves


def test_the_walks_solve_fewer_nodes_than_have_a_bound_below_the_kth_cost():
    """A walk's current k-th cost never falls below the final one, so on bounds alone it
    solves every node whose bound is below the final k-th cost; the cost certificate
    (cost_exceeds) leaves some of them unsolved, and the lists stay exact."""
    rng = np.random.default_rng(3)
    r = 0.5
    sqrt_r, a = math.sqrt(r), 3.0 / (32.0 * math.sqrt(r))
    n, k = 2000, 25
    xs = np.column_stack([rng.uniform(-9, 9, n), rng.uniform(-6, 6, n), rng.uniform(-2, 2, (n, 2))])
    tree, scratch, index = K.new_tree(n + 1), K.new_scratch(n + 1), K.new_index(n + 1)
    tree.xs[:n] = xs
    tree.xt[:, :n] = xs.T
    fp = np.array([r, math.inf, math.inf, 4.0, math.inf])
    solves = below = 0
    for q in range(40):
        x = np.array([rng.uniform(-9, 9), rng.uniform(-6, 6), *rng.uniform(-2, 2, 2)])
        backward = q % 2 == 0
        K.lower_bounds(tree.xt, n, x, sqrt_r, a, scratch.lb, scratch.lb2)
        scratch.ncand[:] = -1
        before = tree.counters[K.SOLVES]
        count = K._neighbors(tree, scratch, index, 0, n, x, backward, fp, k, 0 if backward else 1, False)
        solves += tree.counters[K.SOLVES] - before
        _, cost = solve_tau(xs, x[None], r) if backward else solve_tau(x[None], xs, r)
        kth = np.sort(cost)[k - 1]
        np.testing.assert_allclose(scratch.keys[:count], np.sort(cost)[:k], rtol=1e-12)
        lb = scratch.lb[:n] if backward else scratch.lb2[:n]
        below += int(np.sum(lb * K.LB_SLACK < kth))
    assert solves < 0.9 * below


def test_first_cut_is_a_margin_over_a_low_order_statistic_of_the_subsample():
    rng = np.random.default_rng(5)
    head = K.CUT_HEAD
    for dtype in (np.float64, np.float32):
        for shape in ("uniform", "ties", "falling"):
            for k, first in ((37, 0), (28, 1), (3, 0), (23, 1)):
                step = max(1, k // K.CUT_STEP_DIV)
                # Around the head's end and the rank, and well past both.
                for n in (first + 8 * step, first + head * step - 1, first + head * step + 1, 2000):
                    if shape == "uniform":
                        lb = rng.uniform(0.0, 10.0, n)
                    elif shape == "ties":
                        lb = rng.integers(1, 4, n).astype(float)
                    else:  # every sample after the head is a new smallest
                        lb = np.linspace(10.0, 0.5, n)
                    lb = lb.astype(dtype)
                    want = K.CUT_MARGIN * float(np.sort(lb[first::step])[K.CUT_RANK - 1])
                    assert K._first_cut(lb, first, n, k, 1.0) == want, (dtype, shape, k, first, n)
    # Too few nodes, or a subsample whose low bounds are 0 (states on top of the query):
    # the previous k-th cost decides.
    lb = rng.uniform(1.0, 2.0, 100)
    for k, first in ((4, 0), (37, 1)):
        step = max(1, k // K.CUT_STEP_DIV)
        n = first + (K.CUT_RANK - 1) * step  # seven samples
        assert K._first_cut(lb, first, n, k, 2.0) == K.GUESS_MARGIN * 2.0
        assert K._first_cut(lb, first, n + 1, k, 2.0) == K.CUT_MARGIN * float(np.sort(lb[first : n + 1 : step])[-1])
    assert K._first_cut(np.zeros(500), 0, 500, 37, 2.0) == K.GUESS_MARGIN * 2.0
    assert K._first_cut(np.zeros(0), 0, 0, 37, 0.0) == 0.0


def test_a_cut_in_the_bounds_precision_selects_the_same_nodes():
    rng = np.random.default_rng(9)
    for dtype in (np.float32, np.float64):
        lb = rng.uniform(0.0, 4.0, 5000).astype(dtype)
        for cut in (*rng.uniform(0.0, 4.0, 50), 0.1, 1.0 / 3.0, float(lb[7]), float(lb[8]) * (1.0 + 1e-12)):
            cut = np.float64(cut)  # (numpy compares a float32 array with a Python float in float32)
            c = dtype(K._cut_in(lb, cut))
            assert c == K._cut_in(lb, cut)  # a number of that precision
            np.testing.assert_array_equal(lb < c, lb < cut)
            # the smallest such number: one step below it is below the cut
            assert np.nextafter(c, dtype(-np.inf)) < cut <= c


@pytest.mark.parametrize("n", [200, 300, 2000])
def test_both_queries_of_an_iteration_share_one_scan_and_stay_exact(n):
    """_prepare_bounds scans once for both queries (_collect_pair), in double precision
    below SINGLE_MIN_NODES and in single precision from there when compiled (the pass
    reports which); the two queries on its lists find the exact
    neighbours (parents from every slot, children from slot 1 on), also with many equal
    states, which give bounds of 0."""
    rng = np.random.default_rng(n)
    r = 0.5
    xs = _states(rng, n)
    tree = K.new_tree(n + 1)
    tree.xs[:n] = xs
    tree.xt[:, :n] = xs.T
    scratch = K.new_scratch(n + 1)
    index = K.new_index(n + 1)
    fp = np.array([r, math.inf, math.inf, 4.0, math.inf])
    tree.guess[:] = 3.0
    k = K._k_of(fp, n)
    for trial in range(30):
        x = _states(rng, 1)[0] if trial % 5 else xs[int(rng.integers(0, n))].copy()
        single = K._prepare_bounds(tree, scratch, index, n, x, fp, k)
        assert single == (K.JIT_ENABLED and n >= K.SINGLE_MIN_NODES)
        assert np.all(scratch.ncand >= 0)  # collected ahead for both
        # The lists are every node under its query's cut, in slot order.
        bounds = (scratch.lb32, scratch.lb232) if single else (scratch.lb, scratch.lb2)
        for g, first in ((0, 0), (1, 1)):
            under = first + np.flatnonzero(bounds[g][first:n] < scratch.ccut[g])
            np.testing.assert_array_equal(scratch.cand[g, : scratch.ncand[g]], under)
        for g, (first, backward) in enumerate(((0, True), (1, False))):
            count = K._neighbors(tree, scratch, index, first, n, x, backward, fp, k, g, single)
            assert scratch.ncand[g] == -1  # taken
            if backward:
                tau, cost = solve_tau(xs[first:n], x[None], r)
            else:
                tau, cost = solve_tau(x[None], xs[first:n], r)
            cost = np.where(tau >= K.MIN_EDGE_DURATION, cost, np.inf)
            want = np.sort(cost)[:k]
            assert count == min(k, int(np.isfinite(cost).sum()))
            np.testing.assert_allclose(scratch.keys[:count], want[:count], rtol=1e-12)
            np.testing.assert_allclose(cost[scratch.idx[:count] - first], scratch.keys[:count], rtol=1e-12)


def test_subtree_walk_and_reparenting():
    # Tree: 0 -> 1 -> (2, 3), 3 -> 4; 0 -> 5.
    cap = 8
    ni = np.full((3, cap), -1, dtype=np.int64)
    for child, parent in [(1, 0), (2, 1), (3, 1), (4, 3), (5, 0)]:
        K._attach(ni, child, parent)

    def walk(top):
        out, m = [], top
        while m >= 0:
            out.append(m)
            m = K.subtree_next(ni, m, top)
        return out

    assert sorted(walk(0)) == [0, 1, 2, 3, 4, 5]
    assert sorted(walk(1)) == [1, 2, 3, 4]
    assert walk(4) == [4]
    K._detach(ni, 3)
    K._attach(ni, 3, 5)
    assert sorted(walk(1)) == [1, 2] and sorted(walk(5)) == [3, 4, 5]
    assert ni[K.PARENT, 3] == 5


@pytest.mark.parametrize("n_nodes", [1, 20, 150])
def test_goal_neighbours_are_the_exact_nearest_to_the_goal(n_nodes):
    """The goal's list is kept up as nodes arrive (in insert_state) or caught up when a
    goal sample comes (the root, and nodes added without it): it must equal brute force,
    equal states (edges shorter than MIN_EDGE_DURATION) left out."""
    rng = np.random.default_rng(n_nodes)
    r = 0.5
    cap = 200
    xs = _states(rng, n_nodes)
    goal = _states(rng, 1)[0]
    xs[n_nodes // 2] = goal  # a node at the goal: no edge to it
    tree, scratch = K.new_tree(cap), K.new_scratch(cap)
    goal_slot = cap - 1
    tree.xs[:n_nodes] = xs
    tree.xs[goal_slot] = goal
    tree.counters[K.N_NODES] = n_nodes
    tau, cost = solve_tau(xs, goal[None], r)
    cost = np.where(tau >= K.MIN_EDGE_DURATION, cost, np.inf)
    order = np.argsort(cost, kind="stable")
    # Half the nodes entered one by one, as insert_state enters them; the rest caught up.
    for i in range(n_nodes // 2):
        K._list_for_goal(tree, i, float(tau[i]), float(cost[i]))
    for k in (1, 7, K.MAX_NEIGHBORS):
        count = K.goal_neighbors(tree, scratch, goal_slot, r, k)
        want = min(k, int(np.isfinite(cost).sum()))
        assert count == want
        np.testing.assert_allclose(scratch.keys[:count], cost[order[:count]], rtol=1e-12)
        np.testing.assert_array_equal(scratch.idx[:count], order[:count])
        np.testing.assert_allclose(scratch.taus[:count], tau[order[:count]], rtol=1e-12)
    assert tree.counters[K.GOAL_LISTED] == n_nodes
    # Only the nodes not entered before were solved.
    assert tree.counters[K.SOLVES] == n_nodes - n_nodes // 2


@pytest.mark.parametrize("r", [0.05, 0.5, 2.0])
@pytest.mark.parametrize("extent, speed", [(11.0, 3.0), (60.0, 3.0), (20.0, 12.0), (400.0, 1.0)])
def test_single_precision_bounds_stay_below_the_double_precision_ones(r, extent, speed):
    """bounds_span32 minus single_margin never exceeds bounds_span (itself below c*),
    also for positions that nearly coincide (around SINGLE_MIN_DISTANCE and 0),
    positions far from the root, and fast states."""
    rng = np.random.default_rng(int(extent * speed * 100 * r))
    n = 3000
    sqrt_r, a = math.sqrt(r), 3.0 / (32.0 * math.sqrt(r))
    root = rng.uniform(-extent, extent, 2)
    xs = np.empty((n, 4))
    xs[:, :2] = root + rng.uniform(-extent, extent, (n, 2))
    xs[:, 2:] = rng.uniform(-speed, speed, (n, 2))
    xs[0, :2] = root
    tree = K.new_tree(n + 1)
    tree.xs[:n] = xs
    tree.xt[:, :n] = xs.T
    lb, lb2 = np.empty(n), np.empty(n)
    lb32, lb232 = np.empty(n, np.float32), np.empty(n, np.float32)
    worst = -np.inf
    for trial in range(40):
        x = np.concatenate([root + rng.uniform(-extent, extent, 2), rng.uniform(-speed, speed, 2)])
        # Near neighbours of the query: at the distance where the pass changes its
        # rule, just inside and outside it, and nearly on top of it.
        m = 200
        ring = rng.choice([0.0, 1e-7, 1e-3, 0.5, 0.999, 1.0, 1.001, 2.0], m) * K.SINGLE_MIN_DISTANCE
        angle = rng.uniform(0.0, 2.0 * math.pi, m)
        near = slice(1 + trial * m % (n - m - 1), 1 + trial * m % (n - m - 1) + m)
        tree.xs[near, 0] = x[0] + ring * np.cos(angle)
        tree.xs[near, 1] = x[1] + ring * np.sin(angle)
        tree.xt[:, :n] = tree.xs[:n].T
        tree.counters[K.SINGLE_N] = 0  # re-copy the moved nodes
        tree.ext[:] = 0.0
        margin = K.single_margin(tree, n, x, r)
        K.bounds_span32(tree.xt32, 0, n, x, tree.xs[0], sqrt_r, a, margin, lb32, lb232)
        K.lower_bounds(tree.xt, n, x, sqrt_r, a, lb, lb2)
        worst = max(worst, np.max(lb32 - lb * (1 + 1e-12)), np.max(lb232 - lb2 * (1 + 1e-12)))
        assert worst <= 0.0, (trial, worst, margin)
    _, c_to = solve_tau(tree.xs[:n], x[None], r)
    _, c_from = solve_tau(x[None], tree.xs[:n], r)
    assert np.all(lb32 <= c_to * (1 + 1e-9)) and np.all(lb232 <= c_from * (1 + 1e-9))
    # The margin is not vacuous where the planner uses it: on the field, below 2 % of a
    # typical k-th cost.
    if extent <= 11.0 and speed <= 3.0 and r == 0.5:
        assert margin < 0.02 * 2.5


def test_the_ordinary_build_stamps_no_phase(warm_planner):
    # The phase slots are written only by a KINOPLAN_PHASES build (bench phases); a plan
    # of the ordinary build leaves them at 0 while its other counters count.
    assert not K.PHASES
    counters = _grown_run(3, 300).kt.counters
    assert counters[K.N_NODES] == 300 and counters[K.ITER] >= 300 and counters[K.SOLVES] > 0
    assert not counters[K.P_ITERATIONS : K.N_COUNTERS].any()
