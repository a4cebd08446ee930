"""World models and the exact collision check at the edges of float64 (issue 10): fuzzing
of every public constructor and query; never NaN, bad input refused by name."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import kinoplan as kp
from fuzzing import finite, fuzz, junk, positive, states

_vec2 = st.tuples(finite, finite)
_moderate = st.floats(-50.0, 50.0, allow_nan=False)


@st.composite
def circles(draw, elements=finite):
    return kp.MovingCircle(
        position=(draw(elements), draw(elements)),
        velocity=(draw(elements), draw(elements)),
        radius=draw(st.one_of(st.just(0.0), positive)),
        radius_growth=draw(st.one_of(st.just(0.0), st.floats(0.0, 1e3))),
    )


def _world(obstacles, robot_radius=0.25, field=None):
    return kp.World(obstacles=obstacles, field=field or kp.Field.msl(), robot_radius=robot_radius)


@fuzz(200)
@given(position=_vec2, velocity=_vec2, radius=finite, growth=finite, t=finite)
def test_fuzz_moving_circle(position, velocity, radius, growth, t):
    try:
        ob = kp.MovingCircle(position, velocity, radius, radius_growth=growth)
    except kp.InvalidInputError:
        return
    with np.errstate(over="ignore"):  # far-future positions may exceed float64: inf, not NaN
        p = ob.position_at(t)
        r = ob.radius_at(t)
    assert not np.any(np.isnan(p)) and not np.isnan(r)


@fuzz(100)
@given(length=finite, width=finite, points=st.lists(_vec2, min_size=1, max_size=4))
def test_fuzz_field(length, width, points):
    try:
        field = kp.Field(length=length, width=width)
    except kp.InvalidInputError:
        return
    inside = field.contains(np.asarray(points))
    assert inside.dtype == bool and inside.shape == (len(points),)


@fuzz(200)
@given(
    obstacles=st.lists(circles(), max_size=3),
    x0=states(),
    x1=states(),
    t0=finite,
    robot_radius=st.one_of(st.just(0.0), positive),
)
def test_fuzz_first_contact_never_nan(obstacles, x0, x1, t0, robot_radius):
    """Any finite world and steered edge: a time in [t0, t_end], inf, or InvalidInputError."""
    try:
        world = _world(obstacles, robot_radius)
        traj = kp.DoubleIntegrator(0.5).steer(x0, x1, t0=t0)
        t = world.first_contact(traj)
    except kp.InvalidInputError:
        return
    assert not math.isnan(t)
    assert t == math.inf or traj.t0 <= t <= traj.t_end


@fuzz(150)
@given(obstacles=st.lists(circles(_moderate), max_size=3), x0=states(_moderate), x1=states(_moderate))
def test_fuzz_first_contact_moderate_is_exact(obstacles, x0, x1):
    """On ordinary scales the answer agrees with dense sampling: no contact is missed."""
    world = _world(obstacles)
    traj = kp.DoubleIntegrator(0.5).steer(x0, x1)
    t = world.first_contact(traj)
    ts = np.linspace(traj.t0, traj.t_end, 2001)
    hit = np.asarray(world.in_collision(traj.state(ts), ts))
    if hit.any():
        assert t <= ts[np.argmax(hit)] + 1e-9


@fuzz(150)
@given(obstacles=st.lists(circles(), max_size=3), x=states(), t=finite)
def test_fuzz_point_queries_never_nan(obstacles, x, t):
    try:
        world = _world(obstacles)
        d = world.surface_distances(x, t)
        hit = world.in_collision(x, t)
    except kp.InvalidInputError:
        return
    assert not np.any(np.isnan(d))
    assert isinstance(hit, (bool, np.bool_)) or np.asarray(hit).dtype == bool


@fuzz(100)
@given(obstacles=st.lists(circles(), max_size=2), x0=states(), x1=states())
def test_fuzz_clearance_never_nan(obstacles, x0, x1):
    try:
        world = _world(obstacles)
        traj = kp.DoubleIntegrator(0.5).steer(x0, x1)
        c = world.clearance(traj)
    except kp.InvalidInputError:
        return
    assert not any(isinstance(v, float) and math.isnan(v) for v in c)


@fuzz(60)
@given(value=junk)
def test_fuzz_junk_is_refused_by_name(value):
    world = _world([kp.MovingCircle((0.0, 0.0))])
    for call, name in [
        (lambda: kp.MovingCircle(value), "position"),
        (lambda: kp.MovingCircle((0, 0), value), "velocity"),
        (lambda: kp.MovingCircle((0, 0), (0, 0), value), "radius"),
        (lambda: kp.Field(length=value), "length"),
        (lambda: _world([], robot_radius=value), "robot_radius"),
        (lambda: world.surface_distances(value), "state_or_position"),
        (lambda: world.in_collision([0, 0], value), "t"),
        (lambda: world.first_contact(value), "traj"),
    ]:
        with pytest.raises(kp.InvalidInputError, match=rf"^{name}\b"):
            call()


def test_a_prediction_beyond_float64_is_refused_not_nan():
    world = _world([kp.MovingCircle((0.0, 0.0), (1.0, 0.0), 0.25, radius_growth=10.0)])
    with pytest.raises(kp.InvalidInputError, match="t: expected times"):
        world.surface_distances([0.0, 0.0], 1e308)
    assert world.surface_distances([0.0, 0.0], 1.0)[0] == pytest.approx(1.0 - 10.25 - 0.25)
