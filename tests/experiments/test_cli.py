"""The command line, run as a user would (in a subprocess, through the console script's module)."""

import json
import subprocess
import sys

import pytest


def _kinoplan(*args, cwd=None, timeout=600):
    return subprocess.run(
        [sys.executable, "-m", "kinoplan", *args], capture_output=True, text=True, cwd=cwd, timeout=timeout
    )


def test_help_lists_the_commands():
    out = _kinoplan("--help")
    assert out.returncode == 0
    for cmd in ["demo", "simulate", "reproduce", "bench"]:
        assert cmd in out.stdout


def test_simulate_writes_metrics(tmp_path):
    out = _kinoplan("simulate", "--seed", "3", "--obstacles", "4", "--out", str(tmp_path / "sim"))
    assert out.returncode == 0, out.stderr
    m = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    for key in ["reached_goal", "collisions", "min_clearance", "time_to_goal", "replans"]:
        assert key in m
    assert set(m["plan_time_ms"]) == {"median", "p99"} and set(m["control_lateness_ms"]) == {"median", "p99"}
    assert m["reached_goal"] is True and m["collisions"] == 0
    assert "reached_goal=True" in out.stdout


def test_simulate_reads_toml_and_rejects_unknown_keys(tmp_path):
    good = tmp_path / "good.toml"
    good.write_text("[planner]\ntree_size = 30\n[online]\nmax_time = 2.0\n")
    out = _kinoplan("simulate", "--config", str(good), "--out", str(tmp_path / "a"))
    assert out.returncode == 0, out.stderr
    m = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert m["episode_time"] <= 2.0 + 1e-9
    bad = tmp_path / "bad.toml"
    bad.write_text("[planner]\ntree_sise = 30\n")
    out = _kinoplan("simulate", "--config", str(bad), "--out", str(tmp_path / "b"))
    assert out.returncode == 2
    assert "unknown keys ['tree_sise']" in out.stderr


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["simulate", "--tree-size", "0"], "expected an integer >= 1"),
        (["simulate", "--obstacle-speed", "-1"], "expected a finite number >= 0"),
        (["simulate", "--clock", "gps"], "--clock: expected one of 'sim', 'wall', got 'gps'"),
        (["simulate", "--planner", "teleport"], "planner: expected one of"),
    ],
)
def test_bad_arguments_are_refused_clearly(args, match, tmp_path):
    out = _kinoplan(*args, "--out", str(tmp_path))
    assert out.returncode == 2
    assert match in out.stderr


def test_reproduce_quick_writes_everything(tmp_path):
    out = _kinoplan("reproduce", "--quick", "--out", str(tmp_path / "r"))
    assert out.returncode == 0, out.stderr[-2000:]
    root = tmp_path / "r"
    for rel in [
        "steering/translation_table.csv",
        "steering/translation_table.md",
        "steering/rotation_table.csv",
        "steering/translation.png",
        "steering/rotation.png",
        "planner/planner_time.png",
        "planner/planner_cost.png",
        "planner/planner_cost_box.png",
        "planner/planner.json",
        "online/tracking.png",
        "online/snapshots.png",
        "online/timespace.png",
        "online/metrics.json",
        "compare/online.json",
        "compare/online.md",
        "compare/online.png",
        "REPORT.md",
    ]:
        assert (root / rel).stat().st_size > 0, rel
    rows = json.loads((root / "compare" / "online.json").read_text())
    assert {r["planner"] for r in rows} == {"kinoplan", "static-replan", "direct", "sampling", "kinoplan@10Hz"}
    for r in rows:
        assert set(r) >= {
            "planner",
            "episodes",
            "success_rate",
            "collision_rate",
            "time_to_goal_median",
            "min_clearance_median",
            "plan_time_ms_median",
        }
    report = (root / "REPORT.md").read_text()
    assert "6.9187936337" in report and "4.6" in report  # the paper's figures stand beside ours
    table = (root / "steering" / "translation_table.csv").read_text().splitlines()
    assert table[0].startswith("r,arrival_time_s,max_u")
    assert abs(float(table[1].split(",")[1]) - 6.9187936337) < 1e-9


def test_bench_steering_prints_numbers(tmp_path):
    out = _kinoplan("bench", "steering", "--quick", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "us/pair" in out.stdout
    assert json.loads((tmp_path / "bench_steering.json").read_text())["us_per_pair_median"] > 0
