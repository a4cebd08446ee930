"""kinoplan bench phases: the stamped build accounts for an iteration's time phase by phase
(run here as Python, whose stamps are ``time.perf_counter_ns``, so no second compile)."""

import json

import numpy as np
import pytest

from kinoplan.experiments import bench_phases

MEASURED = (
    "bound pass", "first cuts", "first lists", "parents' walk", "choose parent", "children's walk",
    "insert, rewire", "goal samples",
)  # fmt: skip


@pytest.fixture(scope="module")
def profile(tmp_path_factory):
    out = tmp_path_factory.mktemp("phases")
    return out, bench_phases.run(out, sizes=(60, 150), runs=1, rounds=2, jit="0", progress=False)


def test_every_phase_is_stamped_and_they_nest(profile):
    _, res = profile
    assert [r["tree_size"] for r in res["rows"]] == [60, 150] and res["rounds"] == 2
    assert res["ticks_per_us"] == pytest.approx(1000.0, rel=0.02)  # perf_counter_ns
    for row in res["rows"]:
        phases = row["phases_us_per_node"]
        assert set(phases) == set(bench_phases.PHASE_NAMES)
        # Each phase ran (p = 0.1 draws goal samples; both queries scan and collect lists).
        assert all(phases[name] > 0 for name in MEASURED), phases
        # The stamps nest: the phases inside an iteration add up to less than the
        # iterations (a phase counted twice would leave "loop, stamps" negative), and the
        # iterations to less than the wall time; what is left between phases is small.
        iterations = sum(phases[name] for name in MEASURED) + phases["loop, stamps"]
        assert 0 <= phases["loop, stamps"] < 0.05 * iterations
        assert phases["driver"] >= 0
        assert iterations + phases["driver"] == pytest.approx(row["us_per_node"], rel=1e-9)


def test_growth_line_and_json(profile):
    out, res = profile
    first, last = res["rows"]
    g = res["growth"]
    assert (g["from"], g["to"]) == (60, 150)
    assert g["per_node"] == pytest.approx(last["us_per_node"] / first["us_per_node"])
    prep = [sum(r["phases_us_per_node"][n] for n in bench_phases.PREPARATION) for r in (first, last)]
    assert g["without_preparation"] == pytest.approx((last["us_per_node"] - prep[1]) / (first["us_per_node"] - prep[0]))
    # k(n) = ceil(4 ln(n + 1)), averaged over the growth to 60 and to 150 nodes.
    mean_k = [np.mean(np.ceil(4.0 * np.log(np.arange(2, n + 2)))) for n in (60, 150)]
    assert g["mean_k"] == pytest.approx(mean_k[1] / mean_k[0])
    # Pair by pair too: one seed, two rounds, each growing both sizes.
    per_round = [{r: us for r, _, us in row["us_per_node_rounds"]} for row in (first, last)]
    assert sorted(per_round[0]) == sorted(per_round[1]) == [0, 1]
    assert g["per_node_paired"]["pairs"] == 2
    assert g["per_node_paired"]["median"] == pytest.approx(np.mean([per_round[1][r] / per_round[0][r] for r in (0, 1)]))
    assert json.loads((out / "phases.json").read_text()) == res


def test_the_child_refuses_an_unstamped_build():
    # This session's kernels are the ordinary build: profiling them would report zeros.
    with pytest.raises(RuntimeError, match="KINOPLAN_PHASES=1"):
        bench_phases._child((60,), (0,), progress=False)


@pytest.mark.parametrize(("suite", "module"), [("phases", "bench_phases"), ("planner", "bench_planner")])
@pytest.mark.parametrize("rounds", [None, 3])
def test_the_rounds_flag_reaches_the_suite(monkeypatch, tmp_path, suite, module, rounds):
    import importlib

    from kinoplan import cli

    got = {}
    target = importlib.import_module(f"kinoplan.experiments.{module}")
    monkeypatch.setattr(target, "run", lambda out, **kw: got.update(kw) or {})
    argv = ["bench", suite, "--out", str(tmp_path)] + ([] if rounds is None else ["--rounds", str(rounds)])
    assert cli.main(argv) == 0
    assert got["rounds"] == rounds  # None: the suite's own default
