"""What ``kinoplan bench`` records about the machine beside its timings."""

import os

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
