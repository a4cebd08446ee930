"""The paper's steering experiments (section IV-A): translational and rotational tables
and their figures.

* Translation: from ``[2.3, -2.3, 1.0, -1.0]`` to rest at the origin for ``r`` in
  {1.5, 1.0, 0.5}: arrival time and maximum ``|u|`` (paper Table "Arrival Time and
  Maximum Control Input"), position / velocity / acceleration against time.
* Rotation: from -2.3 rad at 1.0 rad/s to 0 rad at rest with rate = acceleration limit
  in {0.5, 1.0, 1.5} (paper Table "Arrival Time and Maximum Acceleration of Rotational
  Trajectory"), angle / rate / acceleration against time.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..dynamics.double_integrator import DoubleIntegrator
from ..dynamics.rotation import rotation_profile

__all__ = ["PAPER_ROTATION", "PAPER_TRANSLATION", "rotation_table", "run", "translation_table"]

START = np.array([2.3, -2.3, 1.0, -1.0])
GOAL = np.zeros(4)
# The paper's published figures, for side-by-side comparison in reports.
PAPER_TRANSLATION = {
    1.5: (6.9187936337, 1.2253000912634624),
    1.0: (6.05276367644, 1.467295152420136),
    0.5: (4.84707681233, 1.997746119057331),
}
PAPER_ROTATION = {0.5: 4.6, 1.0: 2.8, 1.5: 2.089}


def translation_table() -> list[dict]:
    rows = []
    for r, (paper_tau, paper_u) in PAPER_TRANSLATION.items():
        traj = DoubleIntegrator(r).steer(START, GOAL)
        rows.append(
            {
                "r": r,
                "arrival_time_s": traj.duration,
                "max_u": traj.max_control(),
                "cost": traj.cost(r),
                "paper_arrival_time_s": paper_tau,
                "paper_max_u": paper_u,
            }
        )
    return rows


def rotation_table() -> list[dict]:
    rows = []
    for lim, paper_t in PAPER_ROTATION.items():
        prof = rotation_profile(-2.3, 1.0, 0.0, max_rate=lim, max_accel=lim, wrap=False)
        t = np.linspace(0.0, prof.duration, 2001)
        rows.append(
            {
                "max_rate": lim,
                "max_accel": lim,
                "arrival_time_s": prof.duration,
                "max_abs_accel": float(np.abs(prof.accel(t)).max()),
                "paper_arrival_time_s": paper_t,
            }
        )
    return rows


def _write_table(rows: list[dict], out: Path, stem: str) -> None:
    with open(out / f"{stem}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    head = "| " + " | ".join(rows[0]) + " |"
    sep = "|" + "|".join("---" for _ in rows[0]) + "|"
    body = ["| " + " | ".join(f"{v:.10g}" if isinstance(v, float) else str(v) for v in r.values()) + " |" for r in rows]
    (out / f"{stem}.md").write_text("\n".join([head, sep, *body]) + "\n")


def _finish(plt, fig, axes, title: str, path: Path, ncol: int = 1) -> str:
    """Legend, labels and title on a stacked figure; save it, close it, return its name."""
    axes[0].legend(ncol=ncol, fontsize=7 if ncol > 1 else None)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path.name


def _plots(out: Path) -> list[str]:
    # Lazy import: plotting libraries load only when a figure is drawn.
    from ..viz import style

    plt = style.pyplot()
    files = []
    fig, axes = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    for r in PAPER_TRANSLATION:
        traj = DoubleIntegrator(r).steer(START, GOAL)
        t = np.linspace(0, traj.duration, 600)
        s, u = traj.state(t), traj.control(t)
        for ax, data, name in zip(axes, (s[:, :2], s[:, 2:], u), ("position [m]", "velocity [m/s]", "accel [m/s²]")):
            ax.plot(t, data[:, 0], label=f"x, r={r}")
            ax.plot(t, data[:, 1], "--", label=f"y, r={r}")
            ax.set_ylabel(name)
    files.append(
        _finish(
            plt,
            fig,
            axes,
            "Double-integrator trajectories from [2.3, -2.3, 1, -1] to rest at 0",
            out / "translation.png",
            ncol=3,
        )
    )

    fig, axes = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    for lim in PAPER_ROTATION:
        prof = rotation_profile(-2.3, 1.0, 0.0, max_rate=lim, max_accel=lim, wrap=False)
        t = np.linspace(0, prof.duration * 1.05, 800)
        for ax, f, name in zip(
            axes, (prof.angle, prof.rate, prof.accel), ("angle [rad]", "rate [rad/s]", "accel [rad/s²]")
        ):
            ax.plot(t, f(t), label=f"limits {lim}")
            ax.set_ylabel(name)
    files.append(_finish(plt, fig, axes, "Minimum-time rotation from -2.3 rad at 1 rad/s to 0", out / "rotation.png"))
    return files


def run(out_dir: str | Path, *, plots: bool = True) -> dict:
    """Write both tables (CSV, Markdown, JSON) and, with ``plots``, both figures (PNG)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    trans, rot = translation_table(), rotation_table()
    _write_table(trans, out, "translation_table")
    _write_table(rot, out, "rotation_table")
    result: dict[str, Any] = {"translation": trans, "rotation": rot}
    (out / "steering.json").write_text(json.dumps(result, indent=2))
    if plots:
        result["figures"] = _plots(out)
    return result
