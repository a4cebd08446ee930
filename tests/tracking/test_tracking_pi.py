"""PITracker: the paper's closed-loop error dynamics, angle wrap, saturation, anti-windup,
state across replans, and the feed-forward look-ahead."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tracking_helpers import LinearHeading, WavyHeading, kinematic_step, predicted_error

import kinoplan as kp
from kinoplan.tracking import PITracker, PoseReference, TrackerConfig, liu_gains

UNSATURATED = TrackerConfig(max_speed=math.inf, max_rate=math.inf)


def closed_loop(ref, pose0, h, duration, config=UNSATURATED, t0=0.0, tracker=None):
    """Track ``ref`` with a perfect kinematic robot; errors at every update."""
    tracker = PITracker(config) if tracker is None else tracker
    pose = np.array(pose0, dtype=float)
    times, errors, commands = [], [], []
    for k in range(round(duration / h) + 1):
        t = t0 + k * h
        cmd = tracker.update(t, pose, ref, h)
        times.append(t - t0)
        errors.append(tracker.last_error)
        commands.append(cmd)
        pose = kinematic_step(pose, cmd, h)
    return np.array(times), np.array(errors), np.array(commands)


def straight_line():
    return kp.Trajectory.from_states([[0.0, 0.0, 1.0, 0.5], [10.0, 5.0, 1.0, 0.5]], [0.0, 10.0])


def circle(radius=3.0, omega=0.5, duration=20.0):
    t = np.linspace(0.0, duration, 401)
    states = np.stack(
        [
            radius * np.cos(omega * t),
            radius * np.sin(omega * t),
            -radius * omega * np.sin(omega * t),
            radius * omega * np.cos(omega * t),
        ],
        axis=-1,
    )
    return kp.Trajectory.from_states(states, t)


def waypoints(seed=3):
    """A moderate chained trajectory (|u| of a few m/s²) through random states."""
    rng = np.random.default_rng(seed)
    pos = np.cumsum(rng.normal(0.0, 1.0, (8, 2)), axis=0)
    vel = rng.normal(0.0, 0.5, (8, 2))
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(2.0, 3.0, 7))])
    return kp.Trajectory.from_states(np.concatenate([pos, vel], axis=1), times)


# -- the gain matrices -------------------------------------------------------------------


@given(
    theta=st.floats(-10, 10),
    u=st.floats(-3, 3),
    v=st.floats(-3, 3),
    a_p=st.floats(0.5, 10),
    a_i=st.floats(0.0, 20),
)
@settings(max_examples=200, deadline=None)
def test_gains_place_the_linearised_error_dynamics(theta, u, v, a_p, a_i):
    """With ė = A1 e + B1 ũ and ũ = -K_P e - K_I ∫e: A1 - B1 K_P = -a_P I and B1 K_I = a_I I."""
    K_P, K_I = liu_gains(theta, u, v, a_p, a_i)
    c, s = math.cos(theta), math.sin(theta)
    A1 = np.zeros((3, 3))
    A1[0, 2] = -u * s - v * c
    A1[1, 2] = u * c - v * s
    B1 = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    np.testing.assert_allclose(A1 - B1 @ K_P, -a_p * np.eye(3), atol=1e-9)
    np.testing.assert_allclose(B1 @ K_I, a_i * np.eye(3), atol=1e-9)


def test_update_equals_the_matrix_law_over_several_steps():
    rng = np.random.default_rng(7)
    ref = PoseReference(waypoints(), WavyHeading(0.8, 0.9, 0.3))
    cfg = dataclasses.replace(UNSATURATED, a_p=(2.0, 3.0, 4.0), a_i=(5.0, 1.0, 0.5), anti_windup="none")
    tracker = PITracker(cfg)
    integral = np.zeros(3)
    h = 0.02
    for k in range(20):
        t = 0.5 + k * h
        pose = ref.pose(t) + rng.normal(0.0, 0.2, 3) + np.array([0.0, 0.0, 2 * np.pi * rng.integers(-2, 3)])
        cmd = tracker.update(t, pose, ref, h)
        thd = ref.pose(t)[2]
        vxd, vyd, rd = ref.velocity(t)
        e = pose - ref.pose(t)
        e[2] = math.remainder(e[2], 2 * math.pi)
        integral += e * h
        ud = math.cos(thd) * vxd + math.sin(thd) * vyd
        vd = -math.sin(thd) * vxd + math.cos(thd) * vyd
        K_P, K_I = liu_gains(thd, ud, vd, cfg.a_p, cfg.a_i)
        expected = np.array([ud, vd, rd]) - K_P @ e - K_I @ integral
        np.testing.assert_allclose(cmd, expected, atol=1e-10)
        np.testing.assert_allclose(tracker.integral, integral, atol=1e-12)


def test_on_the_reference_the_command_is_the_feed_forward_body_velocity():
    ref = PoseReference(straight_line(), heading=np.pi / 2)
    cmd = PITracker().update(2.0, ref.pose(2.0), ref, 1 / 60)
    # World velocity (1, 0.5) seen from a body facing +y: forward 0.5, to the right 1 (eq. 1).
    np.testing.assert_allclose(cmd, [0.5, -1.0, 0.0], atol=1e-12)


# -- closed-loop error dynamics ----------------------------------------------------------


@pytest.mark.parametrize(("h", "tol"), [(1e-3, 0.005), (1 / 60, 0.03)])
def test_offset_from_a_straight_line_decays_as_the_error_dynamics_say(h, tol):
    ref = PoseReference(straight_line(), heading=0.3)
    e0 = np.array([0.3, -0.2, 0.0])
    t, e, _ = closed_loop(ref, ref.pose(0.0) + e0, h, 6.0)
    np.testing.assert_allclose(e, predicted_error(t, e0), atol=tol * 0.3)
    # The envelope falls by exp(-a_P/2 · 3 s) between [0, 1] s and [3, 4] s.
    early = np.abs(e[(t >= 0.0) & (t < 1.0), 0]).max()
    late = np.abs(e[(t >= 3.0) & (t < 4.0), 0]).max()
    predicted = predicted_error(t, e0)[:, 0]
    ratio = np.abs(predicted[(t >= 3.0) & (t < 4.0)]).max() / np.abs(predicted[t < 1.0]).max()
    assert late / early == pytest.approx(ratio, rel=0.1)
    assert ratio < 0.02  # the offset really goes: exp(-4.5) scale


@pytest.mark.parametrize(("h", "tol"), [(1e-3, 0.005), (1 / 60, 0.03)])
def test_heading_error_obeys_the_error_dynamics_exactly(h, tol):
    ref = PoseReference(circle(), LinearHeading(np.pi / 2, 0.5))
    e0 = np.array([0.0, 0.0, 0.4])
    t, e, _ = closed_loop(ref, ref.pose(0.0) + e0, h, 6.0)
    np.testing.assert_allclose(e[:, 2], predicted_error(t, e0)[:, 2], atol=tol * 0.4)


@pytest.mark.parametrize(("h", "tol"), [(1e-3, 0.05), (1 / 60, 0.06)])
def test_circle_with_a_turning_heading_converges_as_linearised(h, tol):
    ref = PoseReference(circle(), LinearHeading(np.pi / 2, 0.5))
    e0 = np.array([0.1, -0.1, 0.1])
    t, e, _ = closed_loop(ref, ref.pose(0.0) + e0, h, 6.0)
    np.testing.assert_allclose(e, predicted_error(t, e0), atol=tol * 0.1)
    assert np.abs(e[t > 5.0]).max() < 0.005


def test_chained_trajectory_with_rotation_converges_as_linearised():
    ref = PoseReference(waypoints(), WavyHeading(1.0, 0.8, 0.2))
    e0 = np.array([0.1, 0.05, -0.1])
    t, e, _ = closed_loop(ref, ref.pose(0.0) + e0, 1e-3, 6.0)
    np.testing.assert_allclose(e, predicted_error(t, e0), atol=0.005)


def test_a_real_rotation_profile_is_a_heading_profile():
    rotation = pytest.importorskip("kinoplan.dynamics.rotation")
    prof = rotation.rotation_profile(0.3, 0.0, 2.5, max_rate=0.75, max_accel=0.75)
    traj = straight_line().shifted(1.0)
    ref = PoseReference(traj, prof)  # heading_t0 defaults to traj.t0 = 1.0
    assert ref.pose(1.0)[2] == pytest.approx(0.3)
    assert ref.pose(1.0 + prof.duration + 1.0)[2] == pytest.approx(2.5)
    e0 = np.array([0.1, -0.1, 0.1])
    t, e, _ = closed_loop(ref, ref.pose(1.0) + e0, 1 / 120, 5.0, t0=1.0)
    np.testing.assert_allclose(e, predicted_error(t, e0), atol=0.01)


def test_swapping_the_gains_would_be_caught():
    """The dynamics check is sharp enough to tell a_P = 3, a_I = 5 from its swap."""
    ref = PoseReference(straight_line(), heading=0.0)
    e0 = np.array([0.3, 0.0, 0.0])
    cfg = dataclasses.replace(UNSATURATED, a_p=5.0, a_i=3.0)
    t, e, _ = closed_loop(ref, ref.pose(0.0) + e0, 1e-3, 4.0, config=cfg)
    assert np.abs(e - predicted_error(t, e0)).max() > 0.1 * 0.3


# -- angles ------------------------------------------------------------------------------


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("turns", [0, 1, -2])
def test_heading_error_is_wrapped_across_pi(sign, turns):
    ref_heading = sign * (np.pi - 0.05)
    ref = PoseReference(kp.Trajectory.hold([0.0, 0.0, 0.0, 0.0]), heading=ref_heading)
    robot = -sign * (np.pi - 0.05) + 2 * np.pi * turns  # 0.1 rad away, across the cut
    tracker = PITracker()
    cmd = tracker.update(0.0, [0.0, 0.0, robot], ref, 1 / 60)
    assert tracker.last_error[2] == pytest.approx(sign * 0.1, abs=1e-9)
    assert cmd[2] == pytest.approx(-sign * (3.0 * 0.1 + 5.0 * 0.1 / 60), abs=1e-9)


def test_a_half_turn_error_is_taken_as_plus_pi():
    ref = PoseReference(kp.Trajectory.hold([0.0, 0.0, 0.0, 0.0]), heading=0.0)
    tracker = PITracker()
    tracker.update(0.0, [0.0, 0.0, -np.pi], ref, 0.0)
    assert tracker.last_error[2] == pytest.approx(np.pi)


# -- saturation and anti-windup ----------------------------------------------------------

finite = st.floats(-20, 20, allow_nan=False)


@given(
    offset=st.tuples(finite, finite, st.floats(-10, 10)),
    velocity=st.tuples(st.floats(-5, 5), st.floats(-5, 5)),
    heading=st.floats(-4, 4),
    mode=st.sampled_from(["back_calculation", "conditional", "none"]),
    steps=st.integers(1, 5),
)
@settings(max_examples=300, deadline=None)
def test_commands_never_exceed_the_limits_and_keep_their_direction(offset, velocity, heading, mode, steps):
    traj = kp.Trajectory.hold([1.0, -2.0, *velocity], duration=10.0)
    ref = PoseReference(traj, heading=heading)
    limited = PITracker(TrackerConfig(anti_windup=mode))
    pose = ref.pose(0.0) + np.array(offset)
    for k in range(steps):
        cmd = limited.update(k / 60, pose, ref)
        assert math.hypot(cmd[0], cmd[1]) <= 3.0 * (1 + 1e-12)
        assert abs(cmd[2]) <= 1.5
    # The first command of a fresh tracker is the unlimited one, scaled (u, v) / clipped r.
    free = PITracker(UNSATURATED).update(0.0, pose, ref, 0.0)
    first = PITracker(TrackerConfig(anti_windup=mode)).update(0.0, pose, ref, 0.0)
    scale = min(1.0, 3.0 / math.hypot(free[0], free[1])) if math.hypot(free[0], free[1]) > 0 else 1.0
    np.testing.assert_allclose(first[:2], free[:2] * scale, atol=1e-9)
    assert first[2] == pytest.approx(np.clip(free[2], -1.5, 1.5), abs=1e-12)


def _overshoot_after_a_saturated_step(mode):
    """A 6 m step: the P term alone asks 18 m/s, so the command saturates for ~2 s."""
    ref = PoseReference.hold([0.0, 0.0, 0.0])
    _, e, cmd = closed_loop(ref, [6.0, 0.0, 0.0], 1 / 60, 12.0, config=TrackerConfig(anti_windup=mode))
    assert np.all(np.hypot(cmd[:, 0], cmd[:, 1]) <= 3.0 + 1e-9)
    assert (np.hypot(cmd[:, 0], cmd[:, 1]) > 2.999).sum() > 60  # saturated for over a second
    return -e[:, 0].min(), abs(e[-1, 0])


def test_anti_windup_bounds_the_overshoot_after_a_long_saturation():
    windup, _ = _overshoot_after_a_saturated_step("none")
    for mode in ("back_calculation", "conditional"):
        overshoot, final = _overshoot_after_a_saturated_step(mode)
        assert overshoot < 0.3 and overshoot < 0.1 * windup, mode
        assert final < 1e-3
    assert windup > 3.0  # without it the wound-up integral throws the robot far past


def test_anti_windup_after_the_reference_outruns_the_robot():
    """A reference at 5 m/s (> the 3 m/s limit) for 4 s, then at rest at x = 20 m."""
    line = kp.Trajectory.from_states([[0.0, 0.0, 5.0, 0.0], [20.0, 0.0, 5.0, 0.0]], [0.0, 4.0])
    stop = kp.Trajectory.hold([20.0, 0.0, 0.0, 0.0], t0=4.0, duration=20.0)
    ref = PoseReference(kp.Trajectory.concatenate([line, stop]), heading=0.0)
    result = {}
    for mode in ("back_calculation", "conditional", "none"):
        tracker = PITracker(TrackerConfig(anti_windup=mode))
        t, e, cmd = closed_loop(ref, [0.0, 0.0, 0.0], 1 / 60, 15.0, tracker=tracker)
        result[mode] = (e[t > 4.0, 0].max(), cmd[t > 4.0, 0].min(), abs(e[-1, 0]))
    # Without anti-windup ∫e reaches ~ -16 m·s and the robot runs ~11 m past the stop.
    assert result["none"][0] > 5.0
    for mode in ("back_calculation", "conditional"):
        overshoot, slowest, final = result[mode]
        assert overshoot < 0.3, mode
        assert slowest > -0.5, mode  # it never has to back up
        assert final < 1e-3, mode


# -- state across replans ----------------------------------------------------------------


def test_the_integral_survives_a_reference_swap_and_reset_clears_it():
    traj = waypoints()
    heading = WavyHeading(0.5, 0.7)
    h = 1 / 60
    kept, swapped = PITracker(), PITracker()
    ref = PoseReference(traj, heading)
    pose = ref.pose(0.0) + np.array([0.2, -0.1, 0.05])
    for k in range(120):
        t = k * h
        if k % 20 == 0:  # a replan to the same motion: an equal but new reference object
            other = PoseReference(traj, heading)
        a = kept.update(t, pose, ref, h)
        b = swapped.update(t, pose, other, h)
        np.testing.assert_array_equal(a, b)
        pose = kinematic_step(pose, a, h)
    assert np.abs(kept.integral).max() > 1e-3
    np.testing.assert_array_equal(kept.integral, swapped.integral)

    # A different plan keeps the integral: only this step's error is added.
    before = swapped.integral
    new_ref = PoseReference.hold(pose + np.array([0.05, -0.02, 0.01]), t0=2.0)
    swapped.update(120 * h, pose, new_ref, h)
    np.testing.assert_allclose(swapped.integral, before + swapped.last_error * h, atol=1e-15)

    swapped.reset()
    np.testing.assert_array_equal(swapped.integral, np.zeros(3))
    fresh = PITracker()
    np.testing.assert_array_equal(swapped.update(3.0, pose, ref, h), fresh.update(3.0, pose, ref, h))


def test_dt_defaults_to_the_time_since_the_previous_update():
    ref = PoseReference(waypoints(), WavyHeading(0.5, 0.7))
    explicit, implicit = PITracker(), PITracker()
    pose = ref.pose(0.0) + np.array([0.2, -0.1, 0.05])
    times = np.cumsum(np.random.default_rng(0).uniform(0.01, 0.03, 30))
    prev = None
    for t in times:
        a = explicit.update(t, pose, ref, 0.0 if prev is None else t - prev)
        b = implicit.update(t, pose, ref)
        np.testing.assert_allclose(a, b, atol=1e-14)
        prev = t
    np.testing.assert_allclose(explicit.integral, implicit.integral, atol=1e-14)


# -- beyond the paper: feed-forward look-ahead -------------------------------------------


def test_half_tick_look_ahead_removes_most_of_the_zero_order_hold_error():
    ref = PoseReference(waypoints(), WavyHeading(1.0, 0.8, 0.2))
    h = 1 / 60
    errors = {}
    for lookahead in (0.0, h / 2):
        cfg = dataclasses.replace(UNSATURATED, feedforward_lookahead=lookahead)
        t, e, _ = closed_loop(ref, ref.pose(0.0), h, 15.0, config=cfg)
        errors[lookahead] = np.abs(e[t > 2.0, :2]).max()
    assert errors[h / 2] < 0.5 * errors[0.0]


def test_look_ahead_reads_the_velocity_ahead_and_the_pose_now():
    ref = PoseReference(waypoints(), 0.0)
    cfg = dataclasses.replace(UNSATURATED, feedforward_lookahead=0.5)
    cmd = PITracker(cfg).update(3.0, ref.pose(3.0), ref, 0.0)
    np.testing.assert_allclose(cmd, ref.velocity(3.5), atol=1e-12)  # heading 0: body = world
