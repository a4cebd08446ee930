"""PoseReference, ConstantHeading, wrap_angle, and refusal of bad input in tracking."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tracking_helpers import LinearHeading, WavyHeading

import kinoplan as kp
from kinoplan.tracking import (
    ConstantHeading,
    HeadingProfile,
    PITracker,
    PoseReference,
    TrackerConfig,
    TrackingReference,
    liu_gains,
    wrap_angle,
)


def _chain(seed=0, n=6, t0=1.5):
    rng = np.random.default_rng(seed)
    states = rng.normal(0, 2, (n + 1, 4))
    times = t0 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 2.0, n))])
    return kp.Trajectory.from_states(states, times)


def test_scalar_fast_path_equals_the_trajectory_and_the_vectorised_path():
    traj = _chain()
    heading = WavyHeading(0.7, 1.3, -0.4)
    ref = PoseReference(traj, heading, heading_t0=0.5)
    rng = np.random.default_rng(1)
    times = np.concatenate([traj.knots, rng.uniform(traj.t0 - 2, traj.t_end + 2, 200), [traj.t0 - 5, traj.t_end + 5]])
    pose_v, vel_v = ref.pose(times), ref.velocity(times)
    state = traj.state(times)
    np.testing.assert_allclose(pose_v[:, :2], state[:, :2], atol=1e-12)
    np.testing.assert_allclose(vel_v[:, :2], state[:, 2:], atol=1e-12)
    np.testing.assert_allclose(pose_v[:, 2], heading.angle(times - 0.5), atol=1e-12)
    np.testing.assert_allclose(vel_v[:, 2], heading.rate(times - 0.5), atol=1e-12)
    for k, t in enumerate(times):
        for scalar in (float(t), np.float64(t), np.array(t)):
            np.testing.assert_allclose(ref.pose(scalar), pose_v[k], atol=1e-12)
            np.testing.assert_allclose(ref.velocity(scalar), vel_v[k], atol=1e-12)


@pytest.mark.parametrize("shape", [(), (7,), (3, 4)])
@pytest.mark.parametrize("heading", [0.3, LinearHeading(0.1, 0.2)])
def test_shapes(shape, heading):
    ref = PoseReference(_chain(), heading)
    t = np.full(shape, 2.0)
    assert ref.pose(t).shape == (*shape, 3)
    assert ref.velocity(t).shape == (*shape, 3)


def test_heading_time_defaults_to_the_trajectory_start_and_constant_heading():
    traj = _chain(t0=4.0)
    ref = PoseReference(traj, LinearHeading(1.0, 0.5))
    assert ref.heading_t0 == 4.0
    assert ref.pose(5.0)[2] == pytest.approx(1.5)
    const = PoseReference(traj, -2.0)
    assert isinstance(const.heading, ConstantHeading)
    assert const.pose(5.0)[2] == -2.0 and const.velocity(5.0)[2] == 0.0
    assert const.t0 == traj.t0 and const.t_end == traj.t_end


def test_t_end_covers_a_longer_rotation():
    rotation = pytest.importorskip("kinoplan.dynamics.rotation")
    prof = rotation.rotation_profile(0.0, 0.0, 3.0, max_rate=0.75, max_accel=0.75)
    traj = kp.Trajectory.hold([0.0, 0.0, 0.0, 0.0], t0=1.0, duration=0.5)
    ref = PoseReference(traj, prof)
    assert ref.t_end == pytest.approx(1.0 + prof.duration)
    assert isinstance(prof, HeadingProfile)


def test_hold_stands_still():
    ref = PoseReference.hold([1.0, 2.0, 3.0], t0=2.0)
    np.testing.assert_array_equal(ref.pose(10.0), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(ref.velocity(0.0), [0.0, 0.0, 0.0])
    assert isinstance(ref, TrackingReference)


@given(st.floats(-1e3, 1e3, allow_nan=False))
@settings(max_examples=500, deadline=None)
def test_wrap_angle_lands_in_the_half_open_interval_on_the_same_branch(theta):
    w = wrap_angle(theta)
    assert -math.pi < w <= math.pi
    assert math.isclose(math.cos(w), math.cos(theta), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(theta), abs_tol=1e-9)
    assert float(wrap_angle(np.array([theta]))[0]) == pytest.approx(w, abs=1e-12)


def test_wrap_angle_edges():
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(0.0) == 0.0
    assert wrap_angle(np.zeros((2, 3))).shape == (2, 3)


# -- bad input ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"a_p": -1.0}, "a_p"),
        ({"a_p": 0.0}, "a_p"),
        ({"a_p": (1.0, 2.0)}, "a_p"),
        ({"a_p": "fast"}, "a_p"),
        ({"a_i": -0.5}, "a_i"),
        ({"a_i": (1.0, np.nan, 1.0)}, "a_i"),
        ({"max_speed": 0.0}, "max_speed"),
        ({"max_speed": -3.0}, "max_speed"),
        ({"max_rate": np.nan}, "max_rate"),
        ({"anti_windup": "clamp"}, "anti_windup"),
        ({"back_calculation_gain": -1.0}, "back_calculation_gain"),
        ({"feedforward_lookahead": -0.1}, "feedforward_lookahead"),
        ({"feedforward_lookahead": math.inf}, "feedforward_lookahead"),
    ],
)
def test_bad_config_is_refused_by_name(kwargs, name):
    with pytest.raises(kp.InvalidInputError, match=name):
        TrackerConfig(**kwargs)


def test_scalar_gains_broadcast_to_the_three_axes():
    assert TrackerConfig(a_p=2.0, a_i=4).a_p == (2.0, 2.0, 2.0)
    assert TrackerConfig(a_p=2.0, a_i=4).a_i == (4.0, 4.0, 4.0)


def test_bad_update_input_is_refused_by_name():
    ref = PoseReference(_chain(), 0.0)
    tracker = PITracker()
    cases = [
        (dict(t=math.nan, measured_pose=[0, 0, 0], reference=ref, dt=0.1), "t"),
        (dict(t="now", measured_pose=[0, 0, 0], reference=ref, dt=0.1), "t"),
        (dict(t=0.0, measured_pose=[0, 0], reference=ref, dt=0.1), "measured_pose"),
        (dict(t=0.0, measured_pose=[0, 0, np.inf], reference=ref, dt=0.1), "measured_pose"),
        (dict(t=0.0, measured_pose=[0, 0, 0], reference=ref, dt=-0.1), "dt"),
        (dict(t=0.0, measured_pose=[0, 0, 0], reference=ref, dt=math.nan), "dt"),
        (dict(t=0.0, measured_pose=[0, 0, 0], reference=object(), dt=0.1), "reference"),
        (dict(t=0.0, measured_pose=[0, 0, 0], reference=_chain(), dt=0.1), "reference"),
    ]
    for kwargs, name in cases:
        with pytest.raises(kp.InvalidInputError, match=name):
            tracker.update(**kwargs)
    np.testing.assert_array_equal(tracker.integral, np.zeros(3))  # refused calls change nothing


def test_time_going_backwards_without_dt_is_refused():
    ref = PoseReference(_chain(), 0.0)
    tracker = PITracker()
    tracker.update(2.0, [0, 0, 0], ref)
    with pytest.raises(kp.InvalidInputError, match="t: expected a time >= the previous"):
        tracker.update(1.0, [0, 0, 0], ref)


def test_a_reference_returning_nan_is_refused():
    class Broken:
        def pose(self, t):
            return np.array([0.0, np.nan, 0.0])

        def velocity(self, t):
            return np.zeros(3)

    tracker = PITracker()
    with pytest.raises(kp.InvalidInputError, match="reference"):
        tracker.update(0.0, [0, 0, 0], Broken(), 0.1)
    np.testing.assert_array_equal(tracker.last_error, np.zeros(3))

    class Short(Broken):
        def pose(self, t):
            return np.zeros(2)

    with pytest.raises(kp.InvalidInputError, match="reference: expected pose"):
        tracker.update(0.0, [0, 0, 0], Short(), 0.1)


def test_bad_reference_parts_are_refused_by_name():
    with pytest.raises(kp.InvalidInputError, match="translation"):
        PoseReference("a plan", 0.0)
    with pytest.raises(kp.InvalidInputError, match="heading"):
        PoseReference(_chain(), "north")
    with pytest.raises(kp.InvalidInputError, match="heading"):
        PoseReference(_chain(), True)
    with pytest.raises(kp.InvalidInputError, match="heading_t0"):
        PoseReference(_chain(), 0.0, heading_t0=math.inf)
    with pytest.raises(kp.InvalidInputError, match="theta"):
        ConstantHeading(math.nan)
    with pytest.raises(kp.InvalidInputError, match="pose"):
        PoseReference.hold([1.0, 2.0])
    with pytest.raises(kp.InvalidInputError, match="config"):
        PITracker(config={"a_p": 3})
    with pytest.raises(kp.InvalidInputError, match="theta_d"):
        liu_gains(math.nan, 0.0, 0.0, 3.0, 5.0)
    with pytest.raises(kp.InvalidInputError, match="a_i"):
        liu_gains(0.0, 0.0, 0.0, 3.0, [1.0, 2.0])


def test_exported_from_the_package():
    assert kp.PITracker is PITracker
