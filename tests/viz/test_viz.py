"""kinoplan.viz on one short real episode: every figure is written, plausible and closed."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from kinoplan.errors import InvalidInputError
from kinoplan.online.config import OnlineConfig
from kinoplan.online.loop import run_episode
from kinoplan.online.planners import KinoplanPlanner
from kinoplan.sim import PAPER_GOAL, paper_scenario
from kinoplan.viz import (
    animate,
    draw_field,
    plot_episode_summary,
    plot_snapshots,
    plot_timespace,
    plot_timespace_grid,
    plot_tracking,
    snapshot_times,
    style,
)
from kinoplan.viz._episode import EpisodeView
from kinoplan.viz.animation import frame_times
from kinoplan.viz.snapshots import grid_shape
from kinoplan.viz.timespace import default_cycle, timespace_cycles, tree_edge_points

MAX_TIME = 4.0


@pytest.fixture(scope="module")
def result():
    config = OnlineConfig(max_time=MAX_TIME)
    planner = KinoplanPlanner(config.planner, rng=0, keep_tree=True)
    return run_episode(paper_scenario(0), (*PAPER_GOAL, 0.5), planner, config)


@pytest.fixture(autouse=True)
def no_open_figures():
    plt = style.pyplot()
    plt.close("all")
    yield
    assert plt.get_fignums() == [], "a figure was left open"


def _image(path, min_size=(400, 300)):
    assert path.exists() and path.stat().st_size > 10_000
    with Image.open(path) as im:
        im.load()
        assert im.size[0] >= min_size[0] and im.size[1] >= min_size[1], im.size
        return im.convert("RGB"), im.size


def _hex_rgb(color: str) -> np.ndarray:
    return np.array([int(color[i : i + 2], 16) for i in (1, 3, 5)])


def _runs(mask_1d: np.ndarray, min_len: int = 20) -> list[tuple[int, int]]:
    """Runs of True at least ``min_len`` long: (start, stop)."""
    padded = np.concatenate([[False], mask_1d, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return [(a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a >= min_len]


def _count_pitches(rgb: Image.Image) -> int:
    """Panels in a snapshot grid: runs of pitch green across each panel row, counted along
    the top run-off stripe (no line markings there), the fewest over a few pixel rows so a
    robot crossing one of them cannot split a run."""
    a = np.asarray(rgb).astype(int)
    green = np.abs(a - _hex_rgb(style.RUNOFF_COLOR)).sum(-1) < 12
    green |= np.abs(a - _hex_rgb(style.FIELD_COLOR)).sum(-1) < 12
    total = 0
    for top, bottom in _runs(green.mean(axis=1) > 0.05):
        stripe = [top + int(f * (bottom - top)) for f in (0.015, 0.03, 0.045, 0.06)]  # y = 6.8 .. 6.2 m
        total += min(len(_runs(green[y])) for y in stripe)
    return total


def test_episode_carries_what_the_figures_need(result):
    assert result.t.size > 100 and len(result.plans) >= 5
    view = EpisodeView.of(result)
    assert view.obstacle_positions.shape[1] == 8 and view.obstacle_radii.shape == (8,)
    assert any(p.tree is not None and len(p.tree) > 2 for p in result.plans), "keep_tree=True kept no tree"
    # The reference at t is the last plan applied at or before t.
    first = view.adopted[0]
    assert view.plan_at(first.applied_at - 1e-3) is None
    assert view.plan_at(first.applied_at) is first
    assert view.plan_at(first.t_snapshot, computed=True) is first


def test_import_does_not_load_matplotlib():
    code = "import sys, kinoplan.viz; sys.exit('matplotlib' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_draw_field():
    plt = style.pyplot()
    fig, ax = plt.subplots()
    try:
        assert draw_field(ax) is ax
        assert ax.get_xlim() == (-11.0, 11.0) and ax.get_ylim() == (-7.0, 7.0)
        assert ax.get_aspect() == 1.0
        assert len(ax.patches) == 2 and len(ax.lines) >= 10  # floor, area of play; the markings
    finally:
        plt.close(fig)


def test_plot_tracking(result, tmp_path):
    out = plot_tracking(result, tmp_path / "sub" / "tracking.png")
    assert out == tmp_path / "sub" / "tracking.png"
    _image(out, (1000, 700))


def test_plot_episode_summary(result, tmp_path):
    _image(plot_episode_summary(result, tmp_path / "summary.png"), (1000, 600))


@pytest.mark.parametrize("interval", [1.4, 0.7])
def test_plot_snapshots_has_one_panel_per_interval(result, tmp_path, interval):
    times = snapshot_times(result, interval)
    n = int(np.floor(MAX_TIME / interval + 1e-9)) + 1
    assert times.size == n and times[0] == 0.0 and np.allclose(np.diff(times), interval)
    rgb, _ = _image(plot_snapshots(result, tmp_path / "snapshots.png", interval), (600, 250))
    assert _count_pitches(rgb) == n


def test_snapshot_grid_layout():
    assert grid_shape(10) == (2, 5)
    assert grid_shape(7) == (2, 4)
    assert grid_shape(3) == (1, 3)
    assert grid_shape(1) == (1, 1)


def test_tree_edges_join_parent_to_child_in_time_space(result):
    record = result.plans[default_cycle(result)]
    tree = record.tree
    assert tree is not None and len(tree) > 2
    pts = tree_edge_points(tree, record.t_snapshot)
    child = np.flatnonzero(tree.parents >= 0)
    assert pts.shape == (child.size, 16, 3)
    np.testing.assert_allclose(pts[:, -1, :2], tree.states[child, :2], atol=1e-6)
    np.testing.assert_allclose(pts[:, 0, :2], tree.states[tree.parents[child], :2], atol=1e-6)
    np.testing.assert_allclose(pts[:, -1, 2], tree.arrival_times[child] + record.t_snapshot, atol=1e-9)
    # The chosen plan is the tree's path to the goal, in episode time.
    traj = record.trajectory
    np.testing.assert_allclose(traj.t_end, tree.arrival_times[tree.goal_index] + record.t_snapshot, atol=1e-9)


def test_plot_timespace(result, tmp_path):
    _image(plot_timespace(result, tmp_path / "timespace.png"), (900, 600))
    _image(plot_timespace(result, tmp_path / "timespace_last.png", index=-1), (900, 600))
    with pytest.raises(InvalidInputError, match="index"):
        plot_timespace(result, tmp_path / "bad.png", index=len(result.plans))


def test_plot_timespace_grid(result, tmp_path):
    cycles = timespace_cycles(result, 4)
    assert len(cycles) == 4 and cycles == sorted(set(cycles))
    _image(plot_timespace_grid(result, tmp_path / "grid.png"), (1000, 800))


def test_frame_times():
    assert frame_times(2.0, fps=2).tolist() == [0.0, 0.5, 1.0, 1.5, 2.0]
    assert frame_times(2.1, fps=2)[-1] == 2.1
    assert frame_times(100.0, fps=15, max_frames=10).size == 10


def test_animate_writes_a_gif(result, tmp_path):
    calls = []
    out = animate(result, tmp_path / "episode.gif", fps=5, progress=lambda k, n: calls.append((k, n)))
    n = frame_times(MAX_TIME, 5).size
    assert calls[-1] == (n, n) and len(calls) == n
    assert out.stat().st_size > 20_000
    with Image.open(out) as im:
        assert im.format == "GIF" and im.size == (640, 448)
        assert im.n_frames == n
        first = np.asarray(im.convert("RGB")).copy()
        im.seek(n // 2)
        middle = np.asarray(im.convert("RGB"))
        assert np.abs(first.astype(int) - middle).sum() > 0, "the frames do not change"


def test_animate_caps_frames(result, tmp_path):
    out = animate(result, tmp_path / "short.gif", fps=15, max_frames=6, dpi=40)
    with Image.open(out) as im:
        assert im.n_frames == 6
    with pytest.raises(InvalidInputError):
        animate(result, tmp_path / "bad.gif", fps=0)
