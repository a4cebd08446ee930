"""kinoplan's own simulator has the face every front end drives (SimulatorLike)."""

import typing

import numpy as np

from kinoplan.sim import SimConfig, SimConfigLike, SimHistory, SimSnapshot, Simulator, SimulatorLike, paper_scenario


def test_kinematic_simulator_satisfies_the_protocol():
    sim = paper_scenario(0)
    assert isinstance(sim, SimulatorLike)
    assert isinstance(sim.config, SimConfigLike)


def test_protocol_members_have_the_documented_kinds():
    sim = Simulator(SimConfig(n_obstacles=2), start_pose=(-8, -5, 0), goal=(8, 5), rng=0)
    sim.step([0.5, 0.0, 0.0])
    assert isinstance(sim.snapshot(), SimSnapshot)
    assert isinstance(sim.history(), SimHistory)
    assert sim.robot_pose.shape == sim.robot_velocity.shape == (3,)
    assert sim.goal.shape == (2,)
    assert isinstance(sim.contacts, int)
    assert np.isfinite(sim.min_clearance) and np.isfinite(sim.distance_to_goal)
    assert sim.t > 0.0


def test_a_class_missing_a_member_is_not_simulator_like():
    members = {name for name in dir(SimulatorLike) if not name.startswith("_") and name not in dir(typing.Protocol)}
    assert {"step", "t", "snapshot", "history", "contacts", "min_clearance", "goal", "config"} <= members

    class Partial:
        def step(self, command):
            pass

    assert not isinstance(Partial(), SimulatorLike)
