"""``kinoplan bench sweep``: the figures it prints and writes are the paired medians of its runs."""

from kinoplan.experiments import bench_sweep as bs


class _FakeExecutor:
    def __init__(self, workers):
        self.workers = workers


def _run(label, workers, rates):
    r = bs._Run(label, _FakeExecutor(workers))
    r.runs = [
        {
            "episodes_per_s": rate,
            "wall_s": 16 / rate,
            "utilisation": 0.99,
            "worker_cpu_s_per_episode": 1.5,
            "driver_cpu_ms_per_episode": 2.0,
            "workers_used": workers,
        }
        for rate in rates
    ]
    return r


def test_ratios_are_paired_within_a_round_then_the_median():
    runs = [
        _run("local", 1, [1.0, 0.5, 1.0]),
        _run("local", 2, [1.9, 1.0, 2.0]),  # per round: 1.9, 2.0, 2.0
        _run("dask", 1, [1.0, 1.0, 0.5]),
        _run("dask", 2, [1.8, 1.9, 0.95]),  # per round: 1.8, 1.9, 1.9
    ]
    out = bs._summarise(runs, {"local": 0.2, "dask": 1.1})
    assert out["local"]["two_over_one"] == {"median": 2.0, "min": 1.9, "max": 2.0}
    assert out["dask"]["two_over_one"] == {"median": 1.9, "min": 1.8, "max": 1.9}
    # Unpaired medians would give 1.9 / 1.0; a drifting machine cancels out within a round.
    assert out["dask"]["2_workers"]["episodes_per_s"]["median"] == 1.8
    dask_over_local = out["dask_over_local_2_workers"]
    assert dask_over_local["min"] == 0.95 / 2.0 and dask_over_local["max"] == 1.9
    assert out["dask"]["dispatch_ms_per_task"] == 1.1


def test_printed_summary_names_episodes_workers_ratio_and_dispatch(capsys):
    runs = [_run("local", 1, [1.0]), _run("local", 2, [1.9]), _run("dask", 1, [1.0]), _run("dask", 2, [1.85])]
    results = {"cpu_count": 2, **bs._summarise(runs, {"local": 0.2, "dask": 1.1})}
    bs._print(results, episodes=16, rounds=1, trivial=1000)
    text = capsys.readouterr().out
    assert "bench sweep: 16 episodes a run, 1 rounds, 2 cores" in text
    assert "dask, 2 worker(s): 1.850 [1.850-1.850] episodes/s" in text
    assert "dask: two workers / one = 1.85x [1.85-1.85]" in text
    assert "dask: dispatch overhead 1.100 ms per task (1000 trivial tasks)" in text
    assert "dask / local, two workers: 0.97x" in text


def _worker_settings(dask_worker):
    import dask

    return (
        dask.config.get("distributed.worker.profile.enabled"),
        "profile" in dask_worker.periodic_callbacks,
        dask_worker.periodic_callbacks["tick"].callback_time,
    )


def test_the_benchmarks_local_cluster_reaches_its_workers_lean(dask_installed):
    from distributed import Client

    from kinoplan.experiments.executors import LEAN_DASK_CONFIG

    cluster = bs.local_cluster(1)
    try:
        with Client(cluster, set_as_default=False) as client:
            assert client.nthreads() and set(client.nthreads().values()) == {1}  # one thread per worker
            [(enabled, profiling, tick_ms)] = client.run(_worker_settings).values()
    finally:
        cluster.close()
    assert LEAN_DASK_CONFIG["distributed.worker.profile.enabled"] is False
    assert (enabled, profiling, tick_ms) == (False, False, 1000.0)  # the defaults: True, True, 20 ms
