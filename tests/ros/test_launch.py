"""The shipped launch file parses and resolves both node scripts (roslaunch, no master)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

from rosproc import require_ros

import kinoplan.ros


def _roslaunch(*args: str) -> str:
    require_ros()
    share = Path(kinoplan.ros.__file__).parent / "share"
    env = dict(os.environ, ROS_PACKAGE_PATH=str(share))
    done = subprocess.run(["roslaunch", *args], env=env, capture_output=True, text=True, timeout=30)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_launch_file_starts_both_nodes():
    assert _roslaunch("--nodes", "kinoplan_ros", "sim.launch").split() == ["/kinoplan_sim", "/kinoplan"]
    assert "/rviz" in _roslaunch("--nodes", "kinoplan_ros", "sim.launch", "rviz:=true").split()


def test_launch_file_runs_the_kinoplan_commands():
    node = _roslaunch("--args", "/kinoplan", "kinoplan_ros", "sim.launch", "record:=run.mcap")
    assert "--record run.mcap" in node and "goal:=/move_base_simple/goal" in node
    sim = _roslaunch("--args", "/kinoplan_sim", "kinoplan_ros", "sim.launch", "seed:=7")
    assert "--seed 7" in sim
    for line in (node, sim):
        exe = next(Path(w) for w in line.split() if w.endswith(("kinoplan_node", "kinoplan_sim")))
        assert os.access(exe, os.X_OK), exe
        assert "kinoplan" in exe.read_text()
