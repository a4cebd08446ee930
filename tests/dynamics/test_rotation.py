"""Minimum-time rotation profiles: the paper's table, a reachability oracle, wrapping,
stretching, batching, bad input."""

import doctest
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kinoplan as kp
from kinoplan.dynamics import rotation
from kinoplan.dynamics.rotation import _stretch

TWO_PI = 2.0 * math.pi


def seeded(examples):
    """Reproducible property settings: derandomised, no example database, no deadline."""
    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow],
    )


# ---------------------------------------------------------------------------------------
# Independent oracle: reachable distances of the 1-D double integrator by velocity envelopes
# ---------------------------------------------------------------------------------------
def reach_at(t, v0, v1, vmax, a):
    """Smallest and largest distance reachable at exactly time t (array) ending at rate v1.

    Any admissible rate profile lies between the pointwise lowest and highest ones,
    L(s) = max(v0 - a s, v1 - a (t - s), min(-vmax, v0 + a s)) and
    U(s) = min(v0 + a s, v1 + a (t - s), max(vmax, v0 - a s)), which are themselves
    admissible when L <= U (slope bound a; above vmax only while slowing down at full
    rate from v0). Every convex combination is admissible too, so the reachable set is
    [integral L, integral U], integrated exactly between the kinks of the six lines.
    Returns (dmin, dmax, ok) with ok False where no profile exists.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))[:, None]
    zero = np.zeros_like(t)
    icpt = [v0 + zero, v0 + zero, v1 + a * t, v1 - a * t, vmax + zero, -vmax + zero]
    slope = [a, -a, -a, a, 0.0, 0.0]
    pts = [zero, t]
    for i in range(6):
        for j in range(i + 1, 6):
            if slope[i] != slope[j]:
                pts.append((icpt[j] - icpt[i]) / (slope[i] - slope[j]))
    s = np.sort(np.clip(np.concatenate(pts, axis=1), 0.0, t), axis=1)
    line = [c + m * s for c, m in zip(icpt, slope)]
    upper = np.minimum(np.minimum(line[0], line[2]), np.maximum(line[4], line[1]))
    lower = np.maximum(np.maximum(line[1], line[3]), np.minimum(line[5], line[0]))
    ok = np.all(lower <= upper + 1e-12 * (max(vmax, abs(v0)) + a * t), axis=1)
    return np.trapezoid(lower, s, axis=1), np.trapezoid(upper, s, axis=1), ok


def reach_by(tau, v0, v1, vmax, a, n=400):
    """Interval of distances reachable at some time <= tau (union of the reach_at intervals).

    The union of intervals that move continuously from the single point at t0 is an
    interval. Its ends are extremes of dmax(t) and dmin(t) over [t0, tau]; dmax first
    falls (while the peak rate is negative) and then rises, so the extremes sit at the
    grid's ends and the grid in between is only belt and braces.
    """
    t0 = abs(v1 - v0) / a  # the rate cannot change faster
    if tau < t0:
        return math.inf, -math.inf
    dmin, dmax, ok = reach_at(np.linspace(t0, tau, n), v0, v1, vmax, a)
    return float(dmin[ok].min()), float(dmax[ok].max())


# ---------------------------------------------------------------------------------------
# Strategies: continuous values mixed with a discrete {-1, 0, 1}-style set for ties/zeros
# ---------------------------------------------------------------------------------------
limits = st.one_of(st.sampled_from([0.5, 1.0, 1.5, 2.0]), st.floats(0.05, 20.0))
rate_fraction = st.one_of(st.sampled_from([-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0]), st.floats(-3.0, 3.0))
end_fraction = st.one_of(st.just(0.0), st.sampled_from([-1.0, -0.5, 0.5, 1.0]), st.floats(-1.0, 1.0))
angle = st.one_of(st.sampled_from([0.0, -2.3, math.pi, -math.pi]), st.floats(-10.0, 10.0))


@st.composite
def problems(draw, wrap=None, omega1_zero=False):
    vmax, acc = draw(limits), draw(limits)
    theta0 = draw(angle)
    omega0 = draw(rate_fraction) * vmax
    omega1 = 0.0 if omega1_zero else draw(end_fraction) * vmax
    kind = draw(st.sampled_from(["random", "same", "turns", "near", "stop", "peak"]))
    if kind == "same":
        theta1 = theta0
    elif kind == "turns":
        theta1 = theta0 + TWO_PI * draw(st.integers(-2, 2))
    elif kind == "near":
        theta1 = theta0 + draw(st.sampled_from([-1e-6, -1e-9, 1e-9, 1e-6]))
    elif kind == "stop":  # exactly where a single ramp omega0 -> omega1 ends: structures meet
        theta1 = theta0 + abs(omega1 - omega0) * (omega0 + omega1) / (2.0 * acc)
    elif kind == "peak":  # two ramps whose peak is exactly +-max_rate: cruise of length 0
        sign = draw(st.sampled_from([-1.0, 1.0]))
        theta1 = theta0 + sign * (2 * vmax**2 - omega0**2 - omega1**2) / (2.0 * acc)
    else:
        theta1 = draw(angle)
    wrap = draw(st.booleans()) if wrap is None else wrap
    return dict(theta0=theta0, omega0=omega0, theta1=theta1, max_rate=vmax, max_accel=acc, omega1=omega1, wrap=wrap)


def make(p):
    return kp.rotation_profile(
        p["theta0"],
        p["omega0"],
        p["theta1"],
        max_rate=p["max_rate"],
        max_accel=p["max_accel"],
        omega1=p["omega1"],
        wrap=p["wrap"],
    )


def check_profile(prof, p):
    """End state, continuity, derivatives and limits of a profile, densely."""
    theta0, omega0, omega1 = p["theta0"], p["omega0"], p["omega1"]
    vmax, acc = p["max_rate"], p["max_accel"]
    total = prof.duration
    v_scale = max(vmax, abs(omega0))
    assert math.isfinite(total) and total >= 0.0
    if total > 0.0:
        assert prof.start_angle == theta0 and prof.start_rate == omega0
    else:  # nothing to do: start and end state coincide up to rounding
        assert prof.start_angle == pytest.approx(theta0, abs=1e-12) and abs(omega1 - omega0) <= 1e-12 * v_scale
    assert prof.final_rate == omega1
    assert prof.angle(total) == prof.final_angle and prof.rate(total) == omega1
    # The target, modulo 2*pi when wrapping.
    offset = prof.final_angle - p["theta1"]
    if p["wrap"]:
        assert abs(offset - TWO_PI * round(offset / TWO_PI)) <= 1e-9 * (1.0 + abs(p["theta1"]))
    else:
        assert offset == 0.0
    # Each phase, integrated to its end, meets the next phase's stored start (so the last
    # moving phase really arrives at the target with omega1).
    starts, accels = prof.phase_starts, prof.phase_accels
    angles, rates = prof.phase_angles, prof.phase_rates
    dur = np.diff(starts)
    np.testing.assert_allclose(
        angles[:-1] + dur * (rates[:-1] + 0.5 * accels[:-1] * dur), angles[1:], rtol=0, atol=1e-9 * (1 + abs(theta0))
    )
    np.testing.assert_allclose(rates[:-1] + accels[:-1] * dur, rates[1:], rtol=0, atol=1e-9 * v_scale)
    assert np.all(dur >= 0.0) and starts[0] == 0.0 and accels[-1] == 0.0
    # Dense: limits everywhere, rate = d angle/dt, accel = d rate/dt.
    t = np.linspace(0.0, 1.05 * total + 1e-3, 3001)
    w, al = prof.rate(t), prof.accel(t)
    assert np.all(np.abs(al) <= acc)
    cap = np.maximum(vmax, abs(omega0) - acc * t)  # above max_rate only while slowing at full rate
    assert np.all(np.abs(w) <= cap * (1 + 1e-12))
    h = 1e-4 * max(total, 1e-2)
    tt = t[t > h]
    near_switch = np.min(np.abs(tt[:, None] - starts[None, :]), axis=1) <= h
    fd_rate = (prof.angle(tt + h) - prof.angle(tt - h)) / (2 * h)
    fd_accel = (prof.rate(tt + h) - prof.rate(tt - h)) / (2 * h)
    rounding = 1e-13 * (1 + abs(theta0) + v_scale * total + v_scale**2 / acc) / h
    err_rate = np.abs(fd_rate - prof.rate(tt))
    err_accel = np.abs(fd_accel - prof.accel(tt))
    assert np.all(err_rate <= acc * h + rounding)  # a jump in angle would show here
    assert np.all(err_rate[~near_switch] <= 1e-9 * v_scale + rounding)
    assert np.all(err_accel[~near_switch] <= 1e-9 * acc + rounding / h)
    assert np.all(err_accel <= 2 * acc + rounding / h)


# ---------------------------------------------------------------------------------------
# The paper's table (Sec. IV-A): -2.3 rad at 1 rad/s to 0 rad
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("wrap", [False, True])
@pytest.mark.parametrize(("limit", "arrival"), [(0.5, 4.6), (1.0, 2.8), (1.5, 94.0 / 45.0)])
def test_paper_rotational_table(limit, arrival, wrap):
    prof = kp.rotation_profile(-2.3, 1.0, 0.0, max_rate=limit, max_accel=limit, wrap=wrap)
    assert prof.duration == pytest.approx(arrival, rel=1e-12)
    assert round(prof.duration, 3) == {0.5: 4.6, 1.0: 2.8, 1.5: 2.089}[limit]
    assert prof.final_angle == 0.0 and prof.angle(prof.duration) == 0.0
    t = np.linspace(0.0, prof.duration, 2001)
    assert np.max(np.abs(prof.accel(t))) == limit  # the hard limit is used, and not exceeded
    check_profile(
        prof, dict(theta0=-2.3, omega0=1.0, theta1=0.0, max_rate=limit, max_accel=limit, omega1=0.0, wrap=wrap)
    )


def test_paper_case_phases():
    # 1.5: speed up 1 -> 1.5 (1/3 s), cruise, brake 1.5 -> 0 (1 s).
    prof = kp.rotation_profile(-2.3, 1.0, 0.0, max_rate=1.5, max_accel=1.5)
    np.testing.assert_allclose(prof.phase_starts, [0.0, 1 / 3, 94 / 45 - 1, 94 / 45], rtol=1e-12)
    assert prof.phase_accels.tolist() == [1.5, 0.0, -1.5, 0.0]
    # 0.5: omega0 above the limit, so it slows down first (1 s), cruises, brakes (1 s).
    prof = kp.rotation_profile(-2.3, 1.0, 0.0, max_rate=0.5, max_accel=0.5)
    np.testing.assert_allclose(prof.phase_starts, [0.0, 1.0, 3.6, 4.6], rtol=1e-12)
    assert prof.phase_accels.tolist() == [-0.5, 0.0, -0.5, 0.0]
    assert prof.phase_rates.tolist() == [1.0, 0.5, 0.5, 0.0]


# ---------------------------------------------------------------------------------------
# Optimality against the oracle, and the profile itself
# ---------------------------------------------------------------------------------------
@seeded(2500)
@given(p=problems())
def test_duration_is_minimal_by_reachability_oracle(p):
    assert_minimal(p)


def assert_minimal(p):
    """The oracle finds no target reachable 1e-9 (relative) earlier, and the chosen one by then."""
    prof = make(p)
    total = prof.duration
    theta0, v0, v1 = p["theta0"], p["omega0"], p["omega1"]
    vmax, acc = p["max_rate"], p["max_accel"]
    d = prof.final_angle - theta0
    # Distance slack: rounding of the absolute angles and of the problem's own distance
    # scales (v*T, and v^2/a: a 1e-300 rad offset is lost in v^2/a + a*d).
    v_scale = max(vmax, abs(v0))
    tol = 1e-11 * (v_scale * total + abs(d) + abs(theta0) + v_scale**2 / acc)
    # No target is reachable strictly earlier (1e-9 relative)...
    lo, hi = reach_by(total * (1 - 1e-9) - 1e-12, v0, v1, vmax, acc)
    if p["wrap"]:  # the first theta1 + 2*pi*k above lo must lie beyond hi
        k = math.ceil((theta0 + lo + tol - p["theta1"]) / TWO_PI) if lo < hi else 0
        first = p["theta1"] + TWO_PI * k - theta0
        assert not (lo + tol < first < hi - tol), (total, lo, hi, first)
    else:
        assert not (lo + tol < p["theta1"] - theta0 < hi - tol), (total, lo, hi)
    # ...and the chosen one is reachable by then (1e-9 relative).
    lo, hi = reach_by(total * (1 + 1e-9) + 1e-12, v0, v1, vmax, acc)
    assert lo - tol <= d <= hi + tol


@seeded(2000)
@given(p=problems())
def test_profile_ends_on_target_and_respects_limits(p):
    check_profile(make(p), p)


@seeded(400)
@given(p=problems(omega1_zero=True, wrap=False), fractions=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=4))
def test_replanning_from_intermediate_states_keeps_the_arrival_time(p, fractions):
    # Bellman: the rest of an optimal profile is optimal from any state along it. With
    # omega1 = 0 the minimum time is continuous in the start state, so rounding in the
    # intermediate state moves the answer by at most ~sqrt(rounding) (a tangential arrival).
    prof = make(p)
    total = prof.duration
    for f in fractions:
        t = f * total
        rest = kp.rotation_profile(
            prof.angle(t), prof.rate(t), prof.final_angle, max_rate=p["max_rate"], max_accel=p["max_accel"], wrap=False
        )
        scale = max(p["max_rate"], abs(p["omega0"])) * total + abs(p["theta0"]) + abs(p["theta1"])
        tol = 1e-9 * total + 4 * math.sqrt(1e-15 * scale / p["max_accel"]) + 1e-300  # (subnormal rates)
        assert rest.duration == pytest.approx(total - t, abs=tol)


# ---------------------------------------------------------------------------------------
# Wrapping
# ---------------------------------------------------------------------------------------
@seeded(400)
@given(p=problems(wrap=True, omega1_zero=True), k=st.integers(-3, 3))
def test_wrap_target_shifted_by_turns_takes_the_same_time(p, k):
    prof = make(p)
    shifted = make(dict(p, theta1=p["theta1"] + TWO_PI * k))
    # Adding 2*pi*k rounds the target by ~1e-16 * |theta1 + 2*pi*k|; arriving tangentially
    # (e.g. from rest at a target 1e-15 away: T = 2*sqrt(d/a)) the time moves by its sqrt.
    # (With omega1 != 0 of omega0's sign the minimum time jumps where a single ramp ends
    # exactly on the target -- a hair short means reversing -- so rounding is not benign.)
    rounding = 1e-15 * (abs(p["theta0"]) + abs(p["theta1"]) + TWO_PI * abs(k))
    tol = 1e-9 * prof.duration + 1e-12 + 4 * math.sqrt(rounding / p["max_accel"])
    assert shifted.duration == pytest.approx(prof.duration, abs=tol)
    if shifted.final_angle != pytest.approx(prof.final_angle, abs=1e-9 * (1 + abs(p["theta1"]))):
        # Only a genuine tie may flip with rounding (e.g. from pi at 0.05 rad/s, both ways
        # to 0.05 rad take 64.33 s): the other target must be as fast.
        other = make(dict(p, theta1=prof.final_angle, wrap=False))
        assert other.duration == pytest.approx(shifted.duration, abs=tol)


@seeded(300)
@given(p=problems(wrap=True))
def test_wrap_picks_the_fastest_of_all_turns(p):
    # Brute force over every turn that a stop-and-return could possibly beat.
    prof = make(p)
    d_stop = abs(p["omega1"] - p["omega0"]) * (p["omega0"] + p["omega1"]) / (2 * p["max_accel"])
    centre = round((p["theta0"] + d_stop - p["theta1"]) / TWO_PI)
    times = [make(dict(p, theta1=p["theta1"] + TWO_PI * k, wrap=False)).duration for k in range(centre - 6, centre + 7)]
    assert prof.duration == pytest.approx(min(times), rel=1e-12, abs=1e-12)


def test_wrap_goes_the_long_way_only_when_faster():
    # Spinning at 3 rad/s towards +: braking alone takes 4.5 rad, so 2*pi - 0.5 ahead beats
    # stopping and coming back to -0.5.
    fast = kp.rotation_profile(0.0, 3.0, -0.5, max_rate=3.0, max_accel=1.0)
    near = kp.rotation_profile(0.0, 3.0, -0.5, max_rate=3.0, max_accel=1.0, wrap=False)
    assert fast.final_angle == pytest.approx(TWO_PI - 0.5, abs=1e-15)
    assert fast.duration < near.duration
    assert fast.duration == pytest.approx(3.0 + (TWO_PI - 0.5 - 4.5) / 3.0, rel=1e-12)
    assert near.duration == pytest.approx(3.0 + 2 * math.sqrt(5.0), rel=1e-12)  # stop, then triangle back
    # Slowly turning, the short way back wins.
    slow = kp.rotation_profile(0.0, 0.5, -0.5, max_rate=3.0, max_accel=1.0)
    assert slow.final_angle == -0.5
    # Very fast: many turns ahead (more than the nearest two candidates matter).
    spin = kp.rotation_profile(0.0, 20.0, 0.0, max_rate=20.0, max_accel=1.0)
    assert spin.final_angle == pytest.approx(TWO_PI * round(200.0 / TWO_PI), abs=1e-12)
    assert spin.final_angle > 10 * TWO_PI


def test_wrap_exact_tie_goes_the_positive_way():
    for theta1 in (math.pi, -math.pi, 3 * math.pi):
        prof = kp.rotation_profile(0.0, 0.0, theta1, max_rate=1.0, max_accel=1.0)
        assert prof.final_angle == pytest.approx(math.pi, abs=1e-15)
    back = kp.rotation_profile(0.0, 0.0, -math.pi, max_rate=1.0, max_accel=1.0, wrap=False)
    assert back.duration == kp.rotation_profile(0.0, 0.0, math.pi, max_rate=1.0, max_accel=1.0).duration


# ---------------------------------------------------------------------------------------
# Stretching to a longer duration
# ---------------------------------------------------------------------------------------
@seeded(1200)
@given(p=problems(), stretch=st.one_of(st.sampled_from([0.0, 1e-9, 1.0]), st.floats(0.0, 5.0)), extra=st.floats(0, 3))
def test_stretched_arrives_exactly_then_within_limits(p, stretch, extra):
    prof = make(p)
    assert_stretched(p, prof.duration * (1 + stretch) + extra)


def assert_stretched(p, want):
    """Exact duration (or the earliest feasible one after it), end state and limits."""
    prof = make(p)
    slow = prof.stretched(want)
    assert slow.final_angle == prof.final_angle and slow.final_rate == prof.final_rate
    assert slow.max_rate == prof.max_rate and slow.max_accel == prof.max_accel
    check_profile(slow, p)
    v0, v1 = p["omega0"], p["omega1"]
    if slow.duration != want:
        # Only possible when both end rates have the same sign (see stretched's Notes);
        # then nothing arrives in [want, slow.duration) and it is the earliest after.
        assert v0 * v1 > 0 and slow.duration > want
        d = prof.final_angle - p["theta0"]
        ts = np.linspace(want, slow.duration * (1 - 1e-9), 200)
        dmin, dmax, ok = reach_at(ts, v0, v1, p["max_rate"], p["max_accel"])
        v_scale = max(p["max_rate"], abs(v0))
        tol = 1e-11 * (v_scale * slow.duration + abs(d) + abs(p["theta0"]) + v_scale**2 / p["max_accel"])
        assert np.all(~ok | (d < dmin + tol) | (d > dmax - tol))


@seeded(800)
@given(p=problems())
def test_stretched_at_the_minimum_is_the_original(p):
    assert_rebuilt_at_minimum(p)


def assert_rebuilt_at_minimum(p):
    prof = make(p)
    assert prof.stretched(prof.duration) is prof
    # The stretch's own closed form, run at T_min, rebuilds the optimal profile. Where the
    # optimum touches its limit tangentially the cruise rate is only sqrt-conditioned.
    rebuilt = _stretch(prof, prof.duration)
    assert rebuilt.duration == prof.duration
    t = np.linspace(0.0, prof.duration, 501)
    scale = max(p["max_rate"], abs(p["omega0"]))
    # (the square root of the ~1e-14 rounding slack bounds it; 1e-8 is typical.)
    np.testing.assert_allclose(rebuilt.rate(t), prof.rate(t), rtol=0, atol=2e-6 * scale)
    np.testing.assert_allclose(rebuilt.angle(t), prof.angle(t), rtol=0, atol=2e-6 * scale * (1 + prof.duration))


# Cases that broke earlier versions (found by long randomised runs of the properties above).
SCENARIOS = {
    # Rates so small that their squares underflow: only the explicit single ramp survives.
    "underflowing-rates": dict(
        theta0=0.0, omega0=3.58e-273, theta1=0.0, max_rate=0.5, max_accel=0.5, omega1=-4.77e-278
    ),
    "tiny-start-rate": dict(theta0=0.0, omega0=5e-13, theta1=0.0, max_rate=0.5, max_accel=0.25, omega1=0.0),
    # A small correction at full speed: vp - w0 cancels unless taken as (vp^2 - w0^2)/(vp + w0).
    "full-speed-correction": dict(theta0=0.0, omega0=-18.0, theta1=-1e-6, max_rate=18.0, max_accel=0.05, omega1=-18.0),
    "near-full-speed-correction": dict(
        theta0=0.0, omega0=-17.99, theta1=-1e-6, max_rate=18.0, max_accel=0.05, omega1=-17.99
    ),
    "full-speed-stop": dict(
        theta0=0.0, omega0=-13.99986, theta1=-0.03135984320000649, max_rate=14.0, max_accel=0.0625, omega1=-14.0
    ),
    # An ill-conditioned peak (sqrt of a cancelled radicand) that clamping made look faster.
    "garbage-peak": dict(
        theta0=0.0,
        omega0=5.56245285387446e-09,
        theta1=5.557919238281127,
        max_rate=5.5624528538744595,
        max_accel=0.5,
        omega1=2.3575239634585112,
    ),
    # A minimum time 1e-12 below |w1 - w0| / a made the stretch see no room at T_min.
    "minimum-below-ramp-time": dict(
        theta0=5.0, omega0=-0.025390625, theta1=4.999935531616211, max_rate=0.05078125, max_accel=5.0, omega1=0.0
    ),
    # A start 1e-289 rad from the target: the duration-0 profile must still remember theta0.
    "subnormal-offset": dict(
        theta0=1.6951794156247478e-289, omega0=0.25, theta1=TWO_PI, max_rate=0.5, max_accel=0.5, omega1=0.25, wrap=True
    ),
    # Exactly a single ramp above max_rate, same-sign rates: any later duration is a gap.
    "stop-ramp-gap": dict(
        theta0=4.0, omega0=0.5078125, theta1=4.00787353515625, max_rate=0.5, max_accel=0.5, omega1=0.5
    ),
    "cruising-gap": dict(theta0=0.0, omega0=-0.5, theta1=0.0, max_rate=0.5, max_accel=0.125, omega1=-0.5),
    # Over-speed the other way with a long cruise: oracle slack must scale with a*t.
    "wrap-tie-flipped-by-rounding": dict(
        theta0=math.pi, omega0=0.05, theta1=0.05 + 2 * TWO_PI, max_rate=0.05, max_accel=0.05, omega1=0.0, wrap=True
    ),
    "over-speed-full-turn": dict(theta0=0.0, omega0=-0.1, theta1=TWO_PI, max_rate=0.05, max_accel=17.0, omega1=-0.05),
}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_regression_scenarios(name):
    p = dict(dict(wrap=False), **SCENARIOS[name])
    prof = make(p)
    check_profile(prof, p)
    assert_minimal(p)
    assert_rebuilt_at_minimum(p)
    for want in (prof.duration * (1 + 1e-9), prof.duration + 1e-12, prof.duration + 1.0, 2 * prof.duration + 3.0):
        assert_stretched(p, want)


@pytest.mark.parametrize("rate", [-17.99, -17.9, 17.999, 9.0])
def test_small_correction_near_full_speed_lands_to_rounding_of_the_correction(rate):
    # 1e-6 rad more than coasting at 18 rad/s-ish: the two ramps differ from the start rate
    # by ~1e-9, so vp - w0 must not be formed by cancellation (error ~1e-6 relative).
    prof = kp.rotation_profile(0.0, rate, math.copysign(1e-6, rate), max_rate=18.0, max_accel=0.05, omega1=rate)
    dur = np.diff(prof.phase_starts)
    steps = dur * (prof.phase_rates[:-1] + 0.5 * prof.phase_accels[:-1] * dur)
    assert abs(steps.sum() - prof.final_angle) <= 1e-12 * 1e-6
    assert prof.duration == pytest.approx(1e-6 / abs(rate), rel=1e-6)


@pytest.mark.parametrize(
    ("name", "omega0", "theta1", "want", "cruise"),
    [
        ("towards", 0.0, 2.0, 4.5, 0.5),  # 3 s at the limit; 4.5 s cruises at 0.5 rad/s
        ("towards-moving", 1.0, 2.0, 4.0, None),
        ("away", -1.0, 1.0, 8.0, None),  # reverse first, then a slower approach
        ("above-max-rate", 3.0, 10.0, 12.0, None),  # slow down first, then cruise lower
        ("above-max-rate-overshoot", 3.0, 1.0, 20.0, None),  # must overshoot, comes back slower
    ],
)
def test_stretched_named_cases(name, omega0, theta1, want, cruise):
    p = dict(theta0=0.0, omega0=omega0, theta1=theta1, max_rate=1.0, max_accel=1.0, omega1=0.0, wrap=False)
    prof = make(p)
    assert prof.duration < want
    slow = prof.stretched(want)
    assert slow.duration == want
    check_profile(slow, p)
    if cruise is not None:
        assert slow.phase_rates.tolist() == [0.0, cruise, cruise, 0.0]
    # Genuinely slower, not "arrive early and hold": still moving just before the end.
    assert slow.angle(want * (1 - 1e-3)) != slow.final_angle
    assert abs(slow.rate(want * (1 - 1e-3))) > 0.0
    assert slow.stretched(want) is slow


def test_stretched_unreachable_duration_returns_the_earliest_feasible():
    # Start and end at 1 rad/s, 0.5 rad ahead: in 1 s the motion covers at least 0.75 rad
    # (slow to 0.5 and back). The earliest exact arrival after that reverses to
    # -1/sqrt(2) rad/s and takes 2 + sqrt(2) s.
    prof = kp.rotation_profile(0.0, 1.0, 0.5, max_rate=2.0, max_accel=1.0, omega1=1.0, wrap=False)
    assert prof.duration < 0.6
    slow = prof.stretched(1.0)
    assert slow.duration == pytest.approx(2 + math.sqrt(2), rel=1e-12)
    assert np.min(slow.phase_rates) == pytest.approx(-1 / math.sqrt(2), rel=1e-12)
    p = dict(theta0=0.0, omega0=1.0, theta1=0.5, max_rate=2.0, max_accel=1.0, omega1=1.0, wrap=False)
    check_profile(slow, p)
    # Inside the first window [T_min, 2 - sqrt(2)] it still arrives exactly on time.
    assert prof.stretched(0.58).duration == 0.58


def test_a_stretched_profile_can_be_retimed_shorter_down_to_the_minimum():
    prof = kp.rotation_profile(0.3, -0.7, 2.0, max_rate=1.0, max_accel=2.0, omega1=0.25)
    slow = prof.stretched(prof.duration + 2.0)
    middle = slow.stretched(prof.duration + 1.0)
    np.testing.assert_allclose(middle.phase_starts, prof.stretched(prof.duration + 1.0).phase_starts, rtol=1e-12)
    back = slow.stretched(prof.duration)
    assert back.duration == prof.duration
    for name in ("phase_starts", "phase_accels", "phase_angles", "phase_rates"):
        np.testing.assert_array_equal(getattr(back, name), getattr(prof, name))
    with pytest.raises(kp.InvalidInputError, match="minimum duration"):
        slow.stretched(prof.duration * (1 - 1e-9))


def test_duration_keyword_equals_stretched():
    kwargs = dict(max_rate=1.0, max_accel=2.0, omega1=0.25)
    prof = kp.rotation_profile(0.3, -0.7, 2.0, **kwargs)
    slow = kp.rotation_profile(0.3, -0.7, 2.0, duration=prof.duration + 1.5, **kwargs)
    ref = prof.stretched(prof.duration + 1.5)
    for name in ("phase_starts", "phase_accels", "phase_angles", "phase_rates"):
        np.testing.assert_array_equal(getattr(slow, name), getattr(ref, name))


@pytest.mark.parametrize("bad", [-1.0, 0.5, math.nan, math.inf, "long"])
def test_stretched_rejects_short_or_bad_durations(bad):
    prof = kp.rotation_profile(0.0, 0.0, 2.0, max_rate=1.0, max_accel=1.0)  # 3 s
    with pytest.raises(kp.InvalidInputError, match="duration"):
        prof.stretched(bad)
    with pytest.raises(kp.InvalidInputError, match="duration"):
        kp.rotation_profile(0.0, 0.0, 2.0, max_rate=1.0, max_accel=1.0, duration=bad)
    with pytest.raises(kp.InvalidInputError, match=r"minimum duration 3\.0"):
        prof.stretched(3.0 * (1 - 1e-9))
    assert prof.stretched(3.0 * (1 - 1e-14)) is prof  # rounding of the minimum is accepted


# ---------------------------------------------------------------------------------------
# Evaluation: shapes, scalars, clamping, immutability
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("shape", [(), (5,), (3, 4)])
def test_evaluation_is_vectorised_and_equals_a_loop(shape):
    prof = kp.rotation_profile(0.2, 2.5, -1.0, max_rate=1.0, max_accel=0.8, omega1=0.3)
    rng = np.random.default_rng(7)
    t = rng.uniform(-1.0, prof.duration + 2.0, size=shape)
    for method in (prof.angle, prof.rate, prof.accel):
        out = method(t)
        loop = np.array([method(float(x)) for x in np.ravel(t)]).reshape(shape)
        if shape == ():
            assert isinstance(out, float)
        else:
            assert isinstance(out, np.ndarray) and out.shape == shape and out.dtype == np.float64
        np.testing.assert_array_equal(out, loop)
    assert isinstance(prof.angle(1), float) and isinstance(prof.rate([0.5]), np.ndarray)


def test_clamping_before_start_and_continuation_after_end():
    prof = kp.rotation_profile(1.0, -0.5, 2.0, max_rate=1.0, max_accel=1.0, omega1=0.4, wrap=False)
    assert prof.angle(-3.0) == 1.0 and prof.rate(-3.0) == -0.5 and prof.accel(-3.0) == 1.0
    end = prof.duration
    assert prof.angle(end + 2.0) == pytest.approx(2.0 + 0.8, abs=1e-12)
    assert prof.rate(end + 2.0) == 0.4 and prof.accel(end + 2.0) == 0.0
    hold = kp.rotation_profile(1.0, -0.5, 2.0, max_rate=1.0, max_accel=1.0, wrap=False)
    assert hold.angle(hold.duration + 100.0) == 2.0


def test_already_there_is_an_empty_profile():
    # (0.7 + 2*pi rounds to a target 1e-16 off; multiples of 2*pi from 0 are exact.)
    prof = kp.rotation_profile(0.0, 0.0, 2 * TWO_PI, max_rate=1.0, max_accel=1.0)
    assert prof.duration == 0.0 and prof.final_angle == 0.0 and prof.phase_starts.tolist() == [0.0]
    assert prof.angle(5.0) == 0.0 and prof.rate(5.0) == 0.0
    moving = kp.rotation_profile(0.7, 0.5, 0.7, max_rate=1.0, max_accel=1.0, omega1=0.5, wrap=False)
    assert moving.duration == 0.0 and moving.angle(2.0) == 1.7


def test_profile_is_immutable_and_has_a_repr():
    prof = kp.rotation_profile(-2.3, 1.0, 0.0, max_rate=1.5, max_accel=1.5)
    with pytest.raises(AttributeError):
        prof.duration = 1.0
    with pytest.raises(AttributeError):
        prof.foo = 1
    with pytest.raises(ValueError, match="read-only"):
        prof.phase_accels[0] = 0.0
    text = repr(prof)
    assert text.startswith("RotationProfile(duration=2.08889") and "phases=3" in text and "max_rate=1.5" in text


def test_docstring_examples_run():
    result = doctest.testmod(rotation, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 10 and result.failed == 0


# ---------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------
GOOD = dict(theta0=0.0, omega0=0.0, theta1=1.0, max_rate=1.0, max_accel=1.0)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (dict(theta0=math.nan), "theta0: expected a finite number"),
        (dict(theta0=math.inf), "theta0: expected a finite number"),
        (dict(omega0=-math.inf), "omega0: expected a finite number"),
        (dict(theta1=math.nan), "theta1: expected a finite number"),
        (dict(theta1="north"), "theta1: expected a finite number"),
        (dict(theta1=[1.0, 2.0]), "theta1: expected a finite number"),
        (dict(max_rate=0.0), "max_rate: expected a finite number > 0"),
        (dict(max_rate=-1.0), "max_rate: expected a finite number > 0"),
        (dict(max_rate=math.inf), "max_rate: expected a finite number > 0"),
        (dict(max_rate=math.nan), "max_rate: expected a finite number > 0"),
        (dict(max_accel=0.0), "max_accel: expected a finite number > 0"),
        (dict(max_accel=-2.0), "max_accel: expected a finite number > 0"),
        (dict(max_accel=math.nan), "max_accel: expected a finite number > 0"),
        (dict(omega1=1.5), r"omega1: expected \|omega1\| <= max_rate = 1.0 rad/s, got 1.5"),
        (dict(omega1=-1.0000001), "omega1: expected"),
        (dict(omega1=math.nan), "omega1: expected a finite number"),
        (dict(wrap="yes"), "wrap: expected True or False"),
        (dict(duration=math.nan), "duration: expected a finite number"),
    ],
)
def test_bad_input_raises_naming_the_argument(change, match):
    kwargs = dict(GOOD, **change)
    with pytest.raises(kp.InvalidInputError, match=match):
        kp.rotation_profile(kwargs.pop("theta0"), kwargs.pop("omega0"), kwargs.pop("theta1"), **kwargs)


def test_limits_are_keyword_only_and_required():
    with pytest.raises(TypeError):
        kp.rotation_profile(0.0, 0.0, 1.0, 1.0, 1.0)
    with pytest.raises(TypeError):
        kp.rotation_profile(0.0, 0.0, 1.0, max_rate=1.0)


@pytest.mark.parametrize("bad", [math.nan, [0.0, math.inf], "soon"])
def test_bad_times_raise(bad):
    prof = kp.rotation_profile(**GOOD)
    for method in (prof.angle, prof.rate, prof.accel):
        with pytest.raises(kp.InvalidInputError, match="t: expected"):
            method(bad)


def test_omega1_at_the_limit_and_omega0_far_above_are_accepted():
    prof = kp.rotation_profile(0.0, -5.0, 1.0, max_rate=1.0, max_accel=2.0, omega1=-1.0, wrap=False)
    check_profile(prof, dict(theta0=0.0, omega0=-5.0, theta1=1.0, max_rate=1.0, max_accel=2.0, omega1=-1.0, wrap=False))


def test_one_time_is_evaluated_exactly_like_an_array_of_times():
    rng = np.random.default_rng(21)
    for _ in range(200):
        prof = kp.rotation_profile(
            rng.uniform(-3, 3),
            rng.uniform(-1, 1),
            rng.uniform(-3, 3),
            max_rate=rng.uniform(0.5, 3),
            max_accel=rng.uniform(0.5, 3),
        )
        times = [*rng.uniform(-1.0, prof.duration + 1.0, 10), 0.0, prof.duration]
        angles, rates = prof.angle(np.array(times)), prof.rate(np.array(times))
        for t, a, r in zip(times, angles, rates):
            assert prof.angle(float(t)) == a and prof.rate(float(t)) == r
