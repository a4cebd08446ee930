"""``kinoplan bench online``: the same randomised episodes under several planners.

Rows: ``kinoplan`` (the product default: limits by construction, 10 Hz plus event
replanning, the dodging safety layer, pursuit prediction), ``paper`` (the paper's
settings: 3 Hz, 75 nodes, r = 0.5, soft limits), ``kinoplan-cv`` (the product default
with constant-velocity prediction only: what the pursuit model buys), the baselines
``sampling``, ``static-replan`` and ``direct`` behind the same runtime (see
:mod:`kinoplan.online.planners`), and ``orca``, the standard reactive method (RVO2 via
``pyrvo``, the ``orca`` extra), steering the same robot.

Each episode is the paper's corner-to-corner crossing among 8 moving robots (up to
1.5 m/s; crossing, wandering and chasing behaviours), seeded so that every planner meets
exactly the same obstacles. All planners run behind the same tracker, simulator and
online loop (sim clock), so the comparison is of the planners alone. Episodes run on
local worker processes (all cores) or a Dask cluster (``--scheduler``), with a progress bar.

Writes ``online.json`` (one row per planner), ``online_episodes.json`` (every episode),
``online.md`` (a Markdown table) and ``online.png`` (distributions).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..online.config import OnlineConfig
from ..online.planners import KinoplanPlanner, PlanRequest
from ..world.world import World
from .episode import episode
from .executors import make_executor
from .stats import bootstrap_median_ci, wilson

__all__ = ["PLANNER_NAMES", "run", "summarise"]

PLANNER_NAMES = ("kinoplan", "paper", "kinoplan-cv", "sampling", "static-replan", "direct", "orca")

#: Row label -> (back end, runtime settings). Baselines run behind the product runtime,
#: so the rows differ in the planner alone.
VARIANTS: dict[str, tuple[str, dict[str, Any] | str]] = {
    "kinoplan": ("kinoplan", {}),
    "paper": ("kinoplan", "paper"),
    "kinoplan-cv": ("kinoplan", {"prediction": "constant"}),
    "sampling": ("sampling", {}),
    "static-replan": ("static-replan", {}),
    "direct": ("direct", {}),
    "orca": ("orca", {}),
}


def variant_config(label: str):
    """The :class:`~kinoplan.OnlineConfig` and back end name of a row label."""
    try:
        name, overrides = VARIANTS[label]
    except KeyError:
        raise InvalidInputError(f"planners: expected some of {sorted(VARIANTS)}, got {label!r}") from None
    config = OnlineConfig.paper() if isinstance(overrides, str) else OnlineConfig(**overrides)
    return name, config


def _warm() -> None:
    """Compile the planner once per worker so no episode's plan times include it."""
    KinoplanPlanner(rng=0)(
        PlanRequest(world=World(), start=np.array([-1.0, 0, 0, 0]), start_time=0.0, goal=np.array([1.0, 0, 0, 0]))
    )


def _one(planner: str, seed: int, sim: str = "kinematic") -> dict:
    name, config = variant_config(planner)
    m = episode(seed=seed, planner=name, sections={"online": config}, simulator=sim).metrics
    return {**m, "planner": planner, "seed": seed}  # the label, not the back end's own name


def _median(values) -> float | None:
    vals = [v for v in values if v is not None]
    return float(np.median(vals)) if vals else None


def summarise(episodes: list[dict], planners=PLANNER_NAMES) -> list[dict]:
    rows = []
    for name in planners:
        eps = [e for e in episodes if e["planner"] == name]
        if not eps:
            continue
        n = len(eps)
        contact = sum(e["collisions"] > 0 for e in eps)
        success = sum(e["reached_goal"] and e["collisions"] == 0 for e in eps)
        ttg_ci = bootstrap_median_ci([e["time_to_goal"] for e in eps])
        rows.append(
            {
                "planner": name,
                "episodes": len(eps),
                "success_rate": float(np.mean([e["reached_goal"] and e["collisions"] == 0 for e in eps])),
                "reached_rate": float(np.mean([e["reached_goal"] for e in eps])),
                "collision_rate": float(np.mean([e["collisions"] > 0 for e in eps])),
                "time_to_goal_median": _median([e["time_to_goal"] for e in eps]),
                "min_clearance_median": _median([e["min_clearance"] for e in eps]),
                "plan_time_ms_median": _median([e["plan_time_ms"]["median"] for e in eps]),
                "plan_time_ms_p99_median": _median([e["plan_time_ms"]["p99"] for e in eps]),
                "brakes_per_episode": float(np.mean([e["fallbacks"].get("brake", 0) for e in eps])),
                "collision_rate_ci95": wilson(contact, n),
                "success_rate_ci95": wilson(success, n),
                "time_to_goal_median_ci95": ttg_ci,
                "seeds": [min(e["seed"] for e in eps), max(e["seed"] for e in eps)],
            }
        )
    return rows


def _markdown(rows: list[dict]) -> str:
    head = [
        "planner",
        "episodes",
        "success (95 % CI)",
        "episodes with contact (95 % CI)",
        "median time to goal [s] (95 % CI)",
        "median min clearance [m]",
        "median plan time [ms]",
    ]

    def pct(v, ci):
        return f"{100 * v:.1f} % ({100 * ci[0]:.1f}–{100 * ci[1]:.1f})"

    def ttg(r):
        if r["time_to_goal_median"] is None:
            return "–"
        ci = r["time_to_goal_median_ci95"]
        return f"{r['time_to_goal_median']:.2f} ({ci[0]:.2f}–{ci[1]:.2f})"

    fmt = lambda v: "–" if v is None else f"{v:.3f}"  # noqa: E731
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [
            r["planner"],
            str(r["episodes"]),
            pct(r["success_rate"], r["success_rate_ci95"]),
            pct(r["collision_rate"], r["collision_rate_ci95"]),
            ttg(r),
            fmt(r["min_clearance_median"]),
            fmt(r["plan_time_ms_median"]),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _plots(episodes: list[dict], rows: list[dict], path: Path) -> None:
    # Lazy import: plotting libraries load only when a figure is drawn.
    from ..viz import style

    plt = style.pyplot()
    names = [r["planner"] for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    ttg = [[e["time_to_goal"] for e in episodes if e["planner"] == n and e["time_to_goal"] is not None] for n in names]
    clr = [[e["min_clearance"] for e in episodes if e["planner"] == n] for n in names]
    axes[0].boxplot([v or [np.nan] for v in ttg], tick_labels=names)
    axes[0].set_ylabel("time to goal [s]")
    axes[1].boxplot(clr, tick_labels=names)
    axes[1].axhline(0.0, color="red", lw=1)
    axes[1].set_ylabel("min clearance [m] (< 0: contact)")
    x = np.arange(len(names))
    axes[2].bar(x - 0.2, [r["success_rate"] for r in rows], 0.4, color="#2e7d32", label="success (goal, no contact)")
    axes[2].bar(x + 0.2, [r["collision_rate"] for r in rows], 0.4, color="#c62828", label="episodes with contact")
    axes[2].set_xticks(x, names)
    axes[2].set_ylim(0, 1)
    axes[2].legend()
    for ax in axes:
        ax.tick_params(axis="x", rotation=20)
    fig.suptitle(f"Online comparison over {rows[0]['episodes']} episodes (8 moving robots, ≤1.5 m/s)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(
    out_dir: str | Path,
    *,
    episodes: int = 20,
    seed: int = 0,
    planners=PLANNER_NAMES,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    plots: bool = True,
    sim: str = "kinematic",
) -> list[dict]:
    """Run ``episodes`` seeded episodes per planner in simulator ``sim`` (``"kinematic"``
    or ``"mujoco"``); write and return the summary rows.

    Episodes run on local worker processes (``workers``, default all cores), or on the
    Dask cluster at ``scheduler`` (``"tcp://HOST:PORT"``, the ``dask`` extra): see
    :mod:`kinoplan.experiments.executors`. Either way the same seeds give the same
    episodes.
    """
    planners = tuple(planners)
    for label in planners:  # refuse unknown rows before any work
        variant_config(label)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(p, seed + i, sim) for i in range(episodes) for p in planners]
    bar = None
    if progress:
        try:
            # Lazy import: optional extra (plots): progress bars.
            from tqdm import tqdm

            bar = tqdm(total=len(jobs), desc=f"bench online ({sim})", unit="episode", file=sys.stderr)
        except ImportError:  # pragma: no cover
            bar = None
    results: list[dict] = []
    with make_executor(scheduler, workers=workers, initializer=_warm) as executor:
        for _, row in executor.map_unordered(_one, jobs):
            results.append(row)
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    results.sort(key=lambda e: (planners.index(e["planner"]), e["seed"]))
    rows = summarise(results, planners)
    (out / "online.json").write_text(json.dumps(rows, indent=2))
    (out / "online_episodes.json").write_text(json.dumps(results, indent=2))
    (out / "online.md").write_text(_markdown(rows))
    if plots:
        _plots(results, rows, out / "online.png")
    print(_markdown(rows))
    return rows
