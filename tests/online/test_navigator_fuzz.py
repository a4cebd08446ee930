"""Fuzzing the robot-facing runtime ``kp.Navigator`` (issue 10): any finite measurements
give a finite command or InvalidInputError naming the argument; the loop never dies."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import kinoplan as kp
from fuzzing import finite, fuzz, junk

_on_field = st.tuples(st.floats(-10.5, 10.5), st.floats(-6.5, 6.5))
_speed = st.floats(-5.0, 5.0)


@st.composite
def ticks(draw, extreme=False):
    """A short run of measurements: strictly increasing times, poses, velocities, obstacles."""
    n = draw(st.integers(1, 6))
    dts = draw(st.lists(st.floats(1e-3, 0.5), min_size=n, max_size=n))
    t = np.cumsum(dts) + draw(st.floats(0.0, 1e6))
    el = finite if extreme else None
    out = []
    for k in range(n):
        if extreme:
            pose = [draw(el), draw(el), draw(el)]
            vel = [draw(el), draw(el), draw(el)]
            obs = np.array([[draw(el) for _ in range(4)] + [abs(draw(el))] for _ in range(draw(st.integers(0, 3)))])
        else:
            x, y = draw(_on_field)
            pose = [x, y, draw(st.floats(-10, 10))]
            vel = [draw(_speed), draw(_speed), draw(st.floats(-6, 6))]
            rows = []
            for _ in range(draw(st.integers(0, 4))):
                ox, oy = draw(_on_field)
                rows.append([ox, oy, draw(_speed), draw(_speed), draw(st.floats(0.0, 0.6))])
            obs = np.array(rows).reshape(-1, 5)
        out.append((float(t[k]), pose, vel, obs))
    return out


def _drive(nav, run):
    for t, pose, vel, obs in run:
        cmd = nav.update(t, pose=pose, velocity=vel, obstacles=obs)
        assert isinstance(cmd.status, kp.NavStatus)
        assert np.all(np.isfinite(cmd.body)) and np.all(np.isfinite(cmd.world))
        assert np.all(np.isfinite(nav.obstacles))


@fuzz(40)
@given(run=ticks(), goal=_on_field, seed=st.integers(0, 100))
def test_fuzz_navigator_on_the_field(run, goal, seed):
    with kp.Navigator(clock="sim", rng=seed) as nav:
        nav.set_goal([goal[0], goal[1], 0.0])
        _drive(nav, run)


@fuzz(40)
@given(run=ticks(extreme=True), seed=st.integers(0, 10))
def test_fuzz_navigator_extreme_measurements(run, seed):
    with kp.Navigator(clock="sim", rng=seed) as nav:
        nav.set_goal([1.0, 1.0, 0.0])
        try:
            _drive(nav, run)
        except kp.InvalidInputError:
            pass


@fuzz(40)
@given(value=junk)
def test_fuzz_navigator_junk_is_refused_by_name(value):
    with kp.Navigator(clock="sim", rng=0) as nav:
        for call, name in [
            (lambda: nav.set_goal(value), "goal"),
            (lambda: nav.update(value, pose=[0, 0, 0], velocity=[0, 0, 0]), "t"),
            (lambda: nav.update(1.0, pose=value, velocity=[0, 0, 0]), "pose"),
            (lambda: nav.update(2.0, pose=[0, 0, 0], velocity=value), "velocity"),
        ]:
            with pytest.raises(kp.InvalidInputError, match=rf"^{name}: expected"):
                call()
