"""Fitting edges to hard limits: the smallest tau >= tau* at which the cubic keeps them,
against a dense brute-force oracle (scan tau finely, sample every edge densely)."""

import math

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.trajectory import hermite_coeffs

SIGMA = np.linspace(0.0, 1.0, 129)


def _sampled_peaks(x0, x1, taus):
    """Sampled max |v| and exact max |u| (u is affine: at the ends) of the cubics from
    ``x0`` to ``x1`` for every duration in ``taus`` (M,). Independent of the kernels:
    129 samples per edge, then 2 x 33 ever finer around each interior local maximum
    and each end."""
    c = hermite_coeffs(x0, x1, taus)  # (M, 2, 4)

    def speeds(sig):  # sig (M, S) normalised times
        s = sig * taus[:, None]
        v = c[:, :, None, 1] + s[:, None] * (2.0 * c[:, :, None, 2] + 3.0 * s[:, None] * c[:, :, None, 3])
        return np.hypot(v[:, 0], v[:, 1])

    sp = speeds(np.broadcast_to(SIGMA, (taus.size, SIGMA.size)))
    speed = sp.max(axis=-1)  # the ends are sampled exactly; refine the interior maxima
    inner = sp[:, 1:-1]
    local = (inner >= sp[:, :-2]) & (inner >= sp[:, 2:])
    ranked = np.argsort(np.where(local, -inner, np.inf), axis=-1)[:, :2] + 1  # |v|^2 is a quartic: <= 2
    ends = np.zeros((taus.size, 2), dtype=int)
    ends[:, 1] = SIGMA.size - 1
    for pick in np.concatenate([ranked, ends], axis=1).T:
        centre, width = SIGMA[pick], SIGMA[1]
        for _ in range(2):
            sig = np.clip(centre[:, None] + width * np.linspace(-1.0, 1.0, 33), 0.0, 1.0)
            fine = speeds(sig)
            speed = np.maximum(speed, fine.max(axis=-1))
            centre, width = sig[np.arange(taus.size), fine.argmax(axis=-1)], width / 16.0
    ua = 2.0 * c[:, :, 2]
    ub = ua + 6.0 * c[:, :, 3] * taus[:, None]
    accel = np.maximum(np.hypot(*ua.T), np.hypot(*ub.T))
    return speed, accel


def _pairs(rng, n):
    x0 = rng.normal(0.0, [3.0, 3.0, 0.8, 0.8], (n, 4))
    x1 = rng.normal(0.0, [3.0, 3.0, 0.8, 0.8], (n, 4))
    discrete = rng.random(n) < 0.35
    x0[discrete] = rng.integers(-1, 2, (discrete.sum(), 4))
    x1[discrete] = rng.integers(-1, 2, (discrete.sum(), 4))
    near = rng.random(n) < 0.1  # near-degenerate: almost equal states
    x1[near] = x0[near] + rng.normal(0.0, 1e-6, (near.sum(), 4))
    return x0, x1


@pytest.mark.parametrize(
    ("r", "max_speed", "max_accel"),
    [(0.5, 1.0, math.inf), (0.5, math.inf, 1.0), (0.5, 1.5, 1.0), (0.02, 3.0, 3.0), (2.0, 0.7, 0.4)],
)
def test_fit_time_is_smallest_fitting_duration(r, max_speed, max_accel):
    rng = np.random.default_rng(int(1000 * r + 10 * max_speed) % 2**32 if math.isfinite(max_speed) else 7)
    x0, x1 = _pairs(rng, 1000)
    model = kp.DoubleIntegrator(r, max_speed=max_speed, max_accel=max_accel)
    tau_star = kp.DoubleIntegrator(r).arrival_time(x0, x1)
    tau = model.fit_time(x0, x1)
    assert tau.shape == (1000,)
    assert np.all(tau >= tau_star)
    zero = tau_star == 0.0
    assert np.all(tau[zero] == 0.0)
    vlim = np.maximum(max_speed, np.maximum(np.hypot(*x0[:, 2:].T), np.hypot(*x1[:, 2:].T)))
    speed, accel = _sampled_peaks(x0[~zero], x1[~zero], tau[~zero])
    assert np.all(speed <= vlim[~zero] * (1 + 1e-9)) and np.all(accel <= max_accel * (1 + 1e-9))
    # Nothing below tau fits: scan [tau*, tau) finely (geometric grid) on the fitted pairs.
    fitted = np.nonzero(tau > tau_star)[0]
    assert fitted.size > 250, fitted.size  # the limits bind on many pairs
    ratio = np.linspace(0.0, 1.0, 120)[:-1]
    grid = tau_star[fitted, None] * (tau[fitted] / tau_star[fitted])[:, None] ** ratio
    rows = np.repeat(fitted, ratio.size)
    grid = grid.ravel()
    keep = grid < tau[rows] * (1 - 1e-3)
    rows, grid = rows[keep], grid[keep]
    for lo in range(0, rows.size, 20000):
        sl = slice(lo, lo + 20000)
        speed, accel = _sampled_peaks(x0[rows[sl]], x1[rows[sl]], grid[sl])
        fits = (speed <= vlim[rows[sl]]) & (accel <= max_accel)
        assert not fits.any(), (rows[sl][fits][:3], grid[sl][fits][:3])


def test_fit_cost_and_steer_agree():
    rng = np.random.default_rng(3)
    x0, x1 = _pairs(rng, 200)
    model = kp.DoubleIntegrator(0.5, max_speed=1.0, max_accel=1.0)
    tau, cost = model.fit(x0, x1)
    np.testing.assert_allclose(cost, model.cost_at(x0, x1, tau), rtol=1e-12)
    assert np.all(cost >= model.cost(x0, x1) * (1 - 1e-12))
    for k in range(20):
        traj = model.steer(x0[k], x1[k], t0=2.0)
        assert traj.t0 == 2.0 and traj.duration == pytest.approx(tau[k], rel=1e-15, abs=0)
        vlim = max(1.0, math.hypot(*x0[k, 2:]), math.hypot(*x1[k, 2:]))
        assert traj.max_speed() <= vlim * (1 + 1e-9)
        assert traj.max_control() <= 1.0 + 1e-9
        np.testing.assert_allclose(traj.end, x1[k], atol=1e-9 * max(1.0, np.abs(x1[k]).max()))


def test_fit_without_limits_is_the_optimum():
    rng = np.random.default_rng(4)
    x0, x1 = _pairs(rng, 100)
    model = kp.DoubleIntegrator(0.5)
    np.testing.assert_array_equal(model.fit_time(x0, x1), model.arrival_time(x0, x1))


def test_fit_broadcasts():
    model = kp.DoubleIntegrator(0.5, max_accel=1.0)
    x0 = np.zeros((3, 1, 4))
    x1 = np.ones((5, 4))
    assert model.fit_time(x0, x1).shape == (3, 5)
    assert np.ndim(model.fit_time([0, 0, 0, 0], [1, 0, 0, 0])) == 0


def test_trapezoid_phases_fit_exactly():
    """Rest to (v^2 / 2a, v) fits at tau = v / a (constant acceleration a); a cruise at
    constant velocity v over d fits at tau = d / v."""
    v, a = 3.0, 3.0
    model = kp.DoubleIntegrator(0.02, max_speed=v, max_accel=a)
    d1 = v * v / (2 * a)
    assert model.fit_time([0, 0, 0, 0], [d1, 0, v, 0]) == pytest.approx(v / a, rel=1e-12)
    assert model.fit_time([d1, 0, v, 0], [12.0, 0, v, 0]) == pytest.approx((12.0 - d1) / v, rel=1e-12)
    u = np.array([0.6, 0.8])  # the same along a diagonal
    assert model.fit_time([1, 1, 0, 0], [*(np.array([1, 1]) + d1 * u), *(v * u)]) == pytest.approx(v / a, rel=1e-12)


def test_measured_start_above_max_speed_keeps_its_speed():
    model = kp.DoubleIntegrator(0.5, max_speed=1.0, max_accel=2.0)
    x0, x1 = np.array([0.0, 0.0, 2.0, 0.0]), np.array([3.0, 1.0, 0.0, 0.0])
    traj = model.steer(x0, x1)
    assert math.isfinite(traj.duration)
    assert traj.max_speed() <= 2.0 * (1 + 1e-9) and traj.max_control() <= 2.0 * (1 + 1e-9)
