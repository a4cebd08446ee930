"""bench online runs on the shared executors: local processes by default, a Dask cluster
with ``scheduler``, the same episodes either way."""

import json

from kinoplan.experiments import bench_online


def _episodes(out):
    rows = json.loads((out / "online_episodes.json").read_text())
    return [{k: v for k, v in r.items() if not k.endswith("_ms")} for r in rows]  # wall-clock timings


def test_bench_online_same_episodes_locally_and_on_dask(tmp_path, dask_cluster):
    kwargs = {"episodes": 1, "seed": 5, "planners": ("direct", "kinoplan"), "progress": False, "plots": False}
    local = bench_online.run(tmp_path / "local", workers=2, **kwargs)
    bench_online.run(tmp_path / "dask", scheduler=dask_cluster.address, **kwargs)
    assert [r["planner"] for r in local] == ["direct", "kinoplan"] and local[0]["episodes"] == 1
    assert _episodes(tmp_path / "local") == _episodes(tmp_path / "dask")
    assert [(e["planner"], e["seed"]) for e in _episodes(tmp_path / "local")] == [("direct", 5), ("kinoplan", 5)]
