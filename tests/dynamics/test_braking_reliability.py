"""The braking fallback at the edges of float64 (found by the plan fuzz of issue 10)."""

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.dynamics.braking import braking_trajectory


def test_braking_from_a_state_float64_cannot_brake_is_refused():
    # Stopping distance v^2 / (2 a) = 1e600 m: the old code returned inf coefficients.
    with pytest.raises(kp.InvalidInputError, match=r"^state: expected a state whose braking motion"):
        braking_trajectory([0.0, 0.0, 1e300, 0.0], decel=3.0)


def test_braking_at_large_but_representable_speed_is_finite():
    b = braking_trajectory([0.0, 0.0, 1e100, 0.0], decel=1e-100)
    assert np.all(np.isfinite(b.state(np.linspace(b.t0, b.t_end, 5))))
    assert b.end[2] == 0.0 and b.end[0] == pytest.approx(0.5e300, rel=1e-12)
