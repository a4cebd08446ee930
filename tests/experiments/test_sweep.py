"""kinoplan sweep: the sweep file, the rows file, the statistics, and identical rows on every
executor, through killed workers and a killed driver."""

import csv
import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections import Counter

import numpy as np
import pytest

from kinoplan import InvalidInputError
from kinoplan.experiments import sweep as sw
from kinoplan.experiments.episode import episode
from kinoplan.experiments.executors import DaskExecutor, LocalExecutor
from kinoplan.experiments.stats import bootstrap_median_ci, wilson
from kinoplan.online.config import OnlineConfig
from kinoplan.sim import paper_config

# Short episodes (4 s of the crossing) among fast robots, so that contacts occur.
# Without event replanning and dodges the runtime is the paper's (keep or brake), so the
# `direct` rows still meet contacts and both outcomes occur.
_SHORT = {"online": {"max_time": 4.0, "event_replan": False, "evasion": False}, "sim": {"obstacle_max_speed": 2.0}}


def _config(tmp_path, seeds=2, grid=None, **head):
    """8 episodes: two planners (``direct`` meets contacts) x two tree sizes x two seeds."""
    head = {"planner": ["kinoplan", "direct"], **head}
    data = {
        "sweep": {"seeds": {"start": 10, "count": seeds}, "output": str(tmp_path / "out"), **head},
        **_SHORT,
        "grid": grid if grid is not None else {"planner.tree_size": [20, 40]},
    }
    return sw.parse_sweep(data)


def _episode_columns(row: dict) -> dict:
    """A row without the columns that measure the machine (timings, worker)."""
    return {k: v for k, v in row.items() if not sw.is_timing(k)}


def _rows_by_key(path) -> dict:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    keys = Counter(r["key"] for r in rows)
    assert max(keys.values()) == 1, f"duplicated rows: {[k for k, n in keys.items() if n > 1]}"
    store = sw.RowStore(path)
    store.close()
    return {k: _episode_columns(r) for k, r in store.rows.items()}


def _assert_same_rows(got: dict, reference: dict) -> None:
    """Every reference row present with identical episode columns; the differences named if not."""
    assert sorted(got) == sorted(reference)
    diff = {
        k: {
            c: (reference[k].get(c), got[k].get(c))
            for c in {*got[k], *reference[k]}
            if got[k].get(c) != reference[k].get(c)
        }
        for k in reference
    }
    assert not any(diff.values()), {k: d for k, d in diff.items() if d}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Every row of the standard small sweep, computed in this process, one after another."""
    cfg = _config(tmp_path_factory.mktemp("ref"))
    return {row["key"]: _episode_columns(row) for row in (sw.run_one(s, seed) for s, seed in cfg.tasks())}


# --------------------------------------------------------------------------- the sweep file


def test_grid_times_list_times_planners(tmp_path):
    cfg = sw.parse_sweep(
        {
            "sweep": {"seeds": [1, 5], "planner": ["kinoplan", "sampling"], "output": str(tmp_path)},
            "online": {"max_time": 5.0},
            "grid": {"planner.tree_size": [30, 75, 150], "online.f_plan": [3, 10]},
            "list": [{"sim.obstacle_max_speed": 1.0}, {"sim.obstacle_max_speed": 2.0}],
        }
    )
    assert len(cfg.points) == 2 * 3 * 2 * 2 and len(cfg.tasks()) == 48
    assert cfg.swept == ("planner", "online.f_plan", "planner.tree_size", "sim.obstacle_max_speed")
    assert all(p["online.max_time"] == 5.0 for p in cfg.points)  # the base applies everywhere
    assert len({sw.settings_hash(p) for p in cfg.points}) == 24
    assert cfg.rows_path == tmp_path / "rows.csv"


def test_dotted_and_nested_keys_are_the_same_setting(tmp_path):
    head = {"seeds": {"start": 0, "count": 2}, "output": str(tmp_path)}
    dotted = sw.parse_sweep({"sweep": head, "grid": {"planner.tree_size": [30, 75]}})
    nested = sw.parse_sweep({"sweep": head, "grid": {"planner": {"tree_size": [30, 75]}}})
    assert dotted.points == nested.points and dotted.tasks() == nested.tasks()


def test_hash_ignores_key_order_and_separates_settings():
    a = {"planner": "kinoplan", "planner.tree_size": 75, "online.f_plan": 3}
    b = {"online.f_plan": 3, "planner.tree_size": 75, "planner": "kinoplan"}
    assert sw.row_key(a, 4) == sw.row_key(b, 4) != sw.row_key(a, 5)
    assert sw.settings_hash(a) != sw.settings_hash({**a, "planner.tree_size": 76})


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"grid": {"planner.tree_sise": [1]}}, r"\[grid\]: unknown settings \['planner.tree_sise'\]"),
        ({"grid": {"robot.speed": [1]}}, r"unknown settings \['robot.speed'\]"),
        ({"list": [{"sim.n_obstacle": 3}]}, r"\[\[list\]\] entry 1: unknown settings \['sim.n_obstacle'\]"),
        ({"online": {"f_plann": 3}}, r"base sections: unknown settings \['online.f_plann'\]"),
        ({"grid": {"online.clock": ["wall"]}}, "cannot be swept.*online.clock"),
        ({"grid": {"planner.tree_size": []}}, "expected a non-empty list of values, got"),
        (
            {"grid": {"planner.tree_size": [75, 0]}},
            r"settings \{.*'planner.tree_size': 0\}: tree_size: expected an integer >= 1, got 0",
        ),
        ({"grid": {"online.f_plan": [3, -1]}}, "f_plan: expected a finite number > 0"),
        ({"sweep": {"seeds": [1], "preset": "fast"}}, r"preset: expected one of \['default', 'paper'\]"),
        ({"grids": {}}, r"unknown sections \['grids'\]"),
        ({"sweep": {"seeds": [1], "workers": 3}}, r"\[sweep\]: unknown keys \['workers'\]"),
        ({"sweep": {"seeds": {"start": 0}}}, r"\[sweep\] seeds: expected \{start = int, count = int >= 1\}"),
        ({"sweep": {"seeds": [1, 1]}}, "expected distinct seeds"),
        ({"sweep": {"seeds": [1], "planner": "teleport"}}, r"planner: expected labels among .*got \['teleport'\]"),
        ({"sweep": {"seeds": [1], "format": "parquet"}}, r"format: expected one of \['csv', 'jsonl'\], got 'parquet'"),
        ({"sweep": {"planner": "kinoplan"}}, "seeds: expected"),
        ({}, "expected a .sweep. section"),
    ],
)
def test_bad_sweep_files_are_refused_naming_the_problem(data, match):
    if data and "sweep" not in data:
        data = {"sweep": {"seeds": [1]}, **data}
    with pytest.raises(InvalidInputError, match=match):
        sw.parse_sweep(data)


def test_load_sweep_reads_toml_and_names_a_missing_file(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nseeds = [3, 4]\n[grid]\n"online.f_plan" = [3, 10]\n')
    cfg = sw.load_sweep(path, output=tmp_path / "o")
    assert cfg.seeds == (3, 4) and cfg.output == tmp_path / "o" and cfg.swept == ("online.f_plan",)
    with pytest.raises(InvalidInputError, match="missing path"):
        sw.load_sweep(tmp_path / "nope.toml")


# --------------------------------------------------------------------------- one episode


def test_run_one_is_the_episode_with_those_settings():
    settings = {"planner": "kinoplan", "planner.tree_size": 30, "online.max_time": 3.0, "sim.n_obstacles": 3}
    row = sw.run_one(settings, 7)
    direct = episode(
        seed=7,
        tree_size=30,
        n_obstacles=3,
        sections={"online": OnlineConfig(max_time=3.0), "sim": paper_config(n_obstacles=3)},
    ).metrics
    assert row["key"] == sw.row_key(settings, 7) and row["seed"] == 7 and row["planner.tree_size"] == 30
    assert row["episode_time"] == direct["episode_time"] == 3.0
    for name in ("collisions", "min_clearance", "replans", "path_length", "final_distance_to_goal"):
        assert row[name] == direct[name], name
    assert row["fallbacks.brake"] == direct["fallbacks"]["brake"]
    assert row["planner_metric"] == "kinoplan"  # the back end's own name, beside the label


def test_presets_set_the_base_and_settings_refine_it():
    paper = sw._configs({"planner": "kinoplan", "preset": "paper", "planner.tree_size": 30})
    assert paper["online"] == OnlineConfig.paper()
    assert paper["planner"] == dataclasses.replace(OnlineConfig.paper().planner, tree_size=30)
    default = sw._configs({"planner": "kinoplan", "online.f_plan": 5.0})
    assert default["online"] == OnlineConfig(f_plan=5.0) and default["planner"] == OnlineConfig().planner
    assert "tracker" not in default  # the episode keeps its own tracker unless one is set
    tracker = sw._configs({"planner": "kinoplan", "tracker.max_rate": 2.0})["tracker"]
    assert tracker == dataclasses.replace(OnlineConfig().tracker, max_rate=2.0)


def test_settings_reach_the_episode():
    base = {"planner": "kinoplan", "online.max_time": 2.0}
    empty = sw.run_one({**base, "sim.n_obstacles": 0}, 1)
    assert empty["min_clearance"] == math.inf and empty["collisions"] == 0
    slow = sw.run_one({**base, "online.f_plan": 1.0, "online.plan_latency": 0.1}, 1)
    fast = sw.run_one({**base, "online.f_plan": 10.0, "online.plan_latency": 0.05}, 1)
    assert slow["replans"] < fast["replans"]
    paper = sw.run_one({"planner": "paper", "online.max_time": 2.0}, 1)
    preset = sw.run_one({"planner": "kinoplan", "preset": "paper", "online.max_time": 2.0}, 1)
    assert paper["replans"] == preset["replans"] and paper["path_length"] == preset["path_length"]


# --------------------------------------------------------------------------- the rows file


def test_store_resumes_drops_a_cut_line_and_never_duplicates(tmp_path):
    path = tmp_path / "rows.csv"
    with sw.RowStore(path) as store:
        assert store.append({"key": "a-1", "seed": 1, "x": 0.1, "ok": True, "none": None})
        assert not store.append({"key": "a-1", "seed": 1, "x": 9.9})
        assert store.append({"key": "a-2", "seed": 2, "x": 1 / 3, "ok": False, "none": None, "late": 4})
    with open(path, "a") as f:
        f.write("a-3,3,0.5,tr")  # a line cut off by a kill
    with sw.RowStore(path) as store:
        assert store.done == {"a-1", "a-2"}
        assert store.rows["a-2"] == {"key": "a-2", "seed": 2, "x": 1 / 3, "ok": False, "none": None, "late": 4}
        assert store.rows["a-1"]["late"] is None  # the column came later
        assert store.append({"key": "a-3", "seed": 3, "x": 0.5, "ok": True, "none": None, "late": 1})
    lines = path.read_text().splitlines()
    assert lines[0] == "key,seed,x,ok,none,late" and len(lines) == 4
    assert [line.split(",")[0] for line in lines[1:]] == ["a-1", "a-2", "a-3"]


def test_store_keeps_digit_only_hashes_as_text_and_jsonl_round_trips(tmp_path):
    with sw.RowStore(tmp_path / "rows.csv") as store:
        store.append({"key": "123456789012-4", "settings_hash": "123456789012", "seed": 4})
    with sw.RowStore(tmp_path / "rows.csv") as store:
        assert store.rows["123456789012-4"]["settings_hash"] == "123456789012"
    row = {"key": "k-1", "seed": 1, "v": [1, 2], "inf": math.inf}
    with sw.RowStore(tmp_path / "rows.jsonl", "jsonl") as store:
        store.append(row)
    with sw.RowStore(tmp_path / "rows.jsonl", "jsonl") as store:
        assert store.rows == {"k-1": row}


def test_store_refuses_a_second_writer(tmp_path):
    with sw.RowStore(tmp_path / "rows.csv"), pytest.raises(InvalidInputError, match="another sweep"):
        sw.RowStore(tmp_path / "rows.csv")


# --------------------------------------------------------------------------- statistics


def test_sweep_intervals_are_wilson_and_bootstrap():
    # The Wilson interval of the sweep's contact rates against Newcombe (1998), Table I
    # (score method without continuity correction).
    assert np.allclose(wilson(81, 263), (0.2553, 0.3662), atol=1e-4)
    assert np.allclose(wilson(15, 148), (0.0624, 0.1605), atol=1e-4)
    assert np.allclose(wilson(0, 20), (0.0, 0.1611), atol=1e-4)
    assert np.allclose(wilson(1, 29), (0.0061, 0.1718), atol=1e-4)
    values = np.random.default_rng(3).exponential(10.0, size=60)
    lo, hi = bootstrap_median_ci(values)
    assert lo < np.median(values) < hi and (lo, hi) == bootstrap_median_ci(values)


def test_summary_counts_contacts_and_time_to_goal(tmp_path):
    cfg = _config(tmp_path, planner="kinoplan", grid={"planner.tree_size": [30, 75]})
    h30, h75 = (sw.settings_hash(p) for p in cfg.points)
    rows = [
        {"settings_hash": h30, "planner.tree_size": 30, "collisions": 1, "reached_goal": True, "time_to_goal": 9.0},
        {"settings_hash": h30, "planner.tree_size": 30, "collisions": 0, "reached_goal": True, "time_to_goal": 11.0},
        {"settings_hash": h75, "planner.tree_size": 75, "collisions": 0, "reached_goal": False, "time_to_goal": None},
    ]
    s = sw.summarise(rows, cfg)
    g30, g75 = s["by_setting"]["planner.tree_size"]
    assert (g30["value"], g30["episodes"], g30["contact_rate"], g30["success_rate"]) == (30, 2, 0.5, 0.5)
    assert g30["time_to_goal_median"] == 10.0 and g30["contact_rate_ci95"] == list(wilson(1, 2))
    assert g75["reached_rate"] == 0.0 and g75["time_to_goal_median"] is None
    assert [p["settings"] for p in s["points"]] == [{"planner.tree_size": 30}, {"planner.tree_size": 75}]
    assert s["split"] == {}  # one swept setting: nothing to split it by
    two = _config(tmp_path, planner=["kinoplan", "direct"], grid={"planner.tree_size": [30, 75]})
    for r, label in zip(rows, ["kinoplan", "direct", "direct"], strict=True):
        r["planner"] = label
    split = sw.summarise(rows, two)["split"]
    assert split["planner.tree_size"]["by"] == "planner"
    by_planner = {x["value"]: x["groups"] for x in split["planner.tree_size"]["series"]}
    assert [(g["value"], g["episodes"]) for g in by_planner["direct"]] == [(30, 1), (75, 1)]
    assert [(g["value"], g["contact_rate"]) for g in by_planner["kinoplan"]] == [(30, 1.0)]


# --------------------------------------------------------------------------- identical on every executor


@pytest.mark.parametrize("workers", [1, 2])
def test_local_executor_gives_the_reference_rows(tmp_path, reference, workers):
    cfg = _config(tmp_path)
    summary = sw.run(cfg, workers=workers, progress=False, plots=False)
    _assert_same_rows(_rows_by_key(cfg.rows_path), reference)
    assert summary["episodes"] == len(reference) == 8
    assert {r["collisions"] > 0 for r in reference.values()} == {True, False}  # both outcomes occur
    assert (cfg.output / "summary.md").exists()


def test_dask_cluster_gives_the_reference_rows(tmp_path, reference, dask_cluster):
    cfg = _config(tmp_path)
    with DaskExecutor(dask_cluster.address, initializer=sw._warm) as ex:
        sw.run(cfg, executor=ex, progress=False, plots=False)
    _assert_same_rows(_rows_by_key(cfg.rows_path), reference)
    with sw.RowStore(cfg.rows_path) as store:
        workers = {r["worker"] for r in store.rows.values()}
    assert len(workers) == 2  # both Dask workers ran episodes


# --------------------------------------------------------------------------- faults


def _kill_when_rows(cfg, executor, kill, min_rows=2):
    """Run the sweep in a thread; once ``min_rows`` rows are in the file, call ``kill()``."""
    errors = []

    def go():
        try:
            sw.run(cfg, executor=executor, progress=False, plots=False)
        except BaseException as exc:  # re-raised in the test below
            errors.append(exc)

    thread = threading.Thread(target=go)
    thread.start()
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and thread.is_alive():
        if cfg.rows_path.exists() and len(cfg.rows_path.read_text().splitlines()) >= 1 + min_rows:
            break
        time.sleep(0.01)
    assert thread.is_alive(), "the sweep ended before a worker could be killed"
    kill()
    thread.join(timeout=300)
    assert not errors, errors


def test_local_worker_killed_mid_sweep_loses_and_duplicates_nothing(tmp_path, reference):
    cfg = _config(tmp_path)
    with LocalExecutor(2, initializer=sw._warm) as ex:
        _kill_when_rows(cfg, ex, lambda: os.kill(ex.pids()[0], signal.SIGKILL))
        assert ex.restarts >= 1  # the killed worker held a task that was run again
    _assert_same_rows(_rows_by_key(cfg.rows_path), reference)


def test_dask_worker_killed_mid_sweep_loses_and_duplicates_nothing(tmp_path, reference, own_dask_cluster):
    cfg = _config(tmp_path)
    victim = own_dask_cluster.workers[0]
    with DaskExecutor(own_dask_cluster.address, initializer=sw._warm) as ex:
        _kill_when_rows(cfg, ex, lambda: victim.send_signal(signal.SIGKILL))
    assert victim.wait(timeout=10) == -signal.SIGKILL
    _assert_same_rows(_rows_by_key(cfg.rows_path), reference)


def test_cli_resumes_a_killed_sweep_with_every_row_once(tmp_path, reference):
    cfg = _config(tmp_path)
    toml = tmp_path / "sweep.toml"
    toml.write_text(
        '[sweep]\nseeds = { start = 10, count = 2 }\nplanner = ["kinoplan", "direct"]\n'
        f"output = {json.dumps(str(cfg.output))}\n"
        "[online]\nmax_time = 4.0\nevent_replan = false\nevasion = false\n[sim]\nobstacle_max_speed = 2.0\n"
        '[grid]\n"planner.tree_size" = [20, 40]\n'
    )
    cmd = [sys.executable, "-m", "kinoplan", "sweep", "--config", str(toml), "--workers", "1"]
    first = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and first.poll() is None:
        if cfg.rows_path.exists() and len(cfg.rows_path.read_text().splitlines()) >= 3:
            break
        time.sleep(0.01)
    assert first.poll() is None, first.communicate()
    first.send_signal(signal.SIGKILL)  # the driver itself dies; its worker goes with it
    first.communicate()
    partial = len(cfg.rows_path.read_text().splitlines()) - 1
    assert 2 <= partial < 8
    second = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert second.returncode == 0, second.stderr
    assert f"{partial}/8" in second.stderr  # the bar starts from the rows already done
    _assert_same_rows(_rows_by_key(cfg.rows_path), reference)
    assert (cfg.output / "sweep.png").stat().st_size > 10_000
    assert "By planner.tree_size" in (cfg.output / "summary.md").read_text()
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)  # nothing left to run
    assert again.returncode == 0 and "8/8" in again.stderr
    _assert_same_rows(_rows_by_key(cfg.rows_path), reference)


def test_cli_refuses_an_unknown_setting(tmp_path):
    toml = tmp_path / "bad.toml"
    toml.write_text('[sweep]\nseeds = [1]\n[grid]\n"planner.tree_sise" = [30]\n')
    out = subprocess.run(
        [sys.executable, "-m", "kinoplan", "sweep", "--config", str(toml)], capture_output=True, text=True
    )
    assert out.returncode == 2 and "unknown settings ['planner.tree_sise']" in out.stderr
