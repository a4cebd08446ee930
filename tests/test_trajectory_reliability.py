"""Trajectories at the edges of float64: regressions of issue 10 (L3, L4, L5, L7) and
property-based fuzzing of every public constructor and method."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import kinoplan as kp
from fuzzing import finite, fuzz, junk, states

REST = [0.0, 0.0, 0.0, 0.0]


# -- L3: steps too short for float64 are refused -------------------------------------------


@pytest.mark.parametrize("step", [1e-103, 1e-150, 1e-300, 5e-324])
def test_from_states_refuses_steps_float64_cannot_hold(step):
    """A 1 m jump in 1e-103 s needs a jerk of ~1e309: inf coefficients, NaN states (before)."""
    with pytest.raises(kp.InvalidInputError, match=r"^times: expected steps long enough"):
        kp.Trajectory.from_states([REST, [1.0, 0.0, 0.0, 0.0]], [0.0, step])


def test_from_states_keeps_short_steps_it_can_hold():
    traj = kp.Trajectory.from_states([REST, [1e-12, 0.0, 0.0, 0.0]], [0.0, 1e-6])
    np.testing.assert_allclose(traj.end, [1e-12, 0, 0, 0], atol=1e-20)
    assert np.all(np.isfinite(traj.state(np.linspace(0, 1e-6, 5))))


def test_constructor_refuses_coefficients_that_overflow_on_the_edge():
    c = np.zeros((1, 2, 4))
    c[0, 0, 3] = 1e300  # x = 1e300 s^3: at s = 10 s, 1e303; at 1e3 s, beyond float64
    kp.Trajectory([0.0, 10.0], c)
    with pytest.raises(kp.InvalidInputError, match=r"^coeffs: expected edges"):
        kp.Trajectory([0.0, 1e3], c)


# -- L4: wrong kinds named, not AttributeError ----------------------------------------------


@pytest.mark.parametrize(
    ("parts", "match"),
    [
        ([1], r"^parts\[0\]: expected a Trajectory, got 1"),
        ([kp.Trajectory.hold(REST, 0.0, 1.0), "x"], r"^parts\[1\]: expected a Trajectory"),
        (kp.Trajectory.hold(REST), r"^parts: expected a sequence of Trajectory"),
        ("ab", r"^parts: expected a sequence of Trajectory"),
        (None, r"^parts: expected a sequence of Trajectory"),
        ([], r"^parts: expected at least one"),
    ],
)
def test_concatenate_names_bad_parts(parts, match):
    with pytest.raises(kp.InvalidInputError, match=match):
        kp.Trajectory.concatenate(parts)


# -- L5: text and complex refused --------------------------------------------------------


@pytest.mark.parametrize("t", ["1.5", 1j, np.array([0.5 + 1j]), [0.0, "1"], None, math.nan])
def test_state_refuses_text_complex_and_nan_times(t):
    traj = kp.Trajectory.hold([0, 0, 1, 0], 0.0, 2.0)
    with pytest.raises(kp.InvalidInputError, match=r"^t: expected"):
        traj.state(t)


def test_state_clamps_infinite_times():
    traj = kp.Trajectory.hold([0, 0, 1, 0], 0.0, 2.0)
    np.testing.assert_allclose(traj.state([-math.inf, math.inf])[:, 0], [0.0, 2.0])


def test_sample_refuses_a_step_that_would_exhaust_memory():
    traj = kp.Trajectory.hold(REST, 0.0, 10.0)
    with pytest.raises(kp.InvalidInputError, match=r"^dt: expected at most"):
        traj.sample(1e-300)


def test_hold_and_shift_refuse_spans_that_overflow():
    with pytest.raises(kp.InvalidInputError, match=r"^duration: expected a span"):
        kp.Trajectory.hold([0, 0, 1e300, 0], 0.0, 1e10)
    with pytest.raises(kp.InvalidInputError, match=r"^dt: expected a shift"):
        kp.Trajectory.hold(REST, 1e308, 1.0).shifted(1.7e308)


# -- L7: the documented usable time range ------------------------------------------------


@pytest.mark.parametrize("t0", [0.0, 1.7e9, 1e9, -1e9])
def test_steer_keeps_micrometre_precision_in_the_documented_range(t0):
    """Module docstring: |t| <= 1e9 s keeps trajectory ends within 1e-6 m and 1e-6 m/s."""
    model = kp.DoubleIntegrator(0.5)
    goal = [8.0, 5.0, 0.0, 0.0]
    traj = model.steer([-8.0, -5.0, 0.0, 0.0], goal, t0=t0)
    np.testing.assert_allclose(traj.end, goal, atol=1e-6)


@pytest.mark.parametrize("t0", [1e12, 1e15])
def test_precision_beyond_the_range_is_as_documented(t0):
    """Beyond the range the end misses by about speed * |t| * 2.2e-16 (documented bound;
    a test that the docstring's numbers stay true, not a promise of more)."""
    model = kp.DoubleIntegrator(0.5)
    goal = np.array([8.0, 5.0, 0.0, 0.0])
    traj = model.steer([-8.0, -5.0, 0.0, 0.0], goal, t0=t0)
    ulp = math.ulp(t0)
    miss = np.abs(traj.end - goal)
    assert np.all(miss[:2] <= 4.0 * ulp) and np.all(miss[2:] <= 4.0 * ulp)


def test_plan_ends_on_the_goal_in_the_documented_range():
    world = kp.World(field=kp.Field.msl(), robot_radius=0.25)
    goal = [4.0, 2.0, 0.0, 0.0]
    for t0 in (0.0, 1e9):
        res = kp.plan(world, [-4.0, 0.0, 0.0, 0.0], goal, config=kp.PlannerConfig(tree_size=30), rng=1, start_time=t0)
        assert res
        np.testing.assert_allclose(res.trajectory.end, goal, atol=1e-6)


# -- fuzz ----------------------------------------------------------------------------------

_times = st.lists(finite, min_size=2, max_size=4).map(sorted)


@fuzz(200)
@given(data=st.data(), times=_times)
def test_fuzz_from_states_never_nan(data, times):
    pts = data.draw(st.lists(states(), min_size=len(times), max_size=len(times)))
    try:
        traj = kp.Trajectory.from_states(pts, times)
    except kp.InvalidInputError:
        return
    ts = np.linspace(traj.t0, traj.t_end, 9) if math.isfinite(traj.duration) else np.array([traj.t0])
    with np.errstate(over="raise", invalid="raise"):
        assert np.all(np.isfinite(traj.state(ts)))
        assert np.all(np.isfinite(traj.control(ts)))
    assert not math.isnan(traj.cost(0.5))


@fuzz(150)
@given(
    knots=_times,
    c=st.lists(finite, min_size=8, max_size=8),
    t=finite,
    dt=finite,
)
def test_fuzz_constructor_and_methods_never_nan(knots, c, t, dt):
    knots = knots[:2]
    try:
        traj = kp.Trajectory(knots, np.reshape(c, (1, 2, 4)))
    except kp.InvalidInputError:
        return
    with np.errstate(over="raise", invalid="raise"):
        assert np.all(np.isfinite(traj.state(t)))
        assert np.all(np.isfinite(traj.after(t).state(t)))
    try:
        shifted = traj.shifted(dt)
    except kp.InvalidInputError:
        pass
    else:
        assert math.isfinite(shifted.t0)
    assert not math.isnan(traj.cost(1.0)) and not math.isnan(traj.max_control())


@fuzz(100)
@given(value=junk)
def test_fuzz_junk_is_refused_by_name(value):
    traj = kp.Trajectory.hold(REST, 0.0, 1.0)
    for call, name in [
        (lambda: kp.Trajectory.from_states(value, [0.0, 1.0]), "states"),
        (lambda: kp.Trajectory.from_states([REST, REST], value), "times"),
        (lambda: kp.Trajectory.hold(value), "state"),
        (lambda: kp.Trajectory.hold(REST, t0=value), "t0"),
        (lambda: traj.state(value), "t"),
        (lambda: traj.after(value), "t"),
        (lambda: traj.shifted(value), "dt"),
        (lambda: traj.sample(value), "dt"),
        (lambda: traj.cost(value), "r"),
    ]:
        with pytest.raises(kp.InvalidInputError, match=rf"^{name}: expected"):
            call()
