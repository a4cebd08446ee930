"""Matplotlib set-up shared by every figure: headless backend and one house style."""

from __future__ import annotations

__all__ = ["pyplot", "FIELD_COLOR", "ROBOT_COLOR", "OBSTACLE_COLOR", "PLAN_COLOR"]

FIELD_COLOR = "#2e7d32"
ROBOT_COLOR = "#fdd835"
OBSTACLE_COLOR = "#212121"
PLAN_COLOR = "#1e88e5"


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (works without a display)."""
    try:
        import matplotlib
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise SystemExit("figures need matplotlib: pip install 'kinoplan[plots]'") from exc
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3, "font.size": 9})
    return plt
