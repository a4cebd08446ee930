"""The planner benchmark runs end to end in its quick form and writes what it promises."""

import json

import numpy as np
import pytest

from kinoplan.experiments import bench_planner
from kinoplan.experiments.bench import machine


def test_quick_benchmark_writes_figures_and_json(tmp_path, warm_planner, capsys):
    data = bench_planner.run(tmp_path, quick=True, progress=False)
    for name in ("planner_time.png", "planner_cost.png", "planner_cost_box.png", "planner.json"):
        assert (tmp_path / name).stat().st_size > 0
    saved = json.loads((tmp_path / "planner.json").read_text())
    assert set(saved["growth"]) == {"0.0", "0.1"}
    rows = saved["growth"]["0.1"]
    assert [r["tree_size"] for r in rows] == [10, 30, 75]
    assert all(r["time_ms_median"] > 0 for r in rows)
    assert all(r["stale_nodes"] == 0 for rows in saved["growth"].values() for r in rows)
    assert set(data["effects"]) == {"try_direct", "reuse_previous"}
    # The neighbour-query timing runs both searches on the same tree and queries: they
    # must find the same neighbours (the same sum of k-th costs).
    (query,) = saved["neighbour_queries"]
    assert query["tree_size"] == 300 and query["linear_us"] > 0 and query["index_us"] > 0
    assert query["linear_check"] == query["index_check"] > 0
    assert query["bound_pass_ns_per_node"] > 0 and query["bound_pass_single_ns_per_node"] > 0
    # Plan time and exact solves per node: at 300 nodes the bound (and the certificate
    # after it) skips most of the ~2 x 300 solves an iteration's two queries would need.
    assert [r["tree_size"] for r in saved["scaling"]] == [75, 300]
    assert all(r["us_per_node"] > 0 for r in saved["scaling"])
    assert 0 < saved["scaling"][1]["solves_per_node"] < 0.5 * 2 * 300
    # k(n) = ceil(4 ln(n + 1)) over n = 1 ... 300: 3, 5, 6, 7, ... 23.
    assert saved["scaling"][1]["mean_k"] == pytest.approx(np.mean(np.ceil(4.0 * np.log(np.arange(2, 302)))))
    assert "nodes" in capsys.readouterr().out
    # What the timings were taken on goes with them.
    here = machine()
    assert saved["machine"]["cpu"] == here["cpu"] and saved["machine"]["numba"] == here["numba"]


def test_scenario_is_seeded():
    a = bench_planner.scenario(3)[0]
    b = bench_planner.scenario(3)[0]
    assert a.obstacles == b.obstacles and len(a.obstacles) == 8
