"""The braking fallback at the edges of float64 (found by the plan fuzz of issue 10)."""

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.dynamics.braking import braking_from, braking_trajectory


def test_braking_from_a_state_float64_cannot_brake_is_refused():
    # Stopping distance v^2 / (2 a) = 1e600 m: the old code returned inf coefficients.
    with pytest.raises(kp.InvalidInputError, match=r"^state: expected a state whose braking motion"):
        braking_trajectory([0.0, 0.0, 1e300, 0.0], decel=3.0)


def test_braking_at_large_but_representable_speed_is_finite():
    b = braking_trajectory([0.0, 0.0, 1e100, 0.0], decel=1e-100)
    assert np.all(np.isfinite(b.state(np.linspace(b.t0, b.t_end, 5))))
    assert b.end[2] == 0.0 and b.end[0] == pytest.approx(0.5e300, rel=1e-12)


def _checked(state, t0, decel, hold):
    """The braking motion through the public, checking constructor (an independent
    oracle): a Trajectory, or the InvalidInputError it raises."""
    state = np.asarray(state, dtype=float)
    speed = float(np.hypot(state[2], state[3]))
    with np.errstate(all="ignore"):
        if speed == 0.0:
            knots = [t0, t0 + hold]
            c = np.zeros((1, 2, 4))
            c[0, :, 0] = state[:2]
        else:
            t_stop = speed / decel
            knots = [t0, t0 + t_stop, t0 + t_stop + hold]
            c = np.zeros((2, 2, 4))
            c[0, :, 0], c[0, :, 1] = state[:2], state[2:]
            c[0, :, 2] = -0.5 * decel * state[2:] / speed
            c[1, :, 0] = state[:2] + 0.5 * state[2:] * t_stop
    try:
        return kp.Trajectory(knots, c)
    except kp.InvalidInputError as e:
        return e


def test_the_planners_braking_shortcut_agrees_with_the_checking_constructor():
    # braking_from settles most motions by one scalar bound; where it cannot, the edge by
    # edge check decides. Either way: the same motion, or a refusal, as the constructor.
    rng = np.random.default_rng(8)
    refused = accepted = 0
    for _ in range(3000):
        scale = 10.0 ** rng.uniform(-3, 308, 4) * rng.choice([-1.0, 1.0], 4)
        state = np.where(rng.random(4) < 0.5, rng.uniform(-10.0, 10.0, 4), scale)
        if rng.random() < 0.2:
            state[2:] = 0.0
        t0 = float(rng.choice([0.0, 3.5, 1e307, -1e308]))
        decel = float(10.0 ** rng.uniform(-300, 300))
        hold = float(rng.choice([1.0, 1e308]))
        want = _checked(state, t0, decel, hold)
        if isinstance(want, Exception):
            with pytest.raises(kp.InvalidInputError):
                braking_from(state, t0, decel, hold)
            refused += 1
        else:
            got = braking_from(state, t0, decel, hold)
            np.testing.assert_array_equal(got.knots, want.knots)
            np.testing.assert_array_equal(got.coeffs, want.coeffs)
            accepted += 1
    assert refused > 300 and accepted > 300
