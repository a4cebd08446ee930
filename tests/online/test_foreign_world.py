"""The Navigator inside a loop that is not kinoplan's: robots moved by ORCA (RVO2) among
themselves, a plain acceleration-limited base, contact checked by that world between ticks.

The loop below is the README's "your own robot loop" example.
"""

import os

import numpy as np
import pytest

import kinoplan as kp


def _orca_world():
    try:
        import pyrvo  # noqa: F401
    except ImportError:
        if os.environ.get("CI"):
            pytest.fail("pyrvo (the test extra) is required in CI")
        pytest.skip("pyrvo not installed: pip install 'kinoplan[orca]'")
    from kinoplan.experiments.orca_world import OrcaWorld

    return OrcaWorld


@pytest.mark.parametrize("seed", [3, 11])
def test_navigator_drives_a_world_it_did_not_write(seed):
    world = _orca_world()(seed=seed)  # 8 RVO2 robots, a 3 m/s, 3 m/s² base

    limits = kp.RobotLimits(max_speed=3.0, max_accel=3.0)
    with kp.Navigator(field=kp.Field.msl(), robot_radius=0.25, limits=limits, rng=0) as nav:
        nav.set_goal(world.goal)
        for k in range(round(20.0 / world.dt)):
            cmd = nav.update(k * world.dt, world.pose, world.vel, obstacles=world.observation())
            world.step(cmd.world)
            if cmd.status is kp.NavStatus.ARRIVED:
                break

    assert cmd.status is kp.NavStatus.ARRIVED
    assert world.distance_to_goal < 0.15
    assert world.contacts == 0 and world.min_clearance > 0.0
    assert world.t < 10.0  # 18.9 m at up to 3 m/s: 7.3 s at best


def test_the_world_counts_contacts_between_ticks():
    OrcaWorld = _orca_world()
    world = OrcaWorld(seed=0, n=1)
    world.sim.set_agent_position(0, (0.0, 0.0))
    world.pose[:2] = (-1.0, 0.2)
    world.vel[:] = (0.0, 0.0, 0.0)
    world.max_accel = world.max_speed = 1e6  # jump to speed at once
    # One tick passes straight through the other robot: the contact is inside the tick only.
    world.step(np.array([240.0, 0.0, 0.0]))  # 2 m in one tick (trapezoid from rest)
    assert world.pose[0] > 0.9
    assert world.contacts == 1 and world.min_clearance < 0.0
