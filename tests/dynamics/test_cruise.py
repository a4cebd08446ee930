"""cruise_profile: straight-line accelerate / cruise / brake under norm limits."""

import math

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.dynamics import cruise_profile


def _continuous(traj, tol=1e-9):
    c, h = traj.coeffs, np.diff(traj.knots)
    for k in range(traj.n_edges - 1):
        s = h[k]
        pos = c[k, :, 0] + s * (c[k, :, 1] + s * (c[k, :, 2] + s * c[k, :, 3]))
        vel = c[k, :, 1] + s * (2 * c[k, :, 2] + 3 * s * c[k, :, 3])
        np.testing.assert_allclose(pos, c[k + 1, :, 0], atol=tol * max(1.0, np.abs(pos).max()))
        np.testing.assert_allclose(vel, c[k + 1, :, 1], atol=tol * max(1.0, np.abs(vel).max()))


def test_rest_to_rest_trapezoid():
    start, goal = np.array([-8.0, -5.0, 0.0, 0.0]), np.array([8.0, 5.0])
    d = math.hypot(16.0, 10.0)
    prof = cruise_profile(start, goal, max_speed=3.0, max_accel=3.0, t0=2.5)
    assert prof.n_edges == 3 and prof.t0 == 2.5
    assert prof.duration == pytest.approx(d / 3.0 + 3.0 / 3.0, rel=1e-12)
    np.testing.assert_allclose(np.diff(prof.knots), [1.0, d / 3.0 - 1.0, 1.0], rtol=1e-12)
    assert prof.max_speed() == pytest.approx(3.0, rel=1e-12)
    assert prof.max_control() == pytest.approx(3.0, rel=1e-12)
    np.testing.assert_allclose(prof.end, [8.0, 5.0, 0.0, 0.0], atol=1e-12)
    _continuous(prof)


def test_short_line_is_a_triangle():
    prof = cruise_profile([0.0, 0.0], [1.0, 0.0], max_speed=3.0, max_accel=3.0)
    assert prof.n_edges == 2
    assert prof.duration == pytest.approx(2.0 * math.sqrt(1.0 / 3.0), rel=1e-12)
    assert prof.max_speed() == pytest.approx(math.sqrt(3.0), rel=1e-12)


def test_knots_refit_to_the_same_profile():
    """Each phase is exactly the fitted edge between its end states (the planner's seeds)."""
    prof = cruise_profile([1.0, -2.0, 0.0, 0.0], [9.0, 4.0], max_speed=3.0, max_accel=2.0)
    states = prof.state(prof.knots)
    model = kp.DoubleIntegrator(0.02, max_speed=3.0, max_accel=2.0)
    np.testing.assert_allclose(model.fit_time(states[:-1], states[1:]), np.diff(prof.knots), rtol=1e-9)


@pytest.mark.parametrize("seed", range(300))
def test_moving_starts(seed):
    rng = np.random.default_rng(seed)
    v_max, a_max = rng.uniform(0.5, 4.0), rng.uniform(0.5, 4.0)
    start = np.concatenate([rng.uniform(-5, 5, 2), rng.normal(0.0, v_max, 2)])
    if seed % 5 == 0:
        start[2:] = rng.integers(-1, 2, 2)
    goal = rng.uniform(-5, 5, 2) if seed % 7 else start[:2].copy()
    prof = cruise_profile(start, goal, max_speed=v_max, max_accel=a_max)
    np.testing.assert_allclose(prof.start, start, atol=1e-12)
    np.testing.assert_allclose(prof.end, [*goal, 0.0, 0.0], atol=1e-9)
    _continuous(prof)
    assert prof.max_speed() <= max(v_max, math.hypot(*start[2:])) * (1 + 1e-9)
    assert prof.max_control() <= a_max * (1 + 1e-9)
    # Never slower than braking to rest first and then going rest to rest.
    speed = math.hypot(*start[2:])
    stop = start[:2] + 0.5 * start[2:] * speed / a_max
    rest = cruise_profile(stop, goal, max_speed=v_max, max_accel=a_max).duration
    assert prof.duration <= speed / a_max + rest + 1e-9


def test_at_the_goal_at_rest():
    prof = cruise_profile([1.0, 2.0, 0.0, 0.0], [1.0, 2.0], max_speed=3.0, max_accel=3.0)
    assert prof.duration == 0.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"goal": [1.0, 0.0, 1.0, 0.0]}, "goal: expected a state at rest"),
        ({"max_speed": 0.0}, "max_speed"),
        ({"max_accel": math.inf}, "max_accel"),
        ({"start": [0.0, 0.0, 0.0]}, "start: expected"),
    ],
)
def test_bad_input(kwargs, match):
    args = {"start": [0.0, 0.0, 0.0, 0.0], "goal": [1.0, 0.0], "max_speed": 3.0, "max_accel": 3.0} | kwargs
    with pytest.raises(kp.InvalidInputError, match=match):
        cruise_profile(**args)
