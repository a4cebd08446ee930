"""Rotation profiles at the edges of float64 (issue 10, L4 and L5) and fuzzing of
``rotation_profile``, ``stretched`` and the evaluations: never NaN, bad input named."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import kinoplan as kp
from fuzzing import finite, fuzz, junk, positive


def test_huge_rate_is_invalid_input_not_overflow_error():
    """The issue's reproducer raised OverflowError from math.floor(inf)."""
    with pytest.raises(kp.InvalidInputError, match=r"^theta0, omega0, theta1: expected a rotation float64 can hold"):
        kp.rotation_profile(0, 1e155, 0, max_rate=1.0, max_accel=1.0)


def test_large_but_representable_rotation_is_exact():
    """From 1e100 rad/s at 1 rad/s^2: braking alone takes 1e100 s (the target is taken
    modulo 2 pi near the stopping point, so the return is short)."""
    prof = kp.rotation_profile(0.0, 1e100, 0.0, max_rate=1.0, max_accel=1.0)
    assert prof.duration == pytest.approx(1e100, rel=1e-12)
    assert prof.rate(prof.duration) == 0.0 and math.isfinite(prof.angle(prof.duration))


def test_stretch_beyond_float64_is_refused():
    prof = kp.rotation_profile(0.0, 0.0, 1.0, max_rate=1.0, max_accel=1.0)
    with pytest.raises(kp.InvalidInputError, match=r"^duration: expected a time whose stretched profile"):
        prof.stretched(1e200)
    assert prof.stretched(1e100).duration == 1e100


@pytest.mark.parametrize("bad", ["1.5", 1j, np.complex128(1.0), None, [0.0]])
def test_text_and_complex_angles_are_refused(bad):
    with pytest.raises(kp.InvalidInputError, match=r"^theta0: expected"):
        kp.rotation_profile(bad, 0.0, 1.0, max_rate=1.0, max_accel=1.0)


@fuzz(300)
@given(th0=finite, w0=finite, th1=finite, w1=finite, vmax=positive, acc=positive, wrap=st.booleans())
def test_fuzz_rotation_profile_never_nan(th0, w0, th1, w1, vmax, acc, wrap):
    try:
        prof = kp.rotation_profile(th0, w0, th1, max_rate=vmax, max_accel=acc, omega1=w1, wrap=wrap)
    except kp.InvalidInputError:
        return
    assert math.isfinite(prof.duration) and prof.duration >= 0.0
    t = np.linspace(0.0, prof.duration, 7)
    with np.errstate(over="raise", invalid="raise"):
        angle, rate, accel = prof.angle(t), prof.rate(t), prof.accel(t)
    assert np.all(np.isfinite(angle)) and np.all(np.isfinite(rate)) and np.all(np.isfinite(accel))
    assert prof.final_rate == w1
    if not wrap:
        assert prof.final_angle == th1


@fuzz(150)
@given(
    th1=st.floats(-10, 10), w0=st.floats(-5, 5), factor=st.one_of(st.floats(1.0, 1e6), finite), vmax=st.floats(0.1, 5)
)
def test_fuzz_stretched_never_nan(th1, w0, factor, vmax):
    prof = kp.rotation_profile(0.0, w0, th1, max_rate=vmax, max_accel=1.0)
    try:
        slow = prof.stretched(prof.duration * factor)
    except kp.InvalidInputError:
        return
    t = np.linspace(0.0, slow.duration, 9)
    assert np.all(np.isfinite(slow.angle(t))) and np.all(np.isfinite(slow.rate(t)))
    assert slow.final_angle == prof.final_angle


@fuzz(60)
@given(value=junk)
def test_fuzz_junk_is_refused_by_name(value):
    prof = kp.rotation_profile(0.0, 0.0, 1.0, max_rate=1.0, max_accel=1.0)
    for call, name in [
        (lambda: kp.rotation_profile(value, 0.0, 1.0, max_rate=1.0, max_accel=1.0), "theta0"),
        (lambda: kp.rotation_profile(0.0, value, 1.0, max_rate=1.0, max_accel=1.0), "omega0"),
        (lambda: kp.rotation_profile(0.0, 0.0, value, max_rate=1.0, max_accel=1.0), "theta1"),
        (lambda: kp.rotation_profile(0.0, 0.0, 1.0, max_rate=value, max_accel=1.0), "max_rate"),
        (lambda: kp.rotation_profile(0.0, 0.0, 1.0, max_rate=1.0, max_accel=value), "max_accel"),
        (lambda: prof.angle(value), "t"),
        (lambda: prof.stretched(value), "duration"),
    ]:
        with pytest.raises(kp.InvalidInputError, match=rf"^{name}: expected"):
            call()
