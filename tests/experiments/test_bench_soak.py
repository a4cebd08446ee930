"""The soak benchmark (``kinoplan bench soak``) runs and reports RSS samples; it measures
memory over many plans and never passes or fails on the numbers."""

import json

from kinoplan.experiments import bench_soak


def test_soak_reports_rss_samples(tmp_path):
    res = bench_soak.run(tmp_path, plans=20, progress=False)
    saved = json.loads((tmp_path / "bench_soak.json").read_text())
    assert saved["plans"] == 20 == sum(res["statuses"].values())
    assert [s["plans"] for s in saved["rss_mb"]] == [0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20]
    assert all(s["rss_mb"] > 0 for s in saved["rss_mb"])
    assert bench_soak.rss_mb() > 0
