"""The planner's driver (``rrt_star._Run``) around the compiled loop: its samples, its
goal check, the result's tree and the shared index, each against a plain numpy oracle."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.experiments.bench_planner import scenario
from kinoplan.planning import _kernels as K
from kinoplan.planning import rrt_star


def _run(config: kp.PlannerConfig, seed: int = 3) -> rrt_star._Run:
    world, start, goal = scenario(seed)
    return rrt_star._Run(world, start, goal, config, 0.0, time.perf_counter())


@pytest.mark.parametrize(
    "config",
    [
        kp.PlannerConfig(),
        kp.PlannerConfig(goal_bias=0.4, sample_speed=0.7, max_speed=2.0),
        kp.PlannerConfig(sample_margin=1.5, max_speed=0.5),
    ],
)
def test_samples_are_the_numpy_formula_bit_for_bit(config):
    run = _run(config)
    samples, is_goal = run._draw(np.random.default_rng(11))
    # The formula the driver used before it was compiled, on the same random numbers.
    u = np.random.default_rng(11).random((rrt_star.SAMPLE_BLOCK, 5))
    x_lo, x_hi, y_lo, y_hi = run.region
    speed = min(config.sample_speed, config.max_speed) * np.sqrt(u[:, 3])
    angle = 2.0 * math.pi * u[:, 4]
    want = np.stack(
        [x_lo + (x_hi - x_lo) * u[:, 1], y_lo + (y_hi - y_lo) * u[:, 2], speed * np.cos(angle), speed * np.sin(angle)],
        axis=1,
    )
    assert samples.tobytes() == want.tobytes()
    np.testing.assert_array_equal(is_goal, u[:, 0] < config.goal_bias)
    assert 0 < is_goal.sum() < len(is_goal)


def _inside_static_oracle(w, gx, gy, t) -> bool:
    static = (
        np.all(w.piece_coeffs[:, :, 1:] == 0.0, axis=(1, 2))
        & (w.piece_growth >= 0.0)
        & (w.piece_lo <= t)
        & (w.piece_hi == math.inf)
    )
    gap = np.hypot(w.piece_coeffs[:, 0, 0] - gx, w.piece_coeffs[:, 1, 0] - gy) - (
        w.piece_radius + w.piece_growth * (t - w.piece_origin)
    )
    return bool(np.any(static & (gap <= 0.0)))


def test_the_goal_check_finds_the_obstacles_that_stay_put():
    rng = np.random.default_rng(4)
    field = kp.Field()
    inside = outside = 0
    for _ in range(60):
        obstacles = []
        for _ in range(rng.integers(1, 6)):
            p = rng.uniform(-4.0, 4.0, 2)
            v = (0.0, 0.0) if rng.random() < 0.6 else tuple(rng.uniform(-1.0, 1.0, 2))
            obstacles.append(kp.MovingCircle(tuple(p), v, float(rng.uniform(0.2, 1.5))))
        world = kp.World(obstacles, field)
        packed = rrt_star.PackedWorld(*(rrt_star._readonly(a) for a in world.packed()))
        for _ in range(20):
            gx, gy = rng.uniform(-5.0, 5.0, 2)
            t = float(rng.choice([0.0, 2.5]))
            got = K.inside_static(packed, float(gx), float(gy), t)
            assert got == _inside_static_oracle(packed, gx, gy, t)
            inside += got
            outside += not got
    assert inside > 50 and outside > 50  # both outcomes were exercised


def test_a_goal_inside_a_standing_obstacle_is_refused_and_beside_a_moving_one_is_not():
    field = kp.Field()
    standing = kp.World([kp.MovingCircle((2.0, 0.0), (0.0, 0.0), 0.5)], field)
    moving = kp.World([kp.MovingCircle((2.0, 0.0), (0.5, 0.0), 0.5)], field)
    start, goal = [-3.0, 0.0, 0.0, 0.0], [2.1, 0.0, 0.0, 0.0]
    cfg = kp.PlannerConfig(tree_size=30)
    assert kp.plan(standing, start, goal, cfg, rng=1).status is kp.PlanStatus.INVALID_GOAL
    assert kp.plan(moving, start, goal, cfg, rng=1).status is not kp.PlanStatus.INVALID_GOAL


@pytest.mark.parametrize("tree_size", [75, 300])
def test_the_result_tree_holds_the_kernel_slots_in_order_goal_last(tree_size):
    run = _run(kp.PlannerConfig(tree_size=tree_size, try_direct=False))
    run.grow(np.random.default_rng(2), np.empty((0, 4)), None)
    assert run.goal_reached
    tree = run.tree()
    n = int(run.counters[K.N_NODES])
    slots = np.r_[np.arange(n), run.goal_slot]
    assert tree.goal_index == n and tree.n_nodes == n
    np.testing.assert_array_equal(tree.states, run.xs[slots])
    np.testing.assert_array_equal(tree.parents, run.ni[K.PARENT, slots])
    np.testing.assert_array_equal(tree.arrival_times, run.nf[K.T, slots])
    np.testing.assert_array_equal(tree.costs, run.nf[K.C, slots])
    np.testing.assert_array_equal(tree.edge_coeffs, run.ec[slots])
    assert tree.edge_durations[0] == 0.0 and tree.edge_costs[0] == 0.0  # the root has no edge
    np.testing.assert_array_equal(tree.edge_durations[1:], run.nf[K.TAU, slots[1:]])
    np.testing.assert_array_equal(tree.edge_costs[1:], run.nf[K.EC, slots[1:]])
    # The result owns its arrays: growing the run on does not reach them.
    before = tree.costs.copy()
    run.nf[K.C, : n + 1] = -1.0
    np.testing.assert_array_equal(tree.costs, before)


def test_only_a_tree_that_can_pass_the_index_threshold_allocates_an_index(monkeypatch):
    small = _run(kp.PlannerConfig(tree_size=75))
    assert small.index is rrt_star._UNUSED_INDEX
    monkeypatch.setattr(K, "INDEX_MIN_NODES", 64)  # read by the driver per run
    large = _run(kp.PlannerConfig(tree_size=75))
    assert large.index is not rrt_star._UNUSED_INDEX
    assert large.index.perm.shape[0] == large.xs.shape[0]
    large.grow(np.random.default_rng(2), np.empty((0, 4)), None)
    assert large.index.meta[0] > 0  # built and used past 64 nodes
    # A small tree's plan leaves the shared index as it was: nothing reads or writes it.
    monkeypatch.setattr(K, "INDEX_MIN_NODES", 131072)
    before = [a.copy() for a in rrt_star._UNUSED_INDEX]
    small.grow(np.random.default_rng(2), np.empty((0, 4)), None)
    assert all(np.array_equal(a, b, equal_nan=True) for a, b in zip(before, rrt_star._UNUSED_INDEX, strict=True))
