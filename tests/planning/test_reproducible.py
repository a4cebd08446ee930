"""Same seed, same result; the pure-Python path (KINOPLAN_DISABLE_JIT=1) agrees with Numba."""

import json
import os
import subprocess
import sys

import numpy as np

import kinoplan as kp
from kinoplan.experiments.bench_planner import scenario

# Small cases that together reach every branch of the compiled loop: goal samples,
# rewires, a goal with velocity, hard limits, and a replan seeded with a previous plan.
CASES = """
import kinoplan as kp
from kinoplan.experiments.bench_planner import scenario

def cases():
    world, start, goal = scenario(11)
    yield "bench", kp.plan(world, start, goal, kp.PlannerConfig(tree_size=25, try_direct=False, goal_bias=0.3), rng=5)
    goal_v = [8.0, 5.0, 1.0, -0.5]
    cfg = kp.PlannerConfig(tree_size=20, try_direct=False, max_speed=2.5, r=2.0)
    yield "limits", kp.plan(world, start, goal_v, cfg, rng=6)
    first = kp.plan(world, start, goal, kp.PlannerConfig(tree_size=15, try_direct=False), rng=7)
    t1 = 0.5
    state = first.trajectory.state(t1) if first else start
    yield "replan", kp.plan(world, state, goal, kp.PlannerConfig(tree_size=20), rng=8, start_time=t1, previous=first)
"""

CODE = (
    CASES
    + """
import json, sys
from kinoplan._jit import JIT_ENABLED
out = {"jit": JIT_ENABLED}
for name, res in cases():
    out[name] = {"status": res.status.value, "cost": res.cost if res else None, "states": res.tree.states.tolist(),
                 "parents": res.tree.parents.tolist(), "times": res.tree.arrival_times.tolist(),
                 "costs": res.tree.costs.tolist(), "iterations": res.stats.iterations,
                 "solves": res.stats.exact_solves, "checks": res.stats.collision_checks}
json.dump(out, sys.stdout)
"""
)


def _run(cfg_size=25, seed=5):
    world, start, goal = scenario(11)
    return kp.plan(world, start, goal, kp.PlannerConfig(tree_size=cfg_size, try_direct=False), rng=seed)


def test_same_seed_same_result(warm_planner):
    a, b = _run(), _run()
    for name in ("states", "parents", "arrival_times", "costs", "edge_coeffs"):
        np.testing.assert_array_equal(getattr(a.tree, name), getattr(b.tree, name))
    assert a.cost == b.cost and a.stats.iterations == b.stats.iterations
    c = _run(seed=6)
    assert not np.array_equal(a.tree.states, c.tree.states)


def test_generator_is_accepted(warm_planner):
    world, start, goal = scenario(11)
    cfg = kp.PlannerConfig(tree_size=25, try_direct=False)
    a = kp.plan(world, start, goal, cfg, rng=np.random.default_rng(5))
    b = kp.plan(world, start, goal, cfg, rng=5)
    np.testing.assert_array_equal(a.tree.states, b.tree.states)


def test_numpy_only_path_matches_compiled(warm_planner):
    env = dict(os.environ, KINOPLAN_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", CODE], env=env, capture_output=True, text=True, check=True, timeout=300)
    py = json.loads(out.stdout)
    assert py.pop("jit") is False
    namespace = {}
    exec(CASES, namespace)
    compiled = dict(namespace["cases"]())
    assert set(py) == set(compiled)
    for name, res in compiled.items():
        got = py[name]
        assert got["status"] == res.status.value, name
        assert got["iterations"] == res.stats.iterations, name
        assert got["solves"] == res.stats.exact_solves and got["checks"] == res.stats.collision_checks, name
        np.testing.assert_array_equal(got["parents"], res.tree.parents)
        np.testing.assert_allclose(got["states"], res.tree.states, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got["times"], res.tree.arrival_times, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(got["costs"], res.tree.costs, rtol=1e-9, atol=1e-9)
        if res:
            assert abs(got["cost"] - res.cost) <= 1e-9 * max(1.0, res.cost), name
