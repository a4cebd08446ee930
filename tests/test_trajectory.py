"""Trajectory: evaluation, chaining, re-timing, exact functionals."""

import math

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.trajectory import representable


def _chain(seed=0, n=5):
    rng = np.random.default_rng(seed)
    states = rng.normal(0, 2, (n + 1, 4))
    times = np.concatenate([[1.5], 1.5 + np.cumsum(rng.uniform(0.2, 2.0, n))])
    return states, times, kp.Trajectory.from_states(states, times)


def test_from_states_interpolates_exactly_and_is_c1():
    states, times, traj = _chain()
    np.testing.assert_allclose(traj.state(times), states, atol=1e-12)
    eps = 1e-9
    left = traj.state(times[1:-1] - eps)
    right = traj.state(times[1:-1] + eps)
    np.testing.assert_allclose(left, right, atol=1e-7)
    assert traj.t0 == 1.5 and traj.n_edges == 5


@pytest.mark.parametrize("shape", [(), (7,), (3, 4)])
def test_shapes(shape):
    _, times, traj = _chain()
    t = np.full(shape, times[2] + 0.1)
    assert traj.state(t).shape == shape + (4,)
    assert traj.control(t).shape == shape + (2,)


def test_clamping_outside_the_time_range():
    states, times, traj = _chain()
    np.testing.assert_allclose(traj.state(times[0] - 5.0), states[0])
    np.testing.assert_allclose(traj.state(times[-1] + 5.0), states[-1], atol=1e-12)


def test_concatenate_after_and_shift_preserve_motion():
    _, times, traj = _chain()
    mid = 0.5 * (times[2] + times[3])
    rest = traj.after(mid)
    assert rest.t0 == pytest.approx(mid) and rest.t_end == traj.t_end
    t = np.linspace(mid, traj.t_end, 333)
    np.testing.assert_allclose(rest.state(t), traj.state(t), atol=1e-9)
    head = kp.Trajectory._trusted(traj.knots[:3], traj.coeffs[:2])
    tail = kp.Trajectory._trusted(traj.knots[2:], traj.coeffs[2:])
    joined = kp.Trajectory.concatenate([head, tail])
    np.testing.assert_array_equal(joined.knots, traj.knots)
    later = traj.shifted(2.0)
    np.testing.assert_allclose(later.state(t + 2.0), traj.state(t))
    with pytest.raises(kp.InvalidInputError, match="start when the previous ends"):
        kp.Trajectory.concatenate([tail, head])


def test_cost_is_the_integral():
    _, _, traj = _chain(3)
    dense = 0.0
    for a, b in zip(traj.knots[:-1], traj.knots[1:]):  # u jumps at knots: midpoint rule per edge
        n = 20000
        t = a + (np.arange(n) + 0.5) * (b - a) / n
        u = traj.control(t)
        dense += np.sum(1 + 0.5 * np.sum(u * u, axis=-1)) * (b - a) / n
    assert traj.cost(0.5) == pytest.approx(dense, rel=1e-6)


def test_hold():
    h = kp.Trajectory.hold([1.0, 2.0, 0.5, 0.0], t0=2.0, duration=2.0)
    np.testing.assert_allclose(h.state(3.0), [1.5, 2.0, 0.5, 0.0])


@pytest.mark.parametrize(
    ("knots", "coeffs", "match"),
    [
        ([0.0], np.zeros((0, 2, 4)), "knots: expected shape"),
        ([0.0, 1.0], np.zeros((2, 2, 4)), r"coeffs: expected shape \(1, 2, 4\)"),
        ([1.0, 0.0], np.zeros((1, 2, 4)), "non-decreasing"),
        ([0.0, np.nan], np.zeros((1, 2, 4)), "knots: expected finite"),
    ],
)
def test_bad_trajectories(knots, coeffs, match):
    with pytest.raises(kp.InvalidInputError, match=match):
        kp.Trajectory(knots, coeffs)


def test_one_time_is_evaluated_exactly_like_an_array_of_times():
    rng = np.random.default_rng(11)
    for _ in range(100):
        n = int(rng.integers(1, 6))
        times = np.cumsum(rng.uniform(0.01, 2.0, n + 1))
        traj = kp.Trajectory.from_states(rng.normal(0, 3, (n + 1, 4)), times)
        probes = [*rng.uniform(times[0] - 1, times[-1] + 1, 10), *times, math.inf, -math.inf, int(times[0])]
        batch = traj.state(np.array(probes, dtype=float))
        for t, expected in zip(probes, batch):
            assert np.array_equal(traj.state(t), expected)
            assert np.array_equal(traj.state(np.float64(t)), expected)
        assert np.array_equal(traj._states_at(np.asarray(probes[:10])), batch[:10])


def _representable_by_terms(c, h):
    # Each edge and axis on its own, in Python floats: the bound of representable's
    # docstring (Horner's sums of |c_n| for the value and both derivatives, times 4).
    out = []
    for edge, dur in zip(c, h.tolist()):
        ok = True
        for a0, a1, a2, a3 in np.abs(edge).tolist():
            p = a0 + dur * (a1 + dur * (a2 + dur * a3))
            v = a1 + dur * (2.0 * a2 + 3.0 * dur * a3)
            q = 2.0 * a2 + 6.0 * dur * a3
            total = 4.0 * (p + v + q)
            ok = ok and math.isfinite(total) and all(math.isfinite(x) for x in (a0, a1, a2, a3))
        out.append(ok)
    return np.array(out)


def test_representable_takes_the_shortcut_only_where_every_edge_passes():
    rng = np.random.default_rng(3)
    scales = [1.0, 1e50, 1e100, 1e150, 1e290, 1e300, 1e307]
    checked = {True: 0, False: 0}
    for _ in range(3000):
        n = int(rng.integers(1, 5))
        c = rng.normal(size=(n, 2, 4)) * rng.choice(scales) * rng.uniform(0.0, 1.0, (n, 2, 4)) ** 8
        h = rng.uniform(0.0, 3.0, n) * rng.choice([1.0, 1e10, 1e30, 1e100, 1e200])
        if rng.random() < 0.1:
            c.flat[rng.integers(c.size)] = rng.choice([np.inf, -np.inf, np.nan])
        if rng.random() < 0.1:
            h[rng.integers(n)] = rng.choice([np.inf, np.nan, -1.0])
        want = _representable_by_terms(c, h)
        np.testing.assert_array_equal(representable(c, h), want)
        checked[bool(want.all())] += 1
    assert min(checked.values()) > 300  # both outcomes were tried, not only the shortcut
    # At the edge of overflow: the cubic term M h³ between 1e305 and 1.6e308.
    edge = {True: 0, False: 0}
    for _ in range(2000):
        m = 10.0 ** rng.uniform(280.0, 308.0)
        c = rng.normal(size=(1, 2, 4)) * 1e-3
        c[0, int(rng.integers(2)), 3] = m
        h = np.array([(10.0 ** rng.uniform(305.0, 308.2) / m) ** (1.0 / 3.0)])
        want = _representable_by_terms(c, h)
        np.testing.assert_array_equal(representable(c, h), want)
        edge[bool(want[0])] += 1
    assert min(edge.values()) > 300
