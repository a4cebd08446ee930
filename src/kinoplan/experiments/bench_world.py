"""Benchmark of the exact first-contact check (``kinoplan.world``).

Measures microseconds per edge against 10 moving obstacles on the MSL field:

(a) one public call per edge, ``World.first_contact(traj)`` (default method, and numpy);
(b) the batched numpy path, ``World.first_contact_edges(..., method="numpy")``;
(c) the Numba scalar kernel ``edge_first_contact`` after warm-up, called from Python per
    edge and, as the planner does, from compiled code (``edges_first_contact``).

Goals: (a) <= 100 us, (b) <= 20 us per edge. The paper's C++ check (ten chords per edge
against obstacle snapshots, approximate) took 5-9 us per edge.

Run: ``python -m kinoplan.experiments.bench_world [OUT_DIR]``.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import kinoplan as kp
from kinoplan._jit import JIT_ENABLED
from kinoplan.trajectory import hermite_coeffs
from kinoplan.world.collision import edge_first_contact, edges_first_contact

__all__ = ["run"]

GOALS_US = {"public_call": 100.0, "batched_numpy": 20.0}


def _scenario(rng: np.random.Generator, n_edges: int, n_obstacles: int = 10):
    """Planner-like edges (states in the MSL floor, |v| <= 3 m/s, 0.3-3 s) among robots."""
    obstacles = [
        kp.MovingCircle(rng.uniform((-9.0, -6.0), (9.0, 6.0)), rng.uniform(-2.0, 2.0, 2), 0.25)
        for _ in range(n_obstacles)
    ]
    world = kp.World(obstacles, kp.Field.msl(), robot_radius=0.25)

    def states(n):
        return np.concatenate([rng.uniform((-9.0, -6.0), (9.0, 6.0), (n, 2)), rng.uniform(-2.0, 2.0, (n, 2))], axis=1)

    durations = rng.uniform(0.3, 3.0, n_edges)
    coeffs = hermite_coeffs(states(n_edges), states(n_edges), durations)
    t_start = rng.uniform(0.0, 2.0, n_edges)
    return world, np.ascontiguousarray(coeffs), t_start, durations


def _best_of(fn, repeats: int) -> float:
    """Median wall time of ``repeats`` runs of ``fn`` [s]."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def run(out_dir=None, *, n_edges: int = 2000, repeats: int = 5, seed: int = 0) -> dict:
    """Measure, print and return the figures (and write ``bench_world.json`` to ``out_dir``)."""
    rng = np.random.default_rng(seed)
    world, coeffs, t_start, durations = _scenario(rng, n_edges)
    packed = world.packed()
    trajs = [
        kp.Trajectory._trusted(np.array([t_start[k], t_start[k] + durations[k]]), coeffs[k : k + 1])
        for k in range(n_edges)
    ]
    few = trajs[: max(1, n_edges // 10)]

    # Warm-up: compile (or load from cache) and touch every path once.
    world.first_contact(trajs[0])
    edges_first_contact(coeffs[:2], t_start[:2], durations[:2], *packed)
    world.first_contact_edges(coeffs[:2], t_start[:2], durations[:2], method="numpy")

    contacts = world.first_contact_edges(coeffs, t_start, durations)
    us = 1e6
    results = {
        "jit_enabled": JIT_ENABLED,
        "n_edges": n_edges,
        "n_obstacles": world.n_obstacles,
        "contact_fraction": float(np.isfinite(contacts).mean()),
        "public_call_us": _best_of(lambda: [world.first_contact(tr) for tr in trajs], repeats) / n_edges * us,
        "public_call_numpy_us": _best_of(lambda: [world.first_contact(tr, method="numpy") for tr in few], repeats)
        / len(few)
        * us,
        "batched_numpy_us": _best_of(
            lambda: world.first_contact_edges(coeffs, t_start, durations, method="numpy"), repeats
        )
        / n_edges
        * us,
        "jit_kernel_python_call_us": _best_of(
            lambda: [edge_first_contact(coeffs[k], t_start[k], durations[k], *packed) for k in range(n_edges)],
            repeats,
        )
        / n_edges
        * us,
        "jit_kernel_compiled_loop_us": _best_of(
            lambda: edges_first_contact(coeffs, t_start, durations, *packed), repeats
        )
        / n_edges
        * us,
    }
    results["goals_us"] = dict(GOALS_US)
    results["goals_met"] = {
        "public_call": results["public_call_us"] <= GOALS_US["public_call"],
        "batched_numpy": results["batched_numpy_us"] <= GOALS_US["batched_numpy"],
    }

    print(f"kinoplan.world first-contact benchmark: {n_edges} edges, {world.n_obstacles} moving obstacles, MSL field")
    print(f"  Numba enabled: {JIT_ENABLED}; edges with a contact: {results['contact_fraction']:.0%}")
    rows = [
        ("(a) public World.first_contact(traj), default", results["public_call_us"], "<= 100"),
        ("    public World.first_contact(traj), numpy", results["public_call_numpy_us"], ""),
        ("(b) batched numpy first_contact_edges", results["batched_numpy_us"], "<= 20"),
        ("(c) jit edge_first_contact, Python call", results["jit_kernel_python_call_us"], ""),
        ("    jit kernel in a compiled loop", results["jit_kernel_compiled_loop_us"], "(C++ chords: 5-9)"),
    ]
    for label, value, goal in rows:
        print(f"  {label:<48s} {value:9.2f} us/edge  {goal}")
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "bench_world.json").write_text(json.dumps(results, indent=2))
    return results


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else None)
