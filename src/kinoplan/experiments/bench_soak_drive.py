"""``kinoplan bench soak-drive``: memory over a long drive through the Navigator.

An hour of simulated driving (60 Hz, goals alternating between the corners, 8 robots
bouncing about the field at constant speeds) through one :class:`kinoplan.Navigator`,
sampling the process's resident memory every simulated minute. The runtime keeps only
bounded state (the newest plan records, a bounded latency window, tracks that are
forgotten), so after warm-up the resident set should stay flat; episode logs are the
front end's business and are not kept here.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

import kinoplan as kp

from .bench_soak import rss_mb

__all__ = ["run"]


def run(out_dir, *, minutes: float = 60.0, seed: int = 0, warmup_minutes: float = 5.0) -> dict:
    dt = 1.0 / 60.0
    rng = np.random.default_rng(seed)
    field = kp.Field.msl()
    half = np.array([field.length, field.width]) / 2.0 - 0.5
    obs_p = rng.uniform(-half, half, (8, 2))
    ang = rng.uniform(-np.pi, np.pi, 8)
    obs_v = 1.2 * np.column_stack([np.cos(ang), np.sin(ang)])
    corners = [np.array([-8.0, -5.0, 0.0]), np.array([8.0, 5.0, 0.0])]
    pose, vel = corners[0].copy(), np.zeros(3)
    samples = []
    wall = time.perf_counter()
    with kp.Navigator(field=field, rng=seed) as nav:
        goal = 1
        nav.set_goal(corners[goal])
        ticks = round(minutes * 60.0 / dt)
        for k in range(ticks):
            t = k * dt
            rows = np.column_stack([obs_p, obs_v, np.full(8, 0.25)])
            cmd = nav.update(t, pose, vel, rows)
            vel = cmd.world.copy()
            pose = pose + vel * dt
            obs_p = obs_p + obs_v * dt
            bounce = np.abs(obs_p) > half
            obs_v[bounce] *= -1.0
            if cmd.status is kp.NavStatus.ARRIVED:
                goal = 1 - goal
                nav.set_goal(corners[goal])
            if k % round(60.0 / dt) == 0:
                samples.append((t / 60.0, rss_mb()))
    after = [mb for m, mb in samples if m >= warmup_minutes] or [samples[-1][1]]
    res = {
        "simulated_minutes": minutes,
        "wall_s": time.perf_counter() - wall,
        "rss_mb": samples,
        "growth_after_warmup_mb": float(max(after) - min(after)),
    }
    print(
        f"soak: {minutes:g} simulated minutes through one Navigator in {res['wall_s']:.0f} s; "
        f"RSS {samples[0][1]:.0f} -> {samples[-1][1]:.0f} MB, growth after {warmup_minutes:g} min warm-up "
        f"{res['growth_after_warmup_mb']:.1f} MB"
    )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "soak.json").write_text(json.dumps(res, indent=2))
    return res
