"""``kinoplan bench physics``: the MuJoCo simulator's speed, tracking under the wheel
model beside the kinematic simulator, and the Gymnasium environment's overhead.

Three measurements (numbers printed and written, never pass/fail):

* **speed**: the paper's episode (60 Hz control, 8 obstacles, kinoplan planning at 3 Hz)
  in MuJoCo with its physics step of at most 2 ms, as simulated seconds per wall second
  on one core, beside the bare simulator (zero command, no planner);
* **tracking**: the mean and 95th-percentile distance between the robot and its
  reference over the same seeded episodes in both simulators, for several feed-forward
  look-ahead times of the PI tracker (``TrackerConfig.feedforward_lookahead``);
* **env**: the cost of ``NavigationEnv.step`` against a bare ``Simulator.step`` for both
  simulators (best of several rounds, interleaved, so load on the machine hits both).

Writes ``physics.json``.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from ..online.config import OnlineConfig
from .episode import episode
from .simulators import make_simulator

__all__ = ["bench_env", "bench_speed", "bench_tracking", "run"]


def _tracking_error(result) -> np.ndarray:
    return np.hypot(*(result.pose[:, :2] - result.ref_pose[:, :2]).T)


def bench_speed(seeds=(1, 2, 3)) -> dict:
    """Real-time factors of MuJoCo episodes (planner included, with the product default
    ``OnlineConfig()`` and the paper's preset ``OnlineConfig.paper()``) and of the bare
    simulator replaying an episode's commands."""
    # Lazy import: optional extra (mujoco).
    from ..physics import paper_scenario

    episode(seed=0, simulator="mujoco")  # load the compiled kernels and MuJoCo once
    res: dict = {}
    for preset, online in (("product", OnlineConfig()), ("paper", OnlineConfig.paper())):
        wall, cpu = [], []
        for seed in seeds:
            tick, cpu_tick = time.perf_counter(), time.process_time()
            result = episode(seed=seed, simulator="mujoco", sections={"online": online})
            wall.append(result.metrics["episode_time"] / (time.perf_counter() - tick))
            cpu.append(result.metrics["episode_time"] / (time.process_time() - cpu_tick))
        # CPU time of this process: what one core does, whatever else the machine runs.
        res[f"episode_realtime_factor_wall_{preset}"] = [float(f) for f in wall]
        res[f"episode_realtime_factor_cpu_{preset}"] = [float(f) for f in cpu]
        print(
            f"physics speed ({preset} settings): episodes at {np.median(cpu):.0f}x real time per core-second "
            f"(wall clock {np.median(wall):.0f}x; median of {len(cpu)}, planner included)"
        )
    # The bare simulator: the last episode's commands replayed into the same scene (the
    # same seed gives the same states), so only the physics and the bookkeeping count.
    sim = paper_scenario(np.random.default_rng(np.random.SeedSequence(seeds[-1]).spawn(2)[0]))
    commands = result.history.commands
    cpu_tick = time.process_time()
    for command in commands:
        sim.step(command)
    bare = len(commands) * sim.config.dt / (time.process_time() - cpu_tick)
    if not np.allclose(sim.robot_pose, result.history.robot_pose[-1]):
        raise RuntimeError("bench physics: the replayed episode differs from the recorded one")
    res.update(
        physics_timestep_ms=sim.timestep * 1e3,
        substeps_per_tick=sim.substeps,
        bare_simulator_realtime_factor_cpu=float(bare),
    )
    print(
        f"physics speed: bare simulator {bare:.0f}x real time per core-second; "
        f"{sim.substeps} steps of {sim.timestep * 1e3:.2f} ms per 60 Hz tick, {len(sim.obstacle_radii)} obstacles"
    )
    return res


#: Tracker variants: (feed-forward look-ahead [s], a_P, a_I); the paper's gains are 3 and 5.
TRACKER_VARIANTS = (
    (0.0, 3.0, 5.0),
    (0.05, 3.0, 5.0),
    (0.075, 3.0, 5.0),
    (0.1, 3.0, 5.0),
    (0.075, 5.0, 10.0),
    (0.075, 2.0, 3.0),
)


def bench_tracking(seeds=range(1, 11), variants=TRACKER_VARIANTS) -> dict:
    """Tracking error [m] in both simulators over the same seeds, per tracker variant."""
    seeds = list(seeds)
    rows = []
    for lookahead, a_p, a_i in variants:
        online = OnlineConfig()
        tracker = dataclasses.replace(online.tracker, feedforward_lookahead=lookahead, a_p=a_p, a_i=a_i)
        online = dataclasses.replace(online, tracker=tracker)
        row = {"feedforward_lookahead": lookahead, "a_p": a_p, "a_i": a_i}
        for kind in ("kinematic", "mujoco"):
            means, p95s, reached, contacts = [], [], 0, 0
            for seed in seeds:
                result = episode(seed=seed, simulator=kind, sections={"online": online})
                err = _tracking_error(result)
                means.append(float(err.mean()))
                p95s.append(float(np.percentile(err, 95)))
                reached += bool(result.metrics["reached_goal"])
                contacts += result.metrics["collisions"] > 0
            row[kind] = {
                "mean_error_m": float(np.mean(means)),
                "p95_error_m": float(np.median(p95s)),
                "reached": reached,
                "episodes_with_contact": contacts,
                "episodes": len(seeds),
            }
        row["ratio_mean"] = row["mujoco"]["mean_error_m"] / row["kinematic"]["mean_error_m"]
        rows.append(row)
        print(
            f"tracking, look-ahead {lookahead * 1e3:3.0f} ms, a_P {a_p:g}, a_I {a_i:g}: mean error kinematic "
            f"{row['kinematic']['mean_error_m'] * 1e3:.2f} mm, mujoco {row['mujoco']['mean_error_m'] * 1e3:.2f} mm "
            f"(x{row['ratio_mean']:.2f}); reached {row['kinematic']['reached']}/{row['mujoco']['reached']}, "
            f"with contact {row['kinematic']['episodes_with_contact']}/{row['mujoco']['episodes_with_contact']}"
        )
    return {"rows": rows}


def bench_env(steps: int = 300, rounds: int = 5) -> dict:
    """Microseconds per ``NavigationEnv.step`` and per bare simulator step, both simulators."""
    # Lazy import: optional extra (gym).
    from ..gym import NavigationEnv

    res = {}
    action = np.array([0.3, 0.0, 0.0], dtype=np.float32)
    command = action.astype(np.float64)
    for kind in ("kinematic", "mujoco"):
        env_times, bare_times = [], []
        for r in range(rounds):
            env = NavigationEnv(sim=kind)
            env.reset(seed=r)
            sim = make_simulator(kind, r)
            tick = time.perf_counter()
            for _ in range(steps):
                env.step(action)
            env_times.append((time.perf_counter() - tick) / steps)
            tick = time.perf_counter()
            for _ in range(steps):
                sim.step(command)
            bare_times.append((time.perf_counter() - tick) / steps)
        env_us, bare_us = min(env_times) * 1e6, min(bare_times) * 1e6
        res[kind] = {"env_step_us": env_us, "bare_step_us": bare_us, "ratio": env_us / bare_us}
        print(f"env.step ({kind}): {env_us:.1f} us vs bare simulator step {bare_us:.1f} us (x{env_us / bare_us:.2f})")
    return res


def run(out_dir: str | Path, *, quick: bool = False) -> dict:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    res = {
        "speed": bench_speed(seeds=(1,) if quick else (1, 2, 3)),
        "tracking": bench_tracking(seeds=range(1, 3) if quick else range(1, 11)),
        "env": bench_env(rounds=2 if quick else 5),
    }
    (out / "physics.json").write_text(json.dumps(res, indent=2))
    return res
