"""Fuzzing ``kp.plan`` (issue 10): any finite world, start, goal and start time gives a
status (never an exception but InvalidInputError, never NaN in a solution)."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import kinoplan as kp
from fuzzing import finite, fuzz, states

_moderate = st.floats(-12.0, 12.0, allow_nan=False)
_speed = st.floats(-4.0, 4.0, allow_nan=False)


@st.composite
def worlds(draw, extreme=False):
    el = finite if extreme else _moderate
    sp = finite if extreme else _speed
    obstacles = [
        kp.MovingCircle((draw(el), draw(el)), (draw(sp), draw(sp)), draw(st.floats(0.0, 1.0)))
        for _ in range(draw(st.integers(0, 4)))
    ]
    return kp.World(obstacles=obstacles, field=kp.Field.msl(), robot_radius=draw(st.floats(0.0, 0.5)))


def _check(res, goal):
    assert isinstance(res.status, kp.PlanStatus)
    assert res.braking is not None
    if res:
        traj = res.trajectory
        ts = np.linspace(traj.t0, traj.t_end, 9)
        assert np.all(np.isfinite(traj.state(ts)))
        assert math.isfinite(res.cost)
        np.testing.assert_allclose(traj.end, goal, atol=1e-6 * max(1.0, np.max(np.abs(goal))))


@fuzz(60)
@given(
    world=worlds(),
    start=states(st.one_of(_moderate, _speed)),
    goal=states(st.one_of(_moderate, _speed)),
    t0=st.one_of(st.just(0.0), st.floats(-1e9, 1e9)),
    tree=st.integers(1, 25),
    bias=st.floats(0.0, 0.99),
    seed=st.integers(0, 2**32),
)
def test_fuzz_plan_on_the_field(world, start, goal, t0, tree, bias, seed):
    cfg = kp.PlannerConfig(tree_size=tree, goal_bias=bias)
    res = kp.plan(world, start, goal, config=cfg, rng=seed, start_time=t0)
    _check(res, np.asarray(goal))


@fuzz(60)
@given(world=worlds(extreme=True), start=states(), goal=states(), t0=finite, seed=st.integers(0, 10))
def test_fuzz_plan_extreme_input_is_status_or_invalid_input(world, start, goal, t0, seed):
    try:
        res = kp.plan(world, start, goal, config=kp.PlannerConfig(tree_size=10), rng=seed, start_time=t0)
    except kp.InvalidInputError:
        return
    assert isinstance(res.status, kp.PlanStatus)
    if res:
        assert np.all(np.isfinite(res.trajectory.knots)) and np.all(np.isfinite(res.trajectory.coeffs))
