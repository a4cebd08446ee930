"""Speed of the 60 Hz path (pytest-benchmark; it prints numbers, it asserts no times)."""

import numpy as np

import kinoplan as kp
from kinoplan.tracking import PITracker, PoseReference


def _reference():
    rng = np.random.default_rng(0)
    states = rng.normal(0.0, 2.0, (31, 4))
    times = np.cumsum(rng.uniform(0.1, 1.0, 31))
    return PoseReference(kp.Trajectory.from_states(states, times), 0.3)


def test_bench_tracker_update(benchmark):
    ref, tracker, pose = _reference(), PITracker(), np.array([0.1, 0.2, 0.3])
    cmd = benchmark(tracker.update, 5.0, pose, ref, 1 / 60)
    assert cmd.shape == (3,)


def test_bench_reference_pose(benchmark):
    ref = _reference()
    assert benchmark(ref.pose, 5.0).shape == (3,)
