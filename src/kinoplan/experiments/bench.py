"""``kinoplan bench [suite]``: benchmark suites that print numbers (never pass/fail on time)."""

from __future__ import annotations

import functools
import json
import math
import os
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np

from .._jit import njit
from ..dynamics.double_integrator import DoubleIntegrator, solve_scalars
from ..online.orca import orca_available

__all__ = ["bench_steering", "describe_machine", "machine", "run", "speed_reference"]

#: Vector instruction sets worth naming beside a timing: the bound pass and the edge
#: check run as wide as these allow, so the same code can be 2-4 times faster on one
#: processor than on another of similar clock.
_SIMD_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "asimd", "sve")


def machine(cpuinfo: str | None = None) -> dict:
    """What the timings of a benchmark were taken on: processor model, logical cores,
    vector instruction sets, and the versions of Python, numpy and Numba.

    ``cpuinfo`` is the text of ``/proc/cpuinfo`` (read where it exists; elsewhere the
    processor is what :mod:`platform` reports and no instruction sets are listed)."""
    # Lazy import: a bench of the plain-Python path (KINOPLAN_JIT=0) never loads Numba otherwise.
    import numba

    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            cpuinfo = ""
    fields: dict[str, str] = {}
    for line in cpuinfo.splitlines():
        key, sep, value = line.partition(":")
        key = key.strip().lower()
        if sep and key not in fields:
            fields[key] = value.strip()
    flags = set((fields.get("flags") or fields.get("features") or "").split())
    try:
        mhz: float | None = float(fields["cpu mhz"])
    except (KeyError, ValueError):
        mhz = None
    return {
        "cpu": fields.get("model name") or platform.processor() or platform.machine(),
        "cpu_family": fields.get("cpu family"),
        "cpu_mhz": mhz,
        "arch": platform.machine(),
        "logical_cores": os.cpu_count(),
        "simd": [f for f in _SIMD_FLAGS if f in flags],
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
    }


#: Exact two-point solves in one run of :func:`speed_reference`.
REFERENCE_SOLVES = 2048
#: The control weight of the reference's solves (the planner's default).
REFERENCE_R = 0.5


@functools.cache
def reference_pairs() -> np.ndarray:
    """The reference's fixed state pairs ``(x0, x1)`` as rows of 8: positions over the
    18 x 12 m area of play, velocities up to 3 m/s in any direction (what the planner
    samples), from a fixed seed."""
    rng = np.random.default_rng(20261225)
    pos = rng.uniform([-9.0, -6.0], [9.0, 6.0], size=(2, REFERENCE_SOLVES, 2))
    speed = 3.0 * np.sqrt(rng.uniform(size=(2, REFERENCE_SOLVES)))
    heading = rng.uniform(0.0, 2.0 * math.pi, size=(2, REFERENCE_SOLVES))
    vel = np.stack([speed * np.cos(heading), speed * np.sin(heading)], axis=-1)
    pairs = np.concatenate([pos[0], vel[0], pos[1], vel[1]], axis=1)
    pairs.setflags(write=False)
    return pairs


@njit(refcounts=False)
def reference_costs_into(pairs, r, out):
    """The optimal cost of each pair of :func:`reference_pairs` into ``out``, one compiled
    solve after another (:func:`~kinoplan.dynamics.double_integrator.solve_scalars`)."""
    for i in range(pairs.shape[0]):
        _, out[i] = solve_scalars(
            pairs[i, 4] - pairs[i, 0], pairs[i, 5] - pairs[i, 1], pairs[i, 2], pairs[i, 3], pairs[i, 6], pairs[i, 7], r
        )


def speed_reference(repeats: int = 3) -> float:
    """Seconds for a fixed workload, :data:`REFERENCE_SOLVES` exact two-point solves of
    :func:`reference_pairs` (the fastest of ``repeats`` runs): a measure of how fast the
    machine runs the planner's kind of work at this moment.

    Timed beside each plan, it lets plan times from different hours, or from a processor
    that moves between speed levels (this project's CI machine: up to ~1.85x within a
    day), be compared as ratios to it. Exact solves are a third to a half of a plan; the
    rest (the bound pass, the walks) need not follow a change of speed exactly."""
    pairs = reference_pairs()
    out = np.empty(pairs.shape[0])
    best = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        reference_costs_into(pairs, REFERENCE_R, out)
        best = min(best, time.perf_counter() - t)
    return best


def describe_machine(info: dict) -> str:
    """One line for the top of a benchmark's output."""
    mhz = f" at {info['cpu_mhz']:.0f} MHz" if info.get("cpu_mhz") else ""
    simd = " ".join(info["simd"]) or "none listed"
    return (
        f"machine: {info['cpu']}{mhz} ({info['arch']}, {info['logical_cores']} logical cores; vector: {simd}); "
        f"Python {info['python']}, numpy {info['numpy']}, Numba {info['numba']}"
    )


def bench_steering(out: Path, *, pairs: int = 100_000, repeats: int = 7) -> dict:
    """Microseconds per pair of ``DoubleIntegrator.arrival_time`` over random pairs (one core)."""
    rng = np.random.default_rng(0)
    x0 = rng.uniform(-10, 10, (pairs, 4))
    x1 = rng.uniform(-10, 10, (pairs, 4))
    model = DoubleIntegrator(0.5)
    model.arrival_time(x0[:10], x1[:10])
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        model.arrival_time(x0, x1)
        times.append(time.perf_counter() - t)
    res = {
        "pairs": pairs,
        "us_per_pair_median": float(np.median(times)) / pairs * 1e6,
        "us_per_pair_min": float(np.min(times)) / pairs * 1e6,
    }
    print(
        f"steering: arrival_time on {pairs} pairs: {res['us_per_pair_median']:.3f} us/pair median "
        f"({res['us_per_pair_min']:.3f} best of {repeats})"
    )
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_steering.json").write_text(json.dumps(res, indent=2))
    return res


def run(
    suite: str,
    out_dir: str | Path,
    *,
    quick: bool = False,
    episodes: int = 20,
    seed: int = 0,
    planners=None,
    scheduler: str | None = None,
    sim: str = "kinematic",
    rounds: int | None = None,
) -> dict:
    """Run benchmark ``suite`` (``all`` or one name of ``kinoplan bench``) into ``out_dir``.

    ``rounds`` (None: each suite's default) sets how many rounds the size-interleaved
    timings of the planner and phases suites take, each seed's fastest kept: more on a
    busy or drifting machine."""
    out = Path(out_dir)
    results: dict[str, Any] = {"machine": machine()}
    print(describe_machine(results["machine"]))
    if suite in ("all", "steering"):
        results["steering"] = bench_steering(out, pairs=20_000 if quick else 100_000)
    if suite in ("all", "world"):
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_world

        results["world"] = bench_world.run(out)
    if suite in ("all", "planner"):
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_planner

        results["planner"] = bench_planner.run(out, quick=quick, rounds=rounds)
    if suite == "phases":  # not part of "all": its stamped build compiles afresh (~1 min)
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_phases

        results["phases"] = bench_phases.run(out, quick=quick, rounds=rounds)
    if suite in ("all", "control"):
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_control

        results["control"] = bench_control.run(out, seeds=(1,) if quick else (1, 2), rounds=1 if quick else 2)
    if suite == "sweep":  # not part of "all": it starts Dask clusters of its own
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_sweep

        results["sweep"] = bench_sweep.run(
            out,
            episodes=4 if quick else episodes,
            rounds=1 if quick else 3,
            trivial=200 if quick else 1000,
            scheduler=scheduler,
        )
    if suite in ("all", "online"):
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_online

        kwargs: dict[str, Any] = {} if planners is None else {"planners": tuple(planners)}
        if planners is None and not _orca_available():
            kwargs["planners"] = tuple(p for p in bench_online.PLANNER_NAMES if p != "orca")
            print("bench online: the orca row needs the optional pyrvo (pip install 'kinoplan[orca]'); skipped")
        n = min(episodes, 4) if quick else episodes
        results["online"] = bench_online.run(out, episodes=n, seed=seed, scheduler=scheduler, sim=sim, **kwargs)
    if suite == "physics":  # not part of "all": it needs the mujoco and gym extras
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_physics

        results["physics"] = bench_physics.run(out, quick=quick)
    if suite == "orca-world":
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_orca_world

        results["orca-world"] = bench_orca_world.run(out, episodes=min(episodes, 4) if quick else episodes, seed=seed)
    if suite == "ros":  # not part of "all": it needs ROS 1 and starts a master of its own
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_ros

        results["ros"] = bench_ros.run(out, seeds=(1,) if quick else (1, 2, 3))
    if suite == "soak":  # not part of "all": it measures memory over a long run, not speed
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_soak

        results["soak"] = bench_soak.run(out, plans=1_000 if quick else 10_000, seed=seed)
    if suite == "recording":  # not part of "all": it needs the foxglove extra
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_recording

        n = 2 if quick else min(episodes, 5)
        seeds = tuple(range(seed, seed + n))
        results["recording"] = bench_recording.run(out, seeds=seeds, wall_seeds=seeds[:1] if quick else seeds[:2])
    if suite == "soak-drive":  # an hour of simulated driving through one Navigator
        # Lazy import: each suite loads only when it runs (some need extras).
        from . import bench_soak_drive

        results["soak-drive"] = bench_soak_drive.run(out, minutes=2.0 if quick else 60.0, seed=seed)
    return results


def _orca_available() -> bool:
    return orca_available()
