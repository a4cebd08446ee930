"""The public contract (the README's "Library" and "Your own robot loop"): every name
exists and means what it says."""

import math

import numpy as np
import pytest

import kinoplan as kp

CONTRACT = [
    "DoubleIntegrator",
    "Trajectory",
    "rotation_profile",
    "MovingCircle",
    "Field",
    "World",
    "PlannerConfig",
    "plan",
    "PlanResult",
    "PlanStatus",
    "InvalidInputError",
]


@pytest.mark.parametrize("name", CONTRACT)
def test_contract_names_exist(name):
    assert getattr(kp, name) is not None


def test_every_export_resolves():
    for name in kp.__all__:
        getattr(kp, name)
    with pytest.raises(AttributeError):
        kp.not_a_name  # noqa: B018


def test_design_example_end_to_end():
    model = kp.DoubleIntegrator(r=0.5)
    x0, x1 = np.array([2.3, -2.3, 1.0, -1.0]), np.zeros(4)
    assert model.arrival_time(x0, x1).shape == ()
    traj = model.steer(x0, x1)
    assert traj.t0 == 0.0 and traj.state(np.linspace(0, traj.duration, 5)).shape == (5, 4)
    prof = kp.rotation_profile(-2.3, 1.0, 0.0, max_rate=1.0, max_accel=1.0, omega1=0.0, wrap=True)
    assert prof.duration == pytest.approx(2.8)
    world = kp.World(
        obstacles=[kp.MovingCircle(position=(0.0, 3.0), velocity=(0.0, -1.0), radius=0.25)],
        field=kp.Field(length=22.0, width=14.0),
        robot_radius=0.25,
    )
    straight = kp.DoubleIntegrator(0.5).steer([-4.0, 0.0, 0.0, 0.0], [4.0, 0.0, 0.0, 0.0])
    contact = world.first_contact(straight)
    assert straight.t0 <= contact <= straight.t_end  # the obstacle drives down across the line
    result = kp.plan(
        world,
        [-4.0, 0.0, 0.0, 0.0],
        [4.0, 0.0, 0.0, 0.0],
        config=kp.PlannerConfig(tree_size=75, goal_bias=0.1, r=0.5),
        rng=1,
    )
    assert result.status is kp.PlanStatus.SOLVED and bool(result)
    assert math.isinf(world.first_contact(result.trajectory))
    assert result.cost == pytest.approx(result.trajectory.cost(0.5), rel=1e-9)
    assert result.tree_size >= 1
    assert issubclass(kp.InvalidInputError, ValueError)
