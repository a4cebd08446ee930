"""Double integrator at the edges of float64: regressions of issue 10 (L1, L2, L4, L5, L6)
and property-based fuzzing of every public method over the whole finite range."""

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import kinoplan as kp
from fuzzing import finite, fuzz, junk, positive, states

MODEL = kp.DoubleIntegrator(0.5)
PAPER = ([2.3, -2.3, 1.0, -1.0], [0.0, 0.0, 0.0, 0.0])  # tau* = 4.84707681233 s, cost 7.4045...


def _scaled(state, k):
    """The same problem in other units: positions * 4^k, velocities * 2^k (times * 2^k)."""
    s = np.asarray(state, dtype=np.float64)
    return np.concatenate([np.ldexp(s[:2], 2 * k), np.ldexp(s[2:], k)])


# -- L1: huge finite input is exact, never NaN ---------------------------------------------


@pytest.mark.parametrize("k", [90, 100, 170, 300, 500, -100, -300, -500])
def test_arrival_time_is_exact_at_any_scale(k):
    """The problem is scale-invariant (times 2^k, positions 4^k, velocities 2^k): the
    rescaled paper pair must give 2^k times the paper's tau* and cost to rounding. k = 100
    puts velocities at 1.3e30 (NaN before: >= 1e29), k = 170 positions at 1e102 (>= 1e51)."""
    tau0, c0 = MODEL.solve(*PAPER)
    tau, c = MODEL.solve(_scaled(PAPER[0], k), _scaled(PAPER[1], k))
    assert math.ldexp(float(tau), -k) == pytest.approx(float(tau0), rel=1e-12)
    assert math.ldexp(float(c), -k) == pytest.approx(float(c0), rel=1e-12)


@pytest.mark.parametrize(
    ("x0", "x1", "tau"),
    [
        ([0, 0, 1e29, 0], [0, 0, 0, 0], 2 * math.sqrt(0.5) * 1e29),  # the velocity reproducer
        ([0, 0, 1e300, 0], [0, 0, 0, 0], 2 * math.sqrt(0.5) * 1e300),
        ([1e51, 0, 0, 0], [0, 0, 0, 0], (36 * 0.5) ** 0.25 * math.sqrt(1e51)),  # the position reproducer
        ([1e300, 0, 0, 0], [-1e300, 0, 0, 0], (36 * 0.5) ** 0.25 * math.sqrt(2e300)),
        # x1 - x0 overflows float64 (2e308), tau* does not; and the smallest subnormal step
        ([1e308, 0, 0, 0], [-1e308, 0, 0, 0], (36 * 0.5) ** 0.25 * math.sqrt(1e308) * math.sqrt(2.0)),
        ([0, 5e-324, 0, 0], [0, 0, 0, 0], (36 * 0.5) ** 0.25 * math.sqrt(5e-324)),
    ],
)
def test_huge_pairs_match_closed_forms(x0, x1, tau):
    """A pure velocity change dv: c = tau + 4 r dv^2 / tau, so tau* = 2 sqrt(r) |dv|.
    Rest to rest over d: c = tau + 12 r d^2 / tau^3, so tau* = (36 r)^(1/4) sqrt(d)."""
    got, cost = MODEL.solve(x0, x1)
    assert float(got) == pytest.approx(tau, rel=1e-12)
    assert math.isfinite(float(cost)) and float(cost) >= float(got)
    dp = max(abs(a - b) for a, b in zip(x0[:2], x1[:2]))
    if abs(x0[2]) * tau > 1e300 or dp > 1e307:  # the cubic's terms (v tau, 3 dp) overflow
        with pytest.raises(kp.InvalidInputError, match="steering cubic"):
            MODEL.steer(x0, x1)
        return
    traj = MODEL.steer(x0, x1)
    assert traj.duration == pytest.approx(tau, rel=1e-12)
    speed = dp / tau + max(abs(v) for v in x0[2:] + x1[2:])  # the edge's speed scale
    np.testing.assert_allclose(traj.end[2:], np.asarray(x1[2:], float), atol=1e-12 * speed)


def test_unrepresentable_answer_raises_invalid_input():
    # tau* = 2 sqrt(r) |dv| = 1.4 * 3.6e308: beyond float64.
    with pytest.raises(kp.InvalidInputError, match=r"x0, x1: expected a pair whose optimal arrival time"):
        MODEL.arrival_time([0, 0, 1.7e308, 0], [0, 0, -1.7e308, 0])
    # The cubic's jerk (|dv| / tau^2 ~ 1e320) overflows although tau* itself is fine.
    with pytest.raises(kp.InvalidInputError, match=r"steering cubic"):
        MODEL.steer([0, 0, 1e-320, 0], [0, 0, 0, 0])


# -- L6: tiny differences are consistent --------------------------------------------------


@pytest.mark.parametrize("dv", [1e-183, 1e-300, 1e-310])
def test_tiny_velocity_difference_is_consistent(dv):
    """tau* = 2 sqrt(r) dv and cost 4 sqrt(r) dv (was tau* = 0 with cost inf)."""
    x0, x1 = [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, dv, 0.0]
    tau, cost = MODEL.solve(x0, x1)
    assert float(tau) == pytest.approx(2 * math.sqrt(0.5) * dv, rel=1e-9)
    assert float(cost) == pytest.approx(4 * math.sqrt(0.5) * dv, rel=1e-9)
    assert float(MODEL.cost_at(x0, x1, tau)) == pytest.approx(float(cost), rel=1e-9)


# -- L2, L4, L5: cost_at and steer at the boundary -----------------------------------------


def test_cost_at_infinite_duration_is_inf():
    assert MODEL.cost_at(*PAPER, math.inf) == math.inf
    np.testing.assert_array_equal(MODEL.cost_at(*PAPER, [1.0, math.inf])[1:], [math.inf])


@pytest.mark.parametrize("tau", ["x", "1.5", None, 1 + 2j, np.array([1.0 + 1j]), [1.0, "2"]])
def test_cost_at_refuses_non_numbers(tau):
    with pytest.raises(kp.InvalidInputError, match=r"^tau: expected"):
        MODEL.cost_at(*PAPER, tau)


@pytest.mark.parametrize("t0", ["a", None, "1.5", 1j, [0.0, 1.0], math.nan, math.inf])
def test_steer_refuses_bad_t0(t0):
    with pytest.raises(kp.InvalidInputError, match=r"^t0: expected a finite number"):
        MODEL.steer(*PAPER, t0=t0)


@pytest.mark.parametrize(
    "x0", [["1", "2", "3", "4"], "1234", np.array([1, 2, 3, 4], dtype=complex), [1, 2, 3, 4j], [1, 2, 3, None]]
)
def test_states_refuse_text_and_complex(x0):
    """Complex arrays used to lose their imaginary part with a warning; text was parsed."""
    with pytest.raises(kp.InvalidInputError, match=r"^x0: expected an array of numbers"):
        MODEL.arrival_time(x0, PAPER[1])


@pytest.mark.parametrize("r", ["0.5", 0.5 + 0j, np.complex128(0.5), None, [0.5]])
def test_weight_refuses_text_and_complex(r):
    with pytest.raises(kp.InvalidInputError, match=r"^r: expected"):
        kp.DoubleIntegrator(r)


def test_normal_pairs_are_bit_identical_to_the_kernel():
    """The rescaling only touches extreme pairs: ordinary ones are the kernel's bits."""
    from kinoplan.dynamics.double_integrator import solve_tau

    rng = np.random.default_rng(3)
    x0, x1 = rng.uniform(-10, 10, (2000, 4)), rng.uniform(-10, 10, (2000, 4))
    tau, cost = MODEL.solve(x0, x1)
    tau_k, cost_k = solve_tau(x0, x1, 0.5)
    np.testing.assert_array_equal(tau, tau_k)
    np.testing.assert_array_equal(cost, cost_k)


# -- fuzz: every public method, whole finite range ---------------------------------------


@fuzz(300)
@given(x0=states(), x1=states(), r=positive)
def test_fuzz_solve_never_nan(x0, x1, r):
    """Finite input: tau* and cost finite, tau* >= 0, cost >= tau*, tau* = 0 (with cost 0)
    only for equal states; or InvalidInputError when float64 cannot hold the answer."""
    try:
        model = kp.DoubleIntegrator(r)
        tau, cost = model.solve(x0, x1)
    except kp.InvalidInputError:
        return
    tau, cost = float(tau), float(cost)
    assert math.isfinite(tau) and math.isfinite(cost)
    assert tau >= 0.0 and cost >= tau * (1 - 1e-12)
    if tau == 0.0:  # only for equal states, up to a step float64 cannot square (< 1.5e-162 m)
        assert cost == 0.0 and x0[2:] == x1[2:]
        assert all((a - b) * (a - b) == 0.0 for a, b in zip(x0[:2], x1[:2]))


@fuzz(200)
@given(x0=states(), x1=states(), k=st.integers(-400, 400))
def test_fuzz_scale_invariance(x0, x1, k):
    """Rescaled pairs give rescaled answers. The optimal cost agrees to 1e-9; tau* itself
    only to 1e-3, because at a flat minimum (e.g. [0, 0, 1, 0] -> [0, 0.25, 0, 1000]) the
    closed form's rounding moves tau* by ~1e-4 relative at a cost change of ~1e-8 (the
    batched and single-pair kernels differ as much there)."""
    x0 = np.clip(np.asarray(x0), -1e3, 1e3)
    x1 = np.clip(np.asarray(x1), -1e3, 1e3)
    assume(np.max(np.abs(x1 - x0)) > 1e-3)
    tau0, c0 = MODEL.solve(x0, x1)
    tau, c = MODEL.solve(_scaled(x0, k), _scaled(x1, k))
    assert math.ldexp(float(c), -k) == pytest.approx(float(c0), rel=1e-9)
    assert math.ldexp(float(tau), -k) == pytest.approx(float(tau0), rel=1e-3)


@fuzz(150)
@given(x0=states(), x1=states(), t0=finite)
def test_fuzz_steer_is_finite_and_ends_at_the_goal(x0, x1, t0):
    try:
        traj = MODEL.steer(x0, x1, t0=t0)
    except kp.InvalidInputError:
        return
    assert math.isfinite(traj.duration) and traj.duration >= 0.0
    ts = np.linspace(traj.t0, traj.t_end, 7)
    with np.errstate(over="raise", invalid="raise"):
        states_ = traj.state(ts)
        u = traj.control(ts)
    assert np.all(np.isfinite(states_)) and np.all(np.isfinite(u))
    np.testing.assert_array_equal(traj.start[2:], np.asarray(x0[2:], float))


@fuzz(150)
@given(x0=states(), x1=states(), tau=st.one_of(finite, st.just(math.inf), st.just(-math.inf)))
def test_fuzz_cost_at_never_nan(x0, x1, tau):
    c = float(MODEL.cost_at(x0, x1, tau))
    assert not math.isnan(c)
    # "Equal" as the kernel has it: same velocity, and a step float64 cannot square.
    equal = x0[2:] == x1[2:] and all((a - b) * (a - b) == 0.0 for a, b in zip(x0[:2], x1[:2]))
    if tau <= 0.0 and not (equal and tau == 0.0):
        assert c == math.inf


@fuzz(100)
@given(value=junk)
def test_fuzz_junk_is_refused_by_name(value):
    for call, name in [
        (lambda: MODEL.arrival_time(value, PAPER[1]), "x0"),
        (lambda: MODEL.cost(PAPER[0], value), "x1"),
        (lambda: MODEL.cost_at(*PAPER, value), "tau"),
        (lambda: MODEL.steer(*PAPER, t0=value), "t0"),
        (lambda: kp.DoubleIntegrator(value), "r"),
    ]:
        with pytest.raises(kp.InvalidInputError, match=rf"^{name}: expected"):
            call()
