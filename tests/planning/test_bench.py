"""The planner benchmark runs end to end in its quick form and writes what it promises."""

import json
from types import SimpleNamespace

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
    # Every scaling plan (one seed, two rounds) comes with the speed reference timed before it.
    assert all(len(r["reference_ms"]) == 2 and r["plan_per_reference"] > 0 for r in saved["scaling"])
    reference = saved["speed_reference"]
    assert 0 < reference["ms_min"] <= reference["ms_median"] <= reference["ms_max"]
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


def test_scaling_rows_keep_each_seeds_fastest_round_with_the_sizes_interleaved(monkeypatch):
    # The same method at every size: each round plans every size in turn (so a drift of
    # the machine's speed reaches all sizes alike), and each seed keeps its fastest round.
    calls = []
    times = iter([5.0, 50.0, 7.0, 70.0, 4.0, 60.0, 6.0, 40.0])  # round 0: seeds 0, 1; round 1

    def fake_plan(seed, cfg):
        calls.append((seed, cfg.tree_size))
        return SimpleNamespace(stats=SimpleNamespace(compute_time_ms=next(times), exact_solves=3 * cfg.tree_size))

    monkeypatch.setattr(bench_planner, "_plan", fake_plan)
    references = iter([0.001, 0.002, 0.001, 0.002, 0.002, 0.004, 0.001, 0.002])  # [s], one before each plan
    monkeypatch.setattr(bench_planner, "speed_reference", lambda: next(references))
    bar = SimpleNamespace(update=lambda *a: None)
    rows = bench_planner._scaling([10, 100], 2, bar, rounds=2)
    assert calls == [(1000, 10), (1000, 100), (1001, 10), (1001, 100)] * 2
    # Per seed the fastest round: size 10 -> 4 and 6 (median 5), size 100 -> 50 and 40 (45).
    assert [r["time_ms_median"] for r in rows] == [5.0, 45.0]
    assert [r["solves_per_node"] for r in rows] == [3.0, 3.0]
    # Every plan is kept by round and seed, and the growth between sizes is also taken
    # pair by pair (one seed's two sizes in one round), not only between each size's
    # fastest plans: here the pairs grow x1, x1, x1.5 and x2/3 per node (median 1), the
    # fastest plans x0.9.
    assert sorted(rows[0]["us_per_node_rounds"]) == [[0, 0, 500.0], [0, 1, 700.0], [1, 0, 400.0], [1, 1, 600.0]]
    growth = bench_planner.scaling_growth(rows, 10, 100)
    assert growth["fastest"] == pytest.approx(0.9)
    assert growth["paired"]["pairs"] == 4
    assert growth["paired"]["median"] == pytest.approx(1.0)
    assert (growth["paired"]["q1"], growth["paired"]["q3"]) == pytest.approx((11 / 12, 1.125))
    assert bench_planner.scaling_growth(rows, 10, 1000) is None
    # Each plan over the speed reference timed just before it (ms over ms), the median
    # over all plans of a size: size 10 -> 5/1, 7/1, 4/2, 6/1; size 100 -> 50/2, 70/2, 60/4, 40/2.
    assert [r["plan_per_reference"] for r in rows] == [5.5, 22.5]
    assert sorted(rows[1]["reference_ms"]) == [2.0, 2.0, 2.0, 4.0]
    summary = bench_planner.reference_summary(rows)
    assert summary == {"solves": 2048, "ms_median": 2.0, "ms_min": 1.0, "ms_max": 4.0, "spread": 4.0}
    assert bench_planner.reference_summary([]) is None


def test_paired_growth_pairs_only_plans_of_one_round_and_seed():
    # Round 0 ran slow for both sizes, round 1 fast: each pair grows x2, while pairing
    # one round's small plan with the other's large one would give x2/3 or x6.
    rows = [
        {"tree_size": 10, "us_per_node_rounds": [[0, 7, 3.0], [1, 7, 1.0], [2, 7, 5.0]]},
        {"tree_size": 100, "us_per_node_rounds": [[0, 7, 6.0], [1, 7, 2.0]]},
    ]
    got = bench_planner.paired_growth(rows, 10, 100)
    assert got == {"median": 2.0, "q1": 2.0, "q3": 2.0, "pairs": 2}  # round 2 has no large plan
    assert bench_planner.paired_growth(rows[:1], 10, 100) is None
