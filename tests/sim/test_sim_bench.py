"""Speed of a simulator tick with the paper's 8 robots (pytest-benchmark; no timed asserts)."""

import numpy as np

from kinoplan.sim import paper_scenario


def test_bench_sim_step(benchmark):
    sim = paper_scenario(0)
    command = np.array([1.0, 0.2, 0.1])
    benchmark(sim.step, command)
    assert sim.steps >= 1
