"""What ``kinoplan bench`` records about the machine beside its timings."""

import os

import numpy as np

from kinoplan.dynamics.double_integrator import solve_tau
from kinoplan.experiments import bench
from kinoplan.experiments.bench import describe_machine, machine

X86 = """processor	: 0
vendor_id	: AuthenticAMD
cpu family	: 23
model name	: AMD EPYC
cpu MHz		: 1996.248
flags		: fpu sse sse2 ssse3 sse4_1 sse4_2 avx fma avx2 sha_ni

processor	: 1
model name	: another core
flags		: fpu
"""

ARM = """processor	: 0
BogoMIPS	: 50.00
Features	: fp asimd evtstrm aes crc32 atomics
CPU implementer	: 0x41
"""


def test_the_first_processor_of_an_x86_cpuinfo_names_the_model_and_its_vector_sets():
    info = machine(X86)
    assert info["cpu"] == "AMD EPYC"
    assert info["cpu_family"] == "23"
    assert info["cpu_mhz"] == 1996.248
    assert info["simd"] == ["sse4_2", "avx", "avx2", "fma"]  # the first processor's, in a fixed order
    assert info["logical_cores"] == os.cpu_count()
    line = describe_machine(info)
    assert "AMD EPYC at 1996 MHz" in line and "vector: sse4_2 avx avx2 fma" in line


def test_an_arm_cpuinfo_lists_its_features_and_no_model_falls_back_to_platform():
    info = machine(ARM)
    assert info["simd"] == ["asimd"]
    assert info["cpu"]  # platform's answer, never empty
    assert info["cpu_mhz"] is None
    assert "MHz" not in describe_machine(info)


def test_without_cpuinfo_or_with_an_unreadable_clock_the_record_is_still_complete():
    info = machine("")
    assert info["simd"] == [] and "none listed" in describe_machine(info)
    assert {"python", "numpy", "numba", "arch"} <= set(info)
    assert machine("model name\t: X\ncpu MHz\t\t: unknown\n")["cpu_mhz"] is None


def test_the_speed_reference_solves_its_fixed_pairs_exactly():
    pairs = bench.reference_pairs()
    assert pairs.shape == (bench.REFERENCE_SOLVES, 8) and not pairs.flags.writeable
    assert np.all(np.abs(pairs[:, [0, 4]]) <= 9.0) and np.all(np.abs(pairs[:, [1, 5]]) <= 6.0)
    assert np.all(np.hypot(pairs[:, 2], pairs[:, 3]) <= 3.0) and np.all(np.hypot(pairs[:, 6], pairs[:, 7]) <= 3.0)
    out = np.zeros(len(pairs))
    bench.reference_costs_into(pairs, bench.REFERENCE_R, out)
    # The compiled workload is the planner's exact solve: the same costs as the numpy path.
    np.testing.assert_allclose(out, solve_tau(pairs[:, :4], pairs[:, 4:], bench.REFERENCE_R)[1], rtol=1e-12)
    assert np.all(out > 0.0)


def test_the_speed_reference_keeps_its_fastest_run(monkeypatch):
    runs = []
    clock = iter([0.0, 3.0, 10.0, 11.0, 20.0, 22.0])  # runs of 3, 1 and 2 s
    monkeypatch.setattr(bench, "reference_costs_into", lambda pairs, r, out: runs.append(len(pairs)))
    monkeypatch.setattr(bench.time, "perf_counter", lambda: next(clock))
    assert bench.speed_reference(repeats=3) == 1.0
    assert runs == [bench.REFERENCE_SOLVES] * 3
