"""bench physics runs end to end on a tiny budget (its numbers are printed, not asserted)."""

import os

import pytest

if os.environ.get("CI", "").lower() != "true":
    pytest.importorskip("mujoco", reason="mujoco is not installed (pip install 'kinoplan[mujoco]')")
    pytest.importorskip("gymnasium", reason="gymnasium is not installed (pip install 'kinoplan[gym]')")

from kinoplan.experiments import bench_physics


def test_env_overhead_is_measured_for_both_simulators(capsys):
    res = bench_physics.bench_env(steps=20, rounds=1)
    assert set(res) == {"kinematic", "mujoco"}
    for row in res.values():
        assert row["env_step_us"] > 0 and row["bare_step_us"] > 0
        assert row["ratio"] == pytest.approx(row["env_step_us"] / row["bare_step_us"])
    assert "env.step (mujoco)" in capsys.readouterr().out


def test_tracking_rows_compare_the_simulators():
    res = bench_physics.bench_tracking(seeds=[1], variants=[(0.075, 3.0, 5.0)])
    (row,) = res["rows"]
    for kind in ("kinematic", "mujoco"):
        assert row[kind]["episodes"] == 1 and row[kind]["reached"] == 1
        assert 0.0 < row[kind]["mean_error_m"] < 0.1
    assert row["ratio_mean"] == pytest.approx(row["mujoco"]["mean_error_m"] / row["kinematic"]["mean_error_m"])
