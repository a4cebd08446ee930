"""Matplotlib set-up shared by every figure: headless backend and one house style."""

from __future__ import annotations

__all__ = [
    "FIELD_COLOR",
    "GOAL_COLOR",
    "HEADING_COLOR",
    "LINE_COLOR",
    "OBSTACLE_COLOR",
    "PLAN_COLOR",
    "PROJECTION_COLOR",
    "ROBOT_COLOR",
    "RUNOFF_COLOR",
    "SWITCH_COLOR",
    "TRAIL_COLOR",
    "TREE_COLOR",
    "pyplot",
]

FIELD_COLOR = "#2e7d32"
ROBOT_COLOR = "#fdd835"
OBSTACLE_COLOR = "#212121"
PLAN_COLOR = "#1e88e5"
# Added for kinoplan.viz: field drawing, time-space view (paper Fig. "... on RViz":
# green tree, blue plan, yellow projection, black obstacles) and episode plots.
RUNOFF_COLOR = "#276b2b"
LINE_COLOR = "#ffffff"
TREE_COLOR = "#43a047"
PROJECTION_COLOR = "#f9a825"
TRAIL_COLOR = "#fff59d"
GOAL_COLOR = "#e53935"
HEADING_COLOR = "#c62828"
SWITCH_COLOR = "#ffa726"


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (works without a display)."""
    try:
        # Lazy import: plotting libraries load only when a figure is drawn.
        import matplotlib
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise SystemExit("figures need matplotlib: pip install 'kinoplan[plots]'") from exc
    matplotlib.use("Agg", force=True)
    # Lazy import: plotting libraries load only when a figure is drawn.
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3, "font.size": 9})
    return plt
