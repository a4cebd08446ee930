"""The planner's neighbour index (blocks of states with duration-interval box bounds)
against brute force, and plans through it against the linear bound pass."""

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.dynamics.double_integrator import solve_tau
from kinoplan.experiments.bench_planner import scenario
from kinoplan.planning import _kernels as K

RECORD = json.loads((Path(__file__).parent / "data" / "plans_3000_linear.json").read_text())


def _states(rng, n, scale=6.0, speed=3.0):
    x = np.empty((n, 4))
    x[:, :2] = rng.uniform(-scale, scale, (n, 2))
    x[:, 2:] = rng.uniform(-speed, speed, (n, 2))
    discrete = rng.random(n) < 0.1
    x[discrete] = rng.integers(-1, 2, (discrete.sum(), 4))  # ties, zeros, repeated states
    return x


def _tree_with(xs):
    n = len(xs)
    tree = K.new_tree(n + 1)
    tree.xs[:n] = xs
    tree.xt[:, :n] = xs.T
    return tree


@pytest.mark.parametrize("r", [0.1, 0.5, 2.0])
def test_block_bounds_never_exceed_the_cost_of_a_state_in_the_block(r):
    rng = np.random.default_rng(3)
    xs = _states(rng, 3000)
    tree = _tree_with(xs)
    index = K.new_index(len(xs) + 1)
    nb = K.index_build(index, tree.xt, len(xs), K.VEL_SPLIT_WEIGHT * math.sqrt(r))
    blo = index.blo
    assert nb > 100 and blo[nb] == len(xs)
    assert np.all(np.diff(blo[: nb + 1]) <= K.INDEX_BLOCK) and np.all(np.diff(blo[: nb + 1]) > 0)
    assert sorted(index.perm[: len(xs)]) == list(range(len(xs)))
    np.testing.assert_array_equal(index.pxt[:, : len(xs)], xs[index.perm[: len(xs)]].T)
    for x in _states(rng, 25):
        K.block_bounds(index, x, r)
        _, to_x = solve_tau(xs, x[None], r)
        _, from_x = solve_tau(x[None], xs, r)
        for b in range(nb):
            members = index.perm[blo[b] : blo[b + 1]]
            assert np.all(xs[members].min(0) >= index.bbox[:4, b])
            assert np.all(xs[members].max(0) <= index.bbox[4:, b])
            best_to, best_from = to_x[members].min(), from_x[members].min()
            assert index.bkey[b] <= best_to * (1 + 1e-9) + 1e-12
            assert index.bkey2[b] <= best_from * (1 + 1e-9) + 1e-12
            for backward, best in ((True, best_to), (False, best_from)):
                limit = rng.choice([math.inf, 0.5 * best, 2.0 * best])
                v = K.box_bound(index.bbox, index.tau, b, x, backward, r, limit)
                assert v <= best * (1 + 1e-9) + 1e-12  # a bound whatever the limit


@pytest.mark.parametrize("backward", [True, False])
def test_nearest_indexed_is_exact_knn(backward):
    """Same k nearest as brute force (and as the linear search), with pending nodes, the
    root excluded or not, and guesses of the k-th cost far too low or too high."""
    rng = np.random.default_rng(4)
    r = 0.5
    sqrt_r, a = math.sqrt(r), 3.0 / (32.0 * math.sqrt(r))
    xs = _states(rng, 3000)
    tree = _tree_with(xs)
    scratch = K.new_scratch(len(xs) + 1)
    index = K.new_index(len(xs) + 1)
    for trial in range(40):
        n = int(rng.integers(1000, len(xs) + 1))
        n_indexed = n - int(rng.integers(0, 300))
        if trial % 8 == 0 or index.meta[0] > n:
            K.index_build(index, tree.xt, n_indexed, K.VEL_SPLIT_WEIGHT * sqrt_r)
        x = _states(rng, 1)[0]
        k = int(rng.integers(1, K.MAX_NEIGHBORS + 1))
        first = int(rng.integers(0, 2))
        tree.guess[:] = rng.choice([0.0, 1e-3, 1.0, 4.0, 100.0])  # a bad guess only costs time
        K.block_bounds(index, x, r)
        K.bounds_span(tree.xt, index.meta[0], n, x, sqrt_r, a, scratch.lb, scratch.lb2)
        lb = scratch.lb if backward else scratch.lb2
        count = K.nearest_indexed(tree, scratch, index, first, n, x, backward, r, k, 0, lb)
        if backward:
            tau, cost = solve_tau(xs[first:n], x[None], r)
        else:
            tau, cost = solve_tau(x[None], xs[first:n], r)
        cost = np.where(tau >= K.MIN_EDGE_DURATION, cost, np.inf)
        want = np.sort(cost)[: min(k, n - first)]
        assert count == min(k, int(np.isfinite(cost).sum()))
        np.testing.assert_allclose(scratch.keys[:count], want[:count], rtol=1e-12)
        np.testing.assert_allclose(cost[scratch.idx[:count] - first], scratch.keys[:count], rtol=1e-12)
        assert len(set(scratch.idx[:count].tolist())) == count


@pytest.mark.parametrize("index_from", [512, None])
@pytest.mark.parametrize("seed", sorted(RECORD))
def test_indexed_plans_match_the_linear_pass(warm_planner, monkeypatch, seed, index_from):
    """3000-node plans are the plans of the linear bound pass, recorded before the index
    existed (main at 06780a4): same tree, node for node. With ``index_from`` the index
    answers every query past that many nodes; with None the default applies (the
    linear pass at this size)."""
    if index_from is not None:
        monkeypatch.setattr(K, "INDEX_MIN_NODES", index_from)  # read by the driver per plan
    want = RECORD[seed]
    world, start, goal = scenario(2000 + int(seed))
    res = kp.plan(world, start, goal, kp.PlannerConfig(tree_size=3000, try_direct=False), rng=int(seed))
    assert res.status.value == want["status"]
    assert res.tree_size == want["tree_size"]
    assert res.cost == pytest.approx(want["cost"], rel=1e-12)
    parents = res.tree.parents.astype(np.int64)
    chain = [res.tree.goal_index]
    while parents[chain[-1]] >= 0:
        chain.append(int(parents[chain[-1]]))
    assert chain == want["goal_path"]
    assert hashlib.sha256(parents.tobytes()).hexdigest() == want["parents_sha256"]
