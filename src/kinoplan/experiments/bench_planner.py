"""Planner benchmark: the paper's performance analysis, re-run on this implementation.

Scenario (the paper's dynamic experiment, randomised and seeded): corner to corner across
the 18 x 12 m area of play of the 22 x 14 m MSL floor, among 8 robots (radius 0.25 m)
moving at constant velocities of up to 1.5 m/s. Three of them are placed so that they
cross the straight line at about the time the direct trajectory would be there, so the
direct edge is usually blocked and the tree has to do the work.

:func:`run` reproduces the paper's figures "computation time to grow the tree" and
"solution cost of the tree" (tree sizes 10 ... 1000, direct sampling p in
{0, 0.1, 0.25, 0.5}), its 100-run box plots of cost with and without direct sampling
(p = 0 vs p = 0.1), and measures the effect of ``try_direct`` and ``reuse_previous``,
the plan time up to 10 000 nodes, the edge check, and one iteration's two neighbour
queries by the linear bound pass and by the block index (what ``INDEX_MIN_NODES`` is
chosen from).
Times are wall clock on one core, including the Python driver; the growth sweep keeps
the fastest of two identical runs of each (deterministic) plan, the scaling rows the
fastest of :data:`SCALING_ROUNDS` rounds that plan every size in turn. The growth of the
time per node from 1000 to 10 000 nodes is also taken pair by pair, each seed's two sizes
from one round (:func:`paired_growth`). Before every scaling plan a fixed workload is
timed (:func:`~kinoplan.experiments.bench.speed_reference`), and each row gives its
plans' time over that reference: a figure that follows the planner, not the speed the
machine happened to run at.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import kinoplan as kp
from kinoplan._jit import njit
from kinoplan.experiments.bench import REFERENCE_SOLVES, machine, speed_reference
from kinoplan.planning import _kernels as K
from kinoplan.planning import rrt_star
from kinoplan.trajectory import hermite_coeffs
from kinoplan.world.collision import CONTACT_ROWS, PackedWorld, edges_first_contact

__all__ = ["GOAL", "START", "run", "scenario"]

START = np.array([-9.0, -6.0, 0.0, 0.0])
GOAL = np.array([9.0, 6.0, 0.0, 0.0])
N_OBSTACLES = 8
OBSTACLE_RADIUS = 0.25
OBSTACLE_SPEED = 1.5
N_CROSSING = 3


def scenario(seed: int, *, n_obstacles: int = N_OBSTACLES, crossing: int = N_CROSSING, start=START, goal=GOAL):
    """The benchmark world for ``seed``: ``(world, start, goal)``.

    ``crossing`` of the obstacles are placed to cross the straight line when the direct
    trajectory passes; the others start uniformly in the area of play.
    """
    rng = np.random.default_rng(seed)
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    model = kp.DoubleIntegrator(r=0.5)
    direct = model.steer(start, goal)
    obstacles: list[Any] = []
    while len(obstacles) < n_obstacles:
        speed = OBSTACLE_SPEED * math.sqrt(rng.random())
        angle = 2.0 * math.pi * rng.random()
        v = np.array([speed * math.cos(angle), speed * math.sin(angle)])
        if len(obstacles) < crossing:
            # On the straight line, near where the direct trajectory is at that time.
            t = direct.t0 + direct.duration * rng.uniform(0.2, 0.8)
            p = direct.state(t)[:2] + rng.normal(0.0, 0.3, 2) - v * t
        else:
            p = rng.uniform([-9.0, -6.0], [9.0, 6.0])
        if min(np.hypot(*(p - start[:2])), np.hypot(*(p - goal[:2]))) < 1.0:
            continue
        obstacles.append(kp.MovingCircle(tuple(p), tuple(v), OBSTACLE_RADIUS))
    return kp.World(obstacles, kp.Field.msl(), robot_radius=0.25), start, goal


def _plan(seed: int, config, **kwargs):
    world, start, goal = scenario(seed)
    return kp.plan(world, start, goal, config, rng=seed, **kwargs)


def _first_plan_seconds(cold: bool, mode: str = "1") -> float:
    """Wall time of ``import kinoplan`` plus one plan in a fresh process [s].

    ``cold`` points Numba's cache (and kinoplan's warm marker) at an empty folder;
    ``mode`` is ``KINOPLAN_JIT``: "1" compiles, "auto" plans as Python on a cold cache.
    """
    code = (
        "import time; t = time.perf_counter(); "
        "from kinoplan.experiments.bench_planner import _plan; import kinoplan as kp; "
        "_plan(0, kp.PlannerConfig(tree_size=75)); print(time.perf_counter() - t)"
    )
    env = dict(os.environ, KINOPLAN_JIT=mode, KINOPLAN_NO_BACKGROUND_WARMUP="1")
    if cold:
        cache = Path(os.environ.get("TMPDIR", "/tmp")) / f"kinoplan-cold-cache-{os.getpid()}"
        env["NUMBA_CACHE_DIR"] = str(cache)
        shutil.rmtree(cache, ignore_errors=True)
    try:
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    finally:
        if cold:
            shutil.rmtree(cache, ignore_errors=True)
    return float(out.stdout.strip().splitlines()[-1])


def _edge_check_us(repeats: int = 5) -> dict:
    """Edge-check cost [us per edge] in compiled loops: through the planner's record
    signature, and the collision kernel's positional loop (``edges_first_contact``)."""
    world, _, _ = scenario(0)
    rng = np.random.default_rng(0)
    n = 4000
    x0 = np.column_stack([rng.uniform(-9, 9, n), rng.uniform(-6, 6, n), rng.uniform(-2, 2, (n, 2))])
    x1 = np.column_stack([rng.uniform(-9, 9, n), rng.uniform(-6, 6, n), rng.uniform(-2, 2, (n, 2))])
    tau, _ = kp.DoubleIntegrator(0.5).solve(x0, x1)

    coeffs = np.ascontiguousarray(hermite_coeffs(x0, x1, tau))
    t_start = rng.uniform(0.0, 3.0, n)
    packed = PackedWorld(*(np.ascontiguousarray(a) for a in world.packed()))
    for a in packed:
        a.setflags(write=False)
    counters = np.zeros(K.N_COUNTERS, dtype=np.int64)
    check_edge = K.check_edge

    @njit(cache=False, refcounts=False)
    def loop(coeffs, t_start, durations, counters, world, buf):
        # The planner's edge check, world as a record, in a compiled loop as the planner calls it.
        free = 0
        for k in range(coeffs.shape[0]):
            if check_edge(coeffs[k], t_start[k], durations[k], counters, world, buf):
                free += 1
        return free

    buf = np.empty((CONTACT_ROWS, 10))
    loop(coeffs[:2], t_start[:2], tau[:2], counters, packed, buf)
    edges_first_contact(coeffs[:2], t_start[:2], tau[:2], *packed)
    best_rec = best_pos = math.inf
    for _ in range(repeats):  # interleaved, fastest of each: a shared machine steals time
        t = time.perf_counter()
        loop(coeffs, t_start, tau, counters, packed, buf)
        best_rec = min(best_rec, time.perf_counter() - t)
        t = time.perf_counter()
        edges_first_contact(coeffs, t_start, tau, *packed)
        best_pos = min(best_pos, time.perf_counter() - t)
    return {"records_us": 1e6 * best_rec / n, "positional_us": 1e6 * best_pos / n, "edges": n}


def _grown_run(seed: int, n: int) -> rrt_star._Run:
    """The planner's run on the benchmark scenario ``seed``, its tree grown to ``n`` nodes
    (its compiled arrays in ``kt``, ``scratch``, ``fp``; ``_draw`` samples as it does)."""
    world, start, goal = scenario(seed)
    return _grow_tree(world, start, goal, seed, n)


def _grow_tree(world, start, goal, seed: int, n: int) -> rrt_star._Run:
    """:func:`_grown_run` in a given world (p = 0.1, no direct edge, samples from ``seed``)."""
    cfg = kp.PlannerConfig(try_direct=False, tree_size=n)
    run = rrt_star._Run(world, start, goal, cfg, 0.0, time.perf_counter())
    run.grow(np.random.default_rng(seed), np.empty((0, 4)), None)
    return run


@njit(cache=False)
def _query_pairs(tree, scratch, index, xs, fp, k):
    # Both neighbour queries of an iteration (parents, then children) for each state.
    n = tree.counters[K.N_NODES]
    total = 0.0
    for q in range(xs.shape[0]):
        single = K._prepare_bounds(tree, scratch, index, n, xs[q], fp, k)
        c = K._neighbors(tree, scratch, index, 0, n, xs[q], True, fp, k, 0, single)
        total += scratch.keys[c - 1]
        c = K._neighbors(tree, scratch, index, 1, n, xs[q], False, fp, k, 1, single)
        total += scratch.keys[c - 1]
    return total


@njit(cache=False)
def _passes(tree, scratch, n, xs, sqrt_r, a_coef, margins, origin):
    # The bound pass for each state, as the planner runs it: from compiled code (a call
    # from Python costs microseconds of argument typing, more than the pass at 1000 nodes).
    for q in range(xs.shape[0]):
        if margins is None:
            K.lower_bounds(tree.xt, n, xs[q], sqrt_r, a_coef, scratch.lb, scratch.lb2)
        else:
            K.bounds_span32(tree.xt32, 0, n, xs[q], origin, sqrt_r, a_coef, margins[q], scratch.lb32, scratch.lb232)


def _queries_us(sizes, n_queries: int, repeats: int) -> list:
    """CPU time of one iteration's two neighbour queries [us], on grown benchmark trees, by
    the linear bound pass and by the block index (the same neighbours), and of the bound
    pass alone [ns per node]: what ``INDEX_MIN_NODES`` is chosen from."""
    rows = []
    rng = np.random.default_rng(7)
    for n in sizes:
        run = _grown_run(1000, n)
        tree, scratch, fp = run.kt, run.scratch, run.fp
        nodes = int(tree.counters[K.N_NODES])
        k = K._k_of(fp, nodes)
        blocks = -(-n_queries // rrt_star.SAMPLE_BLOCK)
        xs = np.concatenate([run._draw(rng)[0] for _ in range(blocks)])[:n_queries]  # as the planner samples
        row: dict[str, Any] = {"tree_size": nodes, "k": k}
        for name, index_from in (("linear", math.inf), ("index", 0.0)):
            f = fp.copy()
            f[K.FP_INDEX_FROM] = index_from
            index = K.new_index(tree.xs.shape[0])
            guess = tree.guess.copy()
            _query_pairs(tree, scratch, index, xs[:4], f, k)  # compile, build the index
            best = math.inf
            for _ in range(repeats):
                tree.guess[:] = guess
                t = time.thread_time()
                check = _query_pairs(tree, scratch, index, xs, f, k)
                best = min(best, time.thread_time() - t)
            row[f"{name}_us"] = 1e6 * best / n_queries
            row[f"{name}_check"] = check  # the same neighbours: the same sum of k-th costs
        sqrt_r = math.sqrt(fp[K.FP_R])
        a_coef = 3.0 / (32.0 * sqrt_r)
        margins = np.array([K.single_margin(tree, nodes, x, fp[K.FP_R]) for x in xs[:50]])  # O(1) each, once copied
        origin = tree.xs[0].copy()
        passes = [math.inf, math.inf]  # double, single precision
        for single in (False, True):  # compile both
            _passes(tree, scratch, nodes, xs[:1], sqrt_r, a_coef, margins if single else None, origin)
        for _ in range(repeats):
            for single in (False, True):
                t = time.thread_time()
                _passes(tree, scratch, nodes, xs[:50], sqrt_r, a_coef, margins if single else None, origin)
                passes[single] = min(passes[single], time.thread_time() - t)
        row["bound_pass_ns_per_node"] = 1e9 * passes[0] / (50 * nodes)
        row["bound_pass_single_ns_per_node"] = 1e9 * passes[1] / (50 * nodes)
        rows.append(row)
    return rows


def _mean_k(sizes, neighbor_factor: float) -> dict:
    """The mean ``k`` (neighbours per query) over the growth of a tree to each of
    ``sizes`` nodes, by the kernel's own rule (:func:`~kinoplan.planning._kernels._k_of`)."""
    fp = np.zeros(K.N_FP)
    fp[K.FP_K_FACTOR] = neighbor_factor
    ks = np.cumsum([K._k_of(fp, i) for i in range(1, max(sizes, default=0) + 1)])  # k summed over growth
    return {n: float(ks[n - 1] / n) for n in sizes}


#: Rounds of the scaling rows: every size is planned this many times per seed, the sizes
#: interleaved within a round, and the fastest kept (the same for every size, so that a
#: ratio between sizes carries no bias from the method, and a drift of the machine's speed
#: within a round reaches every size alike).
SCALING_ROUNDS = 2


def fastest_rounds(sizes, seeds, rounds: int, measure, bar, times: dict | None = None) -> dict:
    """``measure(n, seed) -> (time, result)`` for every size and seed, ``rounds`` times,
    each round measuring every size in turn seed by seed (so a drift of the machine's
    speed reaches all sizes alike); per ``(n, seed)`` the result of the fastest round.
    ``times``, if given, gets every measurement as ``times[round, seed, n] = time`` (for
    :func:`per_round`)."""
    best: dict = {}
    for r in range(rounds):
        for seed in seeds:
            for n in sizes:
                t, result = measure(n, seed)
                if times is not None:
                    times[r, seed, n] = t
                if (n, seed) not in best or t < best[n, seed][0]:
                    best[n, seed] = (t, result)
                bar.update()
    return {key: result for key, (_, result) in best.items()}


def per_round(times: dict, n: int, scale: float = 1.0) -> list:
    """The times :func:`fastest_rounds` recorded for size ``n``, each times ``scale``, as
    ``[round, seed, value]`` rows (what :func:`paired_growth` reads)."""
    return [[r, seed, scale * t] for (r, seed, m), t in times.items() if m == n]


def paired_growth(rows, small: int, large: int) -> dict | None:
    """How the time per node grows from ``small`` to ``large`` nodes, pair by pair: each
    row (``tree_size``; ``us_per_node_rounds``, its plans' times per node by round and
    seed, :func:`per_round`) gives one ratio per round and seed, from two plans made a
    fraction of a second apart, at one speed of the machine. Their median and quartiles,
    and how many; ``None`` without such pairs.

    Each size's fastest plan (the scaling rows) can come from different minutes, and on a
    processor that moves between speed levels (this project's CI machine: up to ~1.8x,
    minute to minute) their ratio then measures the machine: one run of ``bench planner``
    gave x1.61 between the fastest plans where the same planner gives x1.84-1.86 in pairs."""
    per_node = {(r, seed, row["tree_size"]): us for row in rows for r, seed, us in row["us_per_node_rounds"]}
    ratios = [
        per_node[r, seed, large] / per_node[r, seed, small]
        for (r, seed, n) in per_node
        if n == small and (r, seed, large) in per_node and per_node[r, seed, small] > 0
    ]
    if not ratios:
        return None
    q1, median, q3 = np.percentile(ratios, [25, 50, 75])
    return {"median": float(median), "q1": float(q1), "q3": float(q3), "pairs": len(ratios)}


def paired_text(paired: dict) -> str:
    """:func:`paired_growth`'s figures as printed by ``bench planner`` and ``bench phases``."""
    return (
        f"x{paired['median']:.2f} plan by plan (median of {paired['pairs']} pairs, each seed's two sizes "
        f"from one round, quartiles {paired['q1']:.2f}-{paired['q3']:.2f})"
    )


def _scaling(sizes, runs: int, bar, rounds: int = SCALING_ROUNDS) -> list:
    """Plan time per tree size (p = 0.1, no direct edge): per seed the fastest of
    ``rounds`` plans, each round planning every size in turn; the median over seeds. Also
    the exact two-point solves per node, and the mean ``k`` (neighbours per query) over
    the tree's growth, by the kernel's own rule: it grows with ``ln n``, and with it the
    work each query must do however it searches."""
    base = kp.PlannerConfig(try_direct=False)
    mean_k = _mean_k(sizes, base.neighbor_factor)
    references: dict = {}  # (n, seed) -> the speed reference [ms] before each round's plan

    def measure(n, seed):
        references.setdefault((n, seed), []).append(1e3 * speed_reference())  # just before the plan
        stats = _plan(1000 + seed, dataclasses.replace(base, tree_size=n)).stats
        return stats.compute_time_ms, (stats.compute_time_ms, stats.exact_solves / n)

    times: dict = {}
    best = fastest_rounds(sizes, range(runs), rounds, measure, bar, times)
    rows = []
    for n in sizes:
        ms, solves = zip(*(best[n, seed] for seed in range(runs)), strict=True)
        median = float(np.median(ms))
        over_reference = [t / references[n, seed][r] for (r, seed, m), t in times.items() if m == n]
        rows.append(
            {
                "tree_size": n,
                "time_ms_median": median,
                "us_per_node": 1e3 * median / n,
                "solves_per_node": float(np.mean(solves)),  # (deterministic: the same each round)
                "mean_k": mean_k[n],
                "us_per_node_rounds": per_round(times, n, 1e3 / n),  # (for paired_growth)
                # Every plan of this size over its reference just before it, the median.
                "plan_per_reference": float(np.median(over_reference)),
                "reference_ms": [ref for seed in range(runs) for ref in references[n, seed]],
            }
        )
    return rows


def reference_summary(rows) -> dict | None:
    """The machine-speed reference over :func:`_scaling`'s rows (every plan's, in ms): its
    median, fastest and slowest, and the slowest over the fastest (how far the machine's
    speed moved during them); ``None`` without rows."""
    refs = [ref for row in rows for ref in row["reference_ms"]]
    if not refs:
        return None
    return {
        "solves": REFERENCE_SOLVES,
        "ms_median": float(np.median(refs)),
        "ms_min": float(np.min(refs)),
        "ms_max": float(np.max(refs)),
        "spread": float(np.max(refs) / np.min(refs)),
    }


def scaling_growth(rows, small: int, large: int) -> dict | None:
    """The growth of the time per node from ``small`` to ``large`` nodes in :func:`_scaling`'s
    rows: between the sizes' fastest plans (``fastest``), pair by pair (``paired``,
    :func:`paired_growth`), and the mean ``k``'s; ``None`` unless both sizes were planned."""
    by_size = {row["tree_size"]: row for row in rows}
    if small not in by_size or large not in by_size:
        return None
    return {
        "from": small,
        "to": large,
        "fastest": by_size[large]["us_per_node"] / by_size[small]["us_per_node"],
        "paired": paired_growth(rows, small, large),
        "mean_k": by_size[large]["mean_k"] / by_size[small]["mean_k"],
    }


def run(out_dir, quick: bool = False, progress: bool = True, rounds: int | None = None) -> dict:
    """Run the planner benchmark, write figures (PNG) and numbers (JSON), print a table.

    Parameters
    ----------
    out_dir : path-like
        Where ``planner_time.png``, ``planner_cost.png``, ``planner_cost_box.png`` and
        ``planner.json`` go (created if needed).
    quick : bool
        A small version (few sizes and runs) for tests.
    progress : bool
        Show a tqdm progress bar.
    rounds : int, optional
        Rounds of the scaling rows (default :data:`SCALING_ROUNDS`): each plans every size
        once per seed, and each seed's fastest is kept.

    Returns
    -------
    dict
        Everything written to ``planner.json``.
    """
    # Lazy import: plotting libraries load only when a figure is drawn.
    import matplotlib

    matplotlib.use("Agg")
    # Lazy import: plotting libraries load only when a figure is drawn.
    import matplotlib.pyplot as plt
    from tqdm import tqdm

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if quick:
        sizes, biases, runs, box_sizes, box_runs, replan_runs = [10, 30, 75], [0.0, 0.1], 3, [30, 75], 5, 3
        repeats = 1
    else:
        sizes = [10, 25, 50, 75, 100, 200, 300, 500, 750, 1000]
        biases, runs = [0.0, 0.1, 0.25, 0.5], 20
        box_sizes, box_runs, replan_runs = [25, 50, 75, 100, 200], 100, 30
        repeats = 2
    base = kp.PlannerConfig(try_direct=False)  # the paper grows the tree to its size
    _plan(0, dataclasses.replace(base, tree_size=20))  # compile / load before timing,
    _plan(0, kp.PlannerConfig(tree_size=20))  # including the direct-edge entry point

    scaling_sizes, scaling_runs = ([75, 300], 1) if quick else ([75, 1000, 3000, 10000], 3)
    total = len(sizes) * len(biases) * runs * repeats + 2 * len(box_sizes) * box_runs + 6 * replan_runs
    rounds = SCALING_ROUNDS if rounds is None else rounds
    total += len(scaling_sizes) * scaling_runs * rounds
    bar = tqdm(total=total, desc="bench planner", disable=not progress, unit="plan")
    growth = {}
    for p in biases:
        rows = []
        for n in sizes:
            cfg = dataclasses.replace(base, tree_size=n, goal_bias=p)
            ms, cost, solved, stale = [], [], 0, 0
            for seed in range(runs):
                # The plan is deterministic: repeating it and keeping the fastest run
                # filters out time stolen by other processes on a shared machine.
                res = min((_plan(1000 + seed, cfg) for _ in range(repeats)), key=lambda x: x.stats.compute_time_ms)
                ms.append(res.stats.compute_time_ms)
                cost.append(res.cost)
                solved += bool(res)
                stale += _stale_nodes(res.tree)
                bar.update(repeats)
            finite = [c for c in cost if math.isfinite(c)]
            rows.append(
                {
                    "tree_size": n,
                    "time_ms_median": float(np.median(ms)),
                    "time_ms_mean": float(np.mean(ms)),
                    "us_per_node": float(1e3 * np.median(ms) / n),
                    "cost_median": float(np.median(finite)) if finite else math.inf,
                    "cost_mean": float(np.mean(finite)) if finite else math.inf,
                    "solved": solved / runs,
                    "stale_nodes": stale,
                }
            )
        growth[str(p)] = rows

    box: dict[str, dict[str, list[float]]] = {}
    for p in (0.0, 0.1):
        box[str(p)] = {}
        for n in box_sizes:
            cfg = dataclasses.replace(base, tree_size=n, goal_bias=p)
            costs = []
            for seed in range(box_runs):
                costs.append(_plan(5000 + seed, cfg).cost)
                bar.update()
            box[str(p)][str(n)] = costs

    # try_direct: the same plans with and without it, in the benchmark scenario (the
    # direct edge is crossed) and in an open variant with no robot placed on the line.
    effects: dict[str, dict[str, Any]] = {"try_direct": {}, "reuse_previous": {}}
    for crossing in (N_CROSSING, 0):
        for flag in (False, True):
            cfg = dataclasses.replace(kp.PlannerConfig(), try_direct=flag)
            ms, cost, used = [], [], 0
            for seed in range(replan_runs):
                world, start, goal = scenario(9000 + seed, crossing=crossing)
                res = kp.plan(world, start, goal, cfg, rng=seed)
                ms.append(res.stats.compute_time_ms)
                cost.append(res.cost)
                used += res.stats.direct
                bar.update()
            summary = _summary(ms, cost)
            summary["direct_used"] = used / replan_runs
            effects["try_direct"][f"crossing={crossing},{flag}"] = summary
    # reuse_previous: one first plan, then a replan 1/3 s later (the paper's 3 Hz) from
    # where the robot then is on it, with and without the previous plan as seed.
    remainders = []
    for flag in (False, True):
        cfg = kp.PlannerConfig(try_direct=False, reuse_previous=flag)
        ms, cost = [], []
        for seed in range(replan_runs):
            world, start, goal = scenario(9000 + seed)
            first = kp.plan(world, start, goal, cfg, rng=seed)
            bar.update()
            if not first:
                continue
            t1 = first.trajectory.t0 + 1.0 / 3.0
            if not flag:
                remainders.append(first.trajectory.after(t1).cost(cfg.r))
            res = kp.plan(world, first.trajectory.state(t1), goal, cfg, rng=seed + 1, start_time=t1, previous=first)
            ms.append(res.stats.compute_time_ms)
            cost.append(res.cost)
        effects["reuse_previous"][str(flag)] = _summary(ms, cost)
    effects["reuse_previous"]["remainder_cost_median"] = float(np.median(remainders)) if remainders else None
    scaling = _scaling(scaling_sizes, scaling_runs, bar, rounds)
    bar.close()
    edge_check = _edge_check_us(repeats=2 if quick else 5)
    queries = _queries_us([300] if quick else [1000, 10000, 30000], 20 if quick else 400, 2 if quick else 3)

    first_plan = {}
    if not quick:
        first_plan = {
            # compiling everything first (KINOPLAN_JIT=1) on an empty cache
            "cold_cache_s": _first_plan_seconds(cold=True),
            # the default (KINOPLAN_JIT=auto) on an empty cache: plans as Python, compiles in the background
            "cold_cache_auto_s": _first_plan_seconds(cold=True, mode="auto"),
            "warm_cache_s": _first_plan_seconds(cold=False),
        }

    data: dict[str, Any] = {
        "machine": machine(),  # the same code runs 2-4 times faster on some processors than on others
        "scenario": {
            "start": START.tolist(),
            "goal": GOAL.tolist(),
            "obstacles": N_OBSTACLES,
            "obstacle_speed_max": OBSTACLE_SPEED,
            "crossing_the_line": N_CROSSING,
        },
        "config": dataclasses.asdict(base),
        "growth": growth,
        "box": box,
        "effects": effects,
        "scaling": scaling,
        "scaling_rounds": rounds,
        "scaling_growth": scaling_growth(scaling, 1000, 10000),
        "speed_reference": reference_summary(scaling),
        "edge_check": edge_check,
        "neighbour_queries": queries,
        "first_plan": first_plan,
        "paper_cpp": {
            "time_s": {"75": 0.042, "200": 0.29, "500": 1.8, "1000": 7.3},
            "cost_median": {"75": 16.0, "1000": 15.0},
        },
    }
    (out / "planner.json").write_text(json.dumps(_clean(data), indent=2, allow_nan=False))

    cpp = data["paper_cpp"]["time_s"]
    _growth_figure(
        plt,
        growth,
        "time_ms_median",
        "computation time [ms] (median)",
        "Computation time to grow the tree",
        out / "planner_time.png",
        logy=True,
        reference=([int(n) for n in cpp], [1e3 * v for v in cpp.values()], "original C++ (p = 0.1)"),
    )
    _growth_figure(
        plt, growth, "cost_mean", "solution cost (mean)", "Solution cost of the tree", out / "planner_cost.png"
    )

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, (key, title) in zip(axes, [("0.0", "without direct sampling"), ("0.1", "direct sampling, p = 0.1")]):
        data_p = [[c for c in box[key][str(n)] if math.isfinite(c)] for n in box_sizes]
        ax.boxplot(data_p)
        ax.set_xticks(range(1, len(box_sizes) + 1), [str(n) for n in box_sizes])
        ax.set(xlabel="tree size [nodes]", title=f"Solution cost {title}")
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].set_ylabel("solution cost")
    fig.tight_layout()
    fig.savefig(out / "planner_cost_box.png", dpi=120)
    plt.close(fig)

    _print_table(growth, box, effects, first_plan)
    print(
        f"\nscaling (p = 0.1; per seed the fastest of {rounds} rounds over all sizes, the median over seeds): "
        "nodes, ms, us per node, exact solves per node, mean k while growing, plan / speed reference"
    )
    for row in scaling:
        ms, us, solves = row["time_ms_median"], row["us_per_node"], row["solves_per_node"]
        print(
            f"{row['tree_size']:>6} {ms:10.2f} {us:8.1f} {solves:8.1f} {row['mean_k']:8.1f} "
            f"{row['plan_per_reference']:9.2f}"
        )
    reference = data["speed_reference"]
    if reference is not None:
        print(
            f"speed reference ({reference['solves']} exact solves, fastest of 3, timed before every scaling plan): "
            f"median {reference['ms_median']:.3f} ms, {reference['ms_min']:.3f}-{reference['ms_max']:.3f} ms "
            f"over the plans (x{reference['spread']:.2f}); plan / reference follows the machine's slow drifts "
            "of speed, so compare it between runs"
        )
    between = data["scaling_growth"]
    if between is not None and between["paired"] is not None:
        paired, k_growth = between["paired"], between["mean_k"]
        print(
            f"time per node {between['from']} -> {between['to']} nodes: {paired_text(paired)}; "
            f"x{between['fastest']:.2f} between the sizes' fastest plans; "
            f"mean k x{k_growth:.2f}, so per node and neighbour x{paired['median'] / k_growth:.2f}"
        )
    print(
        "\nneighbour queries, one iteration's two (CPU, one core): nodes, linear us, index us, "
        "bound pass ns/node in double and in single precision"
    )
    for row in queries:
        lin, idx, bound = row["linear_us"], row["index_us"], row["bound_pass_ns_per_node"]
        print(f"{row['tree_size']:>6} {lin:10.1f} {idx:10.1f} {bound:8.2f} {row['bound_pass_single_ns_per_node']:8.2f}")
    print(
        f"edge check, compiled loop: {edge_check['records_us']:.3f} us/edge through the planner's records, "
        f"{edge_check['positional_us']:.3f} us/edge positional (collision kernel)"
    )
    return data


def _growth_figure(plt, growth, key, ylabel, title, path, *, logy=False, reference=None) -> None:
    """One curve per direct-sampling probability p against tree size (log x), saved to ``path``."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for p, rows in growth.items():
        ax.plot([r["tree_size"] for r in rows], [r[key] for r in rows], "o-", label=f"p = {p}")
    if reference is not None:
        xs, ys, label = reference
        ax.plot(xs, ys, "kx--", label=label)
    ax.set(xlabel="tree size [nodes]", ylabel=ylabel, title=title)
    ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _stale_nodes(tree) -> int:
    """Nodes whose arrival time or cost disagrees with its parent's plus its edge's (the
    paper's implementation left 8 to 19 of 1000 after rewiring)."""
    par = np.maximum(tree.parents, 0)
    dt = np.abs(tree.arrival_times - (tree.arrival_times[par] + tree.edge_durations))
    dc = np.abs(tree.costs - (tree.costs[par] + tree.edge_costs))
    bad = (dt > 1e-9 * np.maximum(1.0, np.abs(tree.arrival_times))) | (dc > 1e-9 * np.maximum(1.0, tree.costs))
    return int(np.count_nonzero(bad[1:]))


def _summary(ms, cost) -> dict:
    finite = [c for c in cost if math.isfinite(c)]
    return {
        "runs": len(ms),
        "time_ms_median": float(np.median(ms)) if ms else math.nan,
        "time_ms_mean": float(np.mean(ms)) if ms else math.nan,
        "cost_median": float(np.median(finite)) if finite else math.inf,
        "cost_mean": float(np.mean(finite)) if finite else math.inf,
        "solved": (len(finite) / len(cost)) if cost else 0.0,
    }


def _clean(value):
    """Plain JSON: numpy scalars to Python, non-finite floats to null."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _print_table(growth, box, effects, first_plan) -> None:
    print("\nkinodynamic RRT*: tree size x time and cost (median over runs)")
    biases = list(growth)
    header = f"{'nodes':>6} " + " ".join(f"{'p=' + p + ' ms':>12} {'cost':>7}" for p in biases)
    print(header)
    stale = sum(r["stale_nodes"] for rows in growth.values() for r in rows)
    for i, row in enumerate(growth[biases[0]]):
        cells = []
        for p in biases:
            r = growth[p][i]
            cells.append(f"{r['time_ms_median']:12.2f} {r['cost_median']:7.2f}")
        print(f"{row['tree_size']:>6} " + " ".join(cells))
    print(f"stale arrival times or costs in all those trees: {stale} nodes")
    print("\nbox plots: median cost, p = 0 vs p = 0.1")
    for n in box["0.0"]:
        med = [np.median([c for c in box[p][n] if math.isfinite(c)] or [math.inf]) for p in ("0.0", "0.1")]
        print(f"{n:>6} {med[0]:8.2f} {med[1]:8.2f}")
    for name, rows in effects.items():
        for flag, s in rows.items():
            if not isinstance(s, dict):
                print(f"{name} {flag}: {s:.2f}")
                continue
            extra = f", direct edge used {s['direct_used']:.2f}" if "direct_used" in s else ""
            print(
                f"{name} [{flag}]: time median {s['time_ms_median']:.3f} ms / mean {s['time_ms_mean']:.3f} ms, "
                f"cost median {s['cost_median']:.3f} / mean {s['cost_mean']:.3f}, solved {s['solved']:.2f}{extra}"
            )
    for name, value in first_plan.items():
        print(f"first plan in a fresh process ({name}): {value:.2f} s")


if __name__ == "__main__":  # pragma: no cover
    run(sys.argv[1] if len(sys.argv) > 1 else "bench-out")
