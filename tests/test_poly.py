"""The scalar cube root and Cardano's root of kinoplan._poly, against numpy and extended
precision; the bit casts they stand on, compiled and as Python."""

import math
import struct

import numpy as np
import pytest

from kinoplan import _jit, _poly


def _ulps(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    return np.abs(got - want) / np.spacing(np.abs(want))


def _values(n: int, seed: int, lo: float, hi: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(lo, hi, n)


def test_the_suite_runs_the_compiled_twins():
    assert _jit.JIT_ENABLED  # tests/conftest.py forces compilation
    assert _jit.float_bits is not _jit._float_bits_py and _jit.bits_float is not _jit._bits_float_py


@pytest.mark.parametrize("mode", ["compiled", "python"])
def test_float_bits_reinterprets_and_bits_float_inverts_it(mode):
    to_int, to_float = (
        (_jit.float_bits, _jit.bits_float) if mode == "compiled" else (_jit._float_bits_py, _jit._bits_float_py)
    )
    for x in (0.0, -0.0, 1.0, -2.5, 1e-310, 1.7e308, math.inf, -math.inf, math.pi):
        bits = to_int(x)
        assert bits == struct.unpack("<q", struct.pack("<d", x))[0]
        back = to_float(bits)
        assert back == x and math.copysign(1.0, back) == math.copysign(1.0, x)
    assert math.isnan(to_float(to_int(math.nan)))


def test_real_cbrt_is_within_three_ulps_of_the_correctly_rounded_root():
    x = _values(20_000, 1, -289.0, 289.0)
    got = np.array([_poly.real_cbrt(v) for v in x])
    want = np.cbrt(x)  # correctly rounded or within an ulp (glibc)
    assert np.max(_ulps(got, want)) <= 3.0
    assert np.all(np.sign(got) == np.sign(x))
    # pow(|x|, 1/3), the formula it replaced, is worse: its exponent is not exactly a third.
    old = np.array([math.copysign(abs(v) ** (1.0 / 3.0), v) for v in x])
    assert np.max(_ulps(old, want)) > 3.0


def test_real_cbrt_scales_magnitudes_outside_its_range_exactly():
    x = np.concatenate([_values(2000, 5, -323.0, -290.0), _values(2000, 6, 290.0, 308.0), [5e-324, -1.7976e308]])
    got = np.array([_poly.real_cbrt(v) for v in x])
    assert np.max(_ulps(got, np.cbrt(x))) <= 3.0
    for x in (0.0, -0.0, math.inf, -math.inf):
        got = _poly.real_cbrt(x)
        assert got == x and math.copysign(1.0, got) == math.copysign(1.0, x)
    assert math.isnan(_poly.real_cbrt(math.nan))
    assert _poly.real_cbrt(27.0) == 3.0 and _poly.real_cbrt(-8.0) == -2.0


def test_real_cbrt_gives_the_same_bits_as_python_and_compiled():
    as_python = _poly.real_cbrt.py_func  # its bit casts are compiled twins here; their
    for x in _values(2000, 2, -30.0, 30.0):  # Python forms are checked above
        assert _poly.real_cbrt(x) == as_python(x)


def _cardano_cases(n: int, seed: int):
    """(p, q) of depressed cubics with one real root (disc >= 0), at scales 1e-6 .. 1e6,
    including q ~ 0 beside a large positive p (the root is small there: -q/p)."""
    rng = np.random.default_rng(seed)
    p = rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(-6, 6, n)
    q = rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(-6, 6, n)
    least = np.sqrt(np.maximum(-4.0 * p**3 / 27.0, 0.0))  # |q| of disc = 0 where p < 0
    q = np.where(p < 0.0, np.copysign(least * (1.0 + rng.uniform(0, 3, n)), q), q)
    q[: n // 10] *= 1e-9  # a small root beside a large sqrt(p/3)
    disc = q * q / 4.0 + p**3 / 27.0
    keep = disc >= 0.0
    return p[keep], q[keep], disc[keep]


def test_cardano_root_is_the_real_root_to_rounding():
    p, q, disc = _cardano_cases(4000, 3)
    assert p.size > 3000
    z = np.array([_poly.cardano_root_scalar(a, b, d) for a, b, d in zip(p, q, disc)])
    # Extended precision: Newton from z on the cubic itself, then the error on the scale of
    # the terms (where the root is tiny beside sqrt(|p|/3), its absolute error is what
    # the sum of two cube roots can give).
    zl = z.astype(np.longdouble)
    pl, ql = p.astype(np.longdouble), q.astype(np.longdouble)
    for _ in range(3):
        zl = zl - (zl**3 + pl * zl + ql) / (3 * zl**2 + pl)
    scale = np.maximum(np.abs(z), np.sqrt(np.abs(p) / 3.0))
    err = np.abs(z - zl.astype(np.float64)) / scale
    assert np.max(err) < 1e-14
    # The array form (np.cbrt) agrees.
    zn = _poly._cardano_root(p, q, disc)
    assert np.max(np.abs(zn - z) / scale) < 1e-14


def test_cardano_root_of_a_triple_root_and_of_a_vanishing_constant():
    assert _poly.cardano_root_scalar(0.0, 0.0, 0.0) == 0.0
    assert _poly.cardano_root_scalar(3.0, 0.0, 1.0) == pytest.approx(0.0, abs=1e-15)  # z^3 + 3z
    assert _poly.cardano_root_scalar(0.0, -8.0, 16.0) == pytest.approx(2.0, rel=1e-15)  # z^3 = 8
    assert _poly.cardano_root_scalar(0.0, 8.0, 16.0) == pytest.approx(-2.0, rel=1e-15)


def test_largest_cubic_root_scalar_agrees_with_the_array_form():
    rng = np.random.default_rng(4)
    b, c, d = (rng.standard_normal(3000) * 10.0 ** rng.uniform(-3, 3, 3000) for _ in range(3))
    got = np.array([_poly.largest_cubic_root_scalar(*t) for t in zip(b, c, d)])
    want = _poly.largest_real_cubic_root(b, c, d)
    roots = [np.max(np.roots([1.0, *t]).real[np.abs(np.roots([1.0, *t]).imag) < 1e-7]) for t in zip(b, c, d)]
    scale = np.maximum.reduce([np.abs(b), np.sqrt(np.abs(c)), np.cbrt(np.abs(d)), np.ones_like(b)])
    assert np.max(np.abs(got - want) / scale) < 1e-12
    assert np.median(np.abs(got - np.array(roots)) / scale) < 1e-13
