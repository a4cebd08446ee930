"""Double-integrator steering: the paper's table, a dense-search oracle, batching, bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import kinoplan as kp
from kinoplan._jit import njit
from kinoplan._poly import BIQUADRATIC_CONDITION, depressed_quartic_candidates_scalar, nearly_biquadratic
from kinoplan.dynamics.double_integrator import (
    FIFTH_MARGIN,
    _best_of_four,
    _cost_at_scalar,
    _equal_states,
    _quartic_of,
    cost_at,
    cost_exceeds,
    solve_pair,
    solve_scalars,
    solve_scalars_two,
    solve_tau,
)

PAPER_START = [2.3, -2.3, 1.0, -1.0]
PAPER_GOAL = [0.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize(
    ("r", "tau", "umax"),
    [
        (1.5, 6.9187936337, 1.2253000912634624),
        (1.0, 6.05276367644, 1.467295152420136),
        (0.5, 4.84707681233, 1.997746119057331),
    ],
)
def test_paper_translational_table(r, tau, umax):
    model = kp.DoubleIntegrator(r)
    assert float(model.arrival_time(PAPER_START, PAPER_GOAL)) == pytest.approx(tau, abs=1e-9)
    traj = model.steer(PAPER_START, PAPER_GOAL)
    assert traj.max_control() == pytest.approx(umax, rel=1e-9)
    np.testing.assert_allclose(traj.end, PAPER_GOAL, atol=1e-9)
    np.testing.assert_allclose(traj.start, PAPER_START, atol=1e-12)


_TAU_GRID = np.geomspace(1e-4, 400.0, 40001)


def _dense_oracle(x0, x1, r):
    """Global minimum of c(tau) by a dense log grid, then three zooms: each a grid of
    2001 durations over the two cells around the previous grid's minimum (the bracket
    shrinks 1000-fold per zoom, to ~1e-12 of tau in all; a grid, unlike a golden-section
    search, needs c to be unimodal in none of them)."""
    taus = _TAU_GRID
    for zoom in range(4):
        c = cost_at(x0[None], x1[None], taus, r)
        k = int(np.argmin(c))
        if zoom == 3:
            return float(taus[k]), float(c[k])
        taus = np.linspace(taus[max(k - 1, 0)], taus[min(k + 1, taus.size - 1)], 2001)


# A discrete {-1, 0, 1} mix next to continuous values hits ties, zeros and symmetric cases.
# (Magnitudes below 1e-6 are covered by test_equal_and_nearly_coincident_states_never_nan;
# the dense grid here starts at 1e-4 s.)
coord = st.one_of(
    st.sampled_from([-1.0, 0.0, 1.0]), st.floats(-10, 10, allow_nan=False).filter(lambda v: v == 0 or abs(v) > 1e-3)
)
state = st.tuples(coord, coord, coord, coord).map(np.array)


@settings(max_examples=1500, deadline=None, derandomize=True)
@given(state, state, st.sampled_from([0.1, 0.5, 1.0, 1.5, 4.0]))
def test_global_minimum_against_dense_oracle(x0, x1, r):
    tau, cost = solve_tau(x0, x1, r)
    assert np.isfinite(tau) and np.isfinite(cost)
    if np.array_equal(x0, x1):
        assert tau == 0.0 and cost == 0.0
        return
    _, c_or = _dense_oracle(x0, x1, r)
    # Never worse than the best the dense search finds; the minimiser agrees unless c is flat.
    assert cost <= c_or * (1 + 1e-10) + 1e-12
    assert cost >= c_or * (1 - 1e-6)
    # Stationarity: dc/dtau = 0 at an interior optimum.
    h = 1e-6 * max(tau, 1e-3)
    slope = (cost_at(x0, x1, tau + h, r) - cost_at(x0, x1, tau - h, r)) / (2 * h)
    assert abs(slope) < 1e-4 * max(1.0, cost / tau)


def test_quartic_with_three_positive_roots_picks_global_minimum():
    # b > 0 lets the quartic have three positive roots; find such pairs and compare.
    rng = np.random.default_rng(7)
    x0 = rng.uniform(-5, 5, (20000, 4))
    x1 = rng.uniform(-5, 5, (20000, 4))
    # Parallel velocities (moving through the target region) create two local minima of c.
    x1[:, 2:] = x0[:, 2:] * rng.uniform(0.5, 3.0, (20000, 1))
    taus = np.geomspace(1e-3, 200, 4001)
    c = cost_at(x0[:, None], x1[:, None], taus[None], 0.5)
    interior_minima = np.sum((c[:, 1:-1] < c[:, :-2]) & (c[:, 1:-1] < c[:, 2:]), axis=1)
    two = np.flatnonzero(interior_minima >= 2)
    assert two.size > 10, "the sweep should contain pairs with two local minima"
    _, cost = solve_tau(x0[two], x1[two], 0.5)
    assert np.all(cost <= c[two].min(axis=1) * (1 + 1e-12))


def test_equal_and_nearly_coincident_states_never_nan():
    model = kp.DoubleIntegrator(0.5)
    x = np.array([1.0, 2.0, 0.0, 0.0])
    assert model.arrival_time(x, x) == 0.0 and model.cost(x, x) == 0.0
    for eps in [1e-15, 1e-12, 1e-9, 1e-6]:
        y = x + [eps, -eps, 0.0, 0.0]
        tau, cost = model.solve(x, y)
        assert np.isfinite(tau) and tau > 0 and np.isfinite(cost)
        a = float(np.sum((y[:2] - x[:2]) ** 2))  # the displacement actually represented
        assert tau == pytest.approx((36 * 0.5 * a) ** 0.25, rel=1e-9)
    moving = np.array([0.0, 0.0, 1.0, 0.0])
    # Same position, different velocity: tau* = 2 sqrt(r q) in closed form.
    other = np.array([0.0, 0.0, -1.0, 0.5])
    q = 1.0 + (-1.0) + 1.25
    assert float(model.arrival_time(moving, other)) == pytest.approx(2 * math.sqrt(0.5 * q), rel=1e-12)


@pytest.mark.parametrize(
    "shape0,shape1", [((4,), (4,)), ((5, 4), (4,)), ((3, 1, 4), (1, 6, 4)), ((2, 3, 4), (2, 3, 4))]
)
def test_broadcast_shapes_and_batch_equals_loop(shape0, shape1):
    rng = np.random.default_rng(1)
    x0 = rng.normal(0, 3, shape0)
    x1 = rng.normal(0, 3, shape1)
    model = kp.DoubleIntegrator(0.7)
    tau = model.arrival_time(x0, x1)
    cost = model.cost(x0, x1)
    expected = np.broadcast_shapes(shape0[:-1], shape1[:-1])
    assert np.shape(tau) == expected and np.shape(cost) == expected
    b0, b1 = np.broadcast_arrays(x0, x1)
    for idx in np.ndindex(expected):
        t1, c1 = model.solve(b0[idx], b1[idx])
        assert tau[idx] == t1 and cost[idx] == c1
        tj, cj = solve_pair(b0[idx], b1[idx], 0.7)  # compiled scalar kernel, same maths
        assert tj == pytest.approx(float(t1), rel=1e-12, abs=1e-14)
        assert cj == pytest.approx(float(c1), rel=1e-12)


def test_scalar_in_scalar_out():
    model = kp.DoubleIntegrator()
    assert np.ndim(model.arrival_time(PAPER_START, PAPER_GOAL)) == 0


@settings(max_examples=300, deadline=None, derandomize=True)
@given(state, state, st.sampled_from([0.2, 0.5, 1.5]))
def test_steer_joins_end_states_and_cost_matches_integral(x0, x1, r):
    model = kp.DoubleIntegrator(r)
    traj = model.steer(x0, x1, t0=3.0)
    assert traj.t0 == 3.0
    np.testing.assert_allclose(traj.state(traj.t0), x0, atol=1e-9)
    np.testing.assert_allclose(traj.state(traj.t_end), x1, atol=1e-9 * max(1.0, np.abs(x1).max()))
    cost = float(model.cost(x0, x1))
    assert traj.cost(r) == pytest.approx(cost, rel=1e-9, abs=1e-12)
    if traj.duration > 1e-6:
        # Trapezoid integral of 1 + r|u|^2 on a dense grid: an independent check of c(pi).
        t = np.linspace(traj.t0, traj.t_end, 20001)
        u = traj.control(t)
        assert np.trapezoid(1 + r * np.sum(u * u, axis=-1), t) == pytest.approx(cost, rel=1e-6)
        # Derivatives consistent: velocity is the derivative of position, u of velocity.
        s = traj.state(t)
        dt = t[1] - t[0]
        np.testing.assert_allclose(np.gradient(s[:, 0], dt)[5:-5], s[5:-5, 2], atol=1e-5 * (1 + np.abs(s[:, 2]).max()))
        np.testing.assert_allclose(np.gradient(s[:, 2], dt)[5:-5], u[5:-5, 0], atol=1e-5 * (1 + np.abs(u[:, 0]).max()))


def test_hard_limits_are_exact():
    model = kp.DoubleIntegrator(0.5, max_speed=2.0, max_accel=1.5)
    rng = np.random.default_rng(3)
    x0 = rng.uniform(-4, 4, (400, 4))
    x1 = rng.uniform(-4, 4, (400, 4))
    x0[:, 2:] *= 0.35  # end speeds inside the limit, so the edge decides
    x1[:, 2:] *= 0.35
    ok = model.within_limits(x0, x1)
    assert 0 < ok.sum() < ok.size
    for i in range(ok.size):
        traj = kp.DoubleIntegrator(0.5).steer(x0[i], x1[i])
        t = np.linspace(traj.t0, traj.t_end, 4001)
        s = traj.state(t)
        dense_v = np.linalg.norm(s[:, 2:], axis=-1).max()
        dense_u = np.linalg.norm(traj.control(t), axis=-1).max()
        assert traj.max_speed() >= dense_v - 1e-12 and traj.max_speed() <= dense_v + 1e-4
        assert traj.max_control() == pytest.approx(dense_u, rel=1e-9)
        assert ok[i] == ((traj.max_speed() <= 2.0 * (1 + 1e-12)) and (traj.max_control() <= 1.5 * (1 + 1e-12)))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"r": 0.0}, "r: expected a finite number > 0"),
        ({"r": -1.0}, "r: expected"),
        ({"r": float("nan")}, "r: expected"),
        ({"r": float("inf")}, "r: expected"),
        ({"r": "fast"}, "r: expected"),
        ({"r": 0.5, "max_speed": 0.0}, "max_speed"),
        ({"r": 0.5, "max_accel": -2.0}, "max_accel"),
    ],
)
def test_bad_model_parameters(kwargs, match):
    with pytest.raises(kp.InvalidInputError, match=match):
        kp.DoubleIntegrator(**kwargs)


@pytest.mark.parametrize(
    ("x0", "x1", "match"),
    [
        ([0, 0, 0], [0, 0, 0, 0], r"x0: expected shape \(\.\.\., 4\), got \(3,\)"),
        ([0, 0, 0, 0], [[0, 0, 0, 0, 0]], r"x1: expected shape \(\.\.\., 4\)"),
        ([0, 0, float("nan"), 0], [0, 0, 0, 0], "x0: expected finite values"),
        ([0, 0, 0, 0], [0, float("inf"), 0, 0], "x1: expected finite values"),
        (np.zeros((3, 4)), np.zeros((2, 4)), "expected shapes that broadcast"),
        ("abcd", [0, 0, 0, 0], "x0: expected an array of numbers"),
    ],
)
def test_bad_states(x0, x1, match):
    with pytest.raises(kp.InvalidInputError, match=match):
        kp.DoubleIntegrator(0.5).arrival_time(x0, x1)


def test_invalid_input_error_is_value_error():
    assert issubclass(kp.InvalidInputError, ValueError)


def _parity_pairs(rng, n):
    """Random, discrete {-1, 0, 1} and near-degenerate (almost equal, almost at rest,
    huge and tiny) pairs of states."""
    x0 = rng.normal(0.0, 3.0, (n, 4))
    x1 = rng.normal(0.0, 3.0, (n, 4))
    kind = rng.integers(0, 6, n)
    disc = kind == 1
    x0[disc] = rng.integers(-1, 2, (disc.sum(), 4))
    x1[disc] = rng.integers(-1, 2, (disc.sum(), 4))
    near = kind == 2
    x1[near] = x0[near] + rng.normal(0.0, 1e-7, (near.sum(), 4))
    rest = kind == 3
    x0[rest, 2:] = rng.normal(0.0, 1e-9, (rest.sum(), 2))
    x1[rest, 2:] = 0.0
    scale = kind == 4
    x1[scale] = x0[scale] * rng.choice([1e-6, 1e3], (scale.sum(), 1))
    same_pos = kind == 5
    x1[same_pos, :2] = x0[same_pos, :2]
    return x0, x1


@pytest.mark.parametrize("r", [0.02, 0.5, 2.0])
def test_solve_pair_matches_solve_tau_on_thousands_of_pairs(r):
    """The compiled one-pair solver and the vectorised one are the same maths: they agree
    on 4000 pairs per r, discrete and near-degenerate ones included. (This found a pair of
    nearly equal moving states where Ferrari's closed form was ill-conditioned and both
    paths, in different cases, returned a non-optimal tau*: costs up to 40 % too high.
    A fifth candidate, Newton from the biquadratic root sqrt(-P), fixed it.)"""
    rng = np.random.default_rng(int(r * 100))
    x0, x1 = _parity_pairs(rng, 4000)
    tau, cost = solve_tau(x0, x1, r)
    assert np.all(np.isfinite(tau)) and np.all(np.isfinite(cost))
    for k in range(x0.shape[0]):
        tj, cj = solve_pair(x0[k], x1[k], r)
        assert cj == pytest.approx(float(cost[k]), rel=1e-11, abs=1e-14), k
        # tau* can be a nearly double root (a minimum about to merge with an inflection):
        # conditioned like sqrt(eps) there, where the cost is flat.
        assert tj == pytest.approx(float(tau[k]), rel=1e-6, abs=1e-12), k
    costs = np.array([solve_pair(a, b, r)[1] for a, b in zip(x0, x1)])
    assert np.mean(np.abs(costs - cost) <= 1e-12 * cost) > 0.99  # and to rounding nearly always


@pytest.mark.parametrize("r", [0.02, 0.5, 2.0])
def test_two_solves_at_once_are_bit_identical_to_two_single_solves(r):
    """solve_scalars_two (what the planner's neighbour walks call, for speed) returns bit
    for bit what solve_scalars returns for each pair, over the parity pairs (discrete,
    nearly equal, resting, rescaled and equal-position ones), equal states included, in
    both orders."""
    rng = np.random.default_rng(int(r * 100) + 7)
    x0, x1 = _parity_pairs(rng, 2000)
    x1[::97] = x0[::97]  # equal states: tau* = 0, c* = 0
    steps = np.concatenate([x1[:, :2] - x0[:, :2], x0[:, 2:], x1[:, 2:]], axis=1)
    single = np.array([solve_scalars(*row, r) for row in steps])
    assert np.all(single[::97] == 0.0)
    for i, j in ((0, 1), (1, 0)):
        two = np.array([solve_scalars_two(*p, *q, r) for p, q in zip(steps[i::2], steps[j::2])])
        np.testing.assert_array_equal(two[:, :2], single[i::2])
        np.testing.assert_array_equal(two[:, 2:], single[j::2])
        # bit for bit (assert_array_equal takes -0.0 for 0.0)
        assert two[:, :2].tobytes() == single[i::2].tobytes()
        assert two[:, 2:].tobytes() == single[j::2].tobytes()


@pytest.mark.parametrize("r", [0.02, 0.5, 2.0])
def test_cost_exceeds_is_true_only_where_the_solve_finds_the_cost_above_the_limit(r):
    """cost_exceeds proves c* > limit: wherever it says so, the exact solve (what the
    planner's walks would otherwise run) finds a cost above the limit, over the parity
    pairs and equal states, at limits around the cost (ties, 1e-12 and 1e-9 either side,
    the degenerate 2 sqrt(r)|Δv|, 0 and infinity). And it is no stub: it proves nearly
    all random pairs whose cost is 10 % above the limit (nearly equal moving states,
    where the quartic cancels, are left to the solve)."""
    rng = np.random.default_rng(int(r * 100) + 11)
    x0, x1 = _parity_pairs(rng, 3000)
    x1[::89] = x0[::89]
    steps = np.concatenate([x1[:, :2] - x0[:, :2], x0[:, 2:], x1[:, 2:]], axis=1)
    cost = np.array([solve_scalars(*row, r)[1] for row in steps])
    dv = np.hypot(steps[:, 4] - steps[:, 2], steps[:, 5] - steps[:, 3])
    factors = (1.0, 1 - 1e-12, 1 + 1e-12, 1 - 1e-9, 1 + 1e-9, 1 / 1.01, 1 / 1.1, 0.5, 1.5)
    for f in factors:
        limits = cost * f
        got = np.array([cost_exceeds(*row, r, lim) for row, lim in zip(steps, limits)])
        assert np.all(cost[got] > limits[got]), f
        if f >= 1.0:
            assert not np.any(got), f
    for limits in (2.0 * np.sqrt(r) * dv, 2.0 * np.sqrt(r) * dv * (1 + 1e-7), np.zeros_like(cost)):
        got = np.array([cost_exceeds(*row, r, lim) for row, lim in zip(steps, limits)])
        assert np.all(cost[got] > limits[got])
    assert not any(cost_exceeds(*row, r, math.inf) for row in steps[:50])
    assert not any(cost_exceeds(*row, r, math.nan) for row in steps[:50])
    plain = np.concatenate([rng.normal(0.0, 3.0, (2000, 2)), rng.normal(0.0, 1.5, (2000, 4))], axis=1)
    cost = np.array([solve_scalars(*row, r)[1] for row in plain])
    for f, share in ((1 / 1.1, 0.9), (0.5, 0.97)):
        assert np.mean([cost_exceeds(*row, r, c * f) for row, c in zip(plain, cost)]) > share, f


@njit(cache=False)
def _five_candidate_solves(steps, r, out):
    """Per pair: the solve with the fifth candidate always tried (the rule before it was
    limited to nearly biquadratic quartics) in out[:, 0:2], whether the fifth won there in
    out[:, 2], and the solver's own answer in out[:, 3:5]."""
    for i in range(steps.shape[0]):
        dpx, dpy, v0x, v0y, v1x, v1y = steps[i]
        a, P, Q, S = _quartic_of(dpx, dpy, v0x, v0y, v1x, v1y, r)
        x0_, x1_, x2_, x3_, x4_ = depressed_quartic_candidates_scalar(P, Q, S)
        tau, c = _best_of_four(dpx, dpy, v0x, v0y, v1x, v1y, r, x0_, x1_, x2_, x3_)
        c5 = _cost_at_scalar(dpx, dpy, v0x, v0y, v1x, v1y, x4_, r)
        won = c5 < c * (1.0 - FIFTH_MARGIN)
        out[i, 0] = x4_ if won else tau
        out[i, 1] = c5 if won else c
        out[i, 2] = won and not _equal_states(a, v0x, v0y, v1x, v1y)
        out[i, 3], out[i, 4] = solve_scalars(dpx, dpy, v0x, v0y, v1x, v1y, r)
        if _equal_states(a, v0x, v0y, v1x, v1y):
            out[i, 0], out[i, 1] = 0.0, 0.0


def _quartic_coefficients(steps, r):
    """``(P, Q, S)`` of the stationarity quartic for rows ``(Δp, v0, v1)`` of ``steps``."""
    dp, v0, v1 = steps[:, :2], steps[:, 2:4], steps[:, 4:]
    q = np.sum(v0 * v0, axis=1) + np.sum(v0 * v1, axis=1) + np.sum(v1 * v1, axis=1)
    return -4.0 * r * q, 24.0 * r * np.sum(dp * (v0 + v1), axis=1), -36.0 * r * np.sum(dp * dp, axis=1)


@pytest.mark.parametrize("r", [0.02, 0.5, 2.0])
def test_the_fifth_candidate_is_needed_only_where_the_quartic_is_nearly_biquadratic(r):
    """The solvers try the fifth quartic candidate only where nearly_biquadratic holds.
    Over 600 000 pairs of nearly equal moving states (steps from 1e-12 to 10 m, velocity
    differences up to 1000 times the step) and the parity pairs, trying it everywhere
    gives bit for bit the same (tau*, c*), and where it wins the quartic is nearly
    biquadratic, by a margin: its larger ratio stays below a tenth of the threshold."""
    rng = np.random.default_rng(int(r * 1000) + 3)
    n = 200_000
    v = rng.uniform(-3.0, 3.0, (n, 2))
    scale = 10.0 ** rng.uniform(-12.0, 1.0, (n, 1))
    dp = rng.standard_normal((n, 2)) * scale
    w = v + rng.standard_normal((n, 2)) * scale * 10.0 ** rng.uniform(-3.0, 3.0, (n, 1))
    x0, x1 = _parity_pairs(rng, 4000)
    steps = np.concatenate(
        [np.concatenate([dp, v, w], axis=1), np.concatenate([x1[:, :2] - x0[:, :2], x0[:, 2:], x1[:, 2:]], axis=1)]
    )
    out = np.empty((steps.shape[0], 5))
    _five_candidate_solves(steps, r, out)
    assert out[:, 3:5].tobytes() == out[:, 0:2].tobytes()
    won = out[:, 2] > 0.0
    assert won.sum() > 500  # the case the fifth candidate exists for occurs
    P, Q, S = _quartic_coefficients(steps, r)
    with np.errstate(divide="ignore", invalid="ignore"):  # P = 0 at rest
        ratio = np.maximum(np.abs(S) / P**2, np.abs(Q) / np.abs(P) ** 1.5)
    assert np.all(nearly_biquadratic(P[won], Q[won], S[won]))
    assert np.max(ratio[won]) < 0.1 * BIQUADRATIC_CONDITION
    # And the test does cut: pairs of states across a field (18 m x 12 m, up to 3 m/s)
    # hardly ever form the fifth candidate.
    p0, p1 = rng.uniform((-9.0, -6.0), (9.0, 6.0), (2, 20_000, 2))
    u0, u1 = rng.uniform(-3.0, 3.0, (2, 20_000, 2))
    assert np.mean(nearly_biquadratic(*_quartic_coefficients(np.concatenate([p1 - p0, u0, u1], axis=1), r))) < 0.01
