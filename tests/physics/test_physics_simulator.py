"""The MuJoCo simulator: the shared face, the wheel model's response, contacts, behaviours."""

import dataclasses
import math
import os

import numpy as np
import pytest

if os.environ.get("CI", "").lower() == "true":
    import mujoco  # noqa: F401  (CI installs the mujoco extra: a missing one must fail)
else:
    pytest.importorskip("mujoco", reason="mujoco is not installed (pip install 'kinoplan[mujoco]')")

from kinoplan import InvalidInputError
from kinoplan.physics import MujocoSimulator, PhysicsConfig, paper_scenario
from kinoplan.sim import ObstacleSpec, SimConfig, SimConfigLike, SimHistory, SimSnapshot, SimulatorLike, paper_config
from kinoplan.sim import paper_scenario as kinematic_paper_scenario

ALONE = SimConfig(n_obstacles=0)


def drive(sim, command, seconds):
    for _ in range(round(seconds / sim.config.dt)):
        sim.step(command)


def test_satisfies_the_simulator_protocol():
    sim = paper_scenario(0)
    assert isinstance(sim, SimulatorLike)
    assert isinstance(sim.config, SimConfigLike)
    sim.step([0.5, 0.0, 0.0])
    snap, hist = sim.snapshot(), sim.history()
    assert isinstance(snap, SimSnapshot) and isinstance(hist, SimHistory)
    assert snap.obstacle_positions.shape == (8, 2) and hist.robot_pose.shape == (2, 3)
    assert hist.commands.shape == (1, 3)
    assert sim.t == pytest.approx(1 / 60)
    assert sim.substeps * sim.timestep == pytest.approx(sim.config.dt)
    assert sim.timestep <= 0.002


def test_same_placement_as_the_kinematic_simulator():
    for seed in (0, 5):
        a, b = paper_scenario(seed), kinematic_paper_scenario(seed)
        np.testing.assert_array_equal(a.obstacle_positions, b.obstacle_positions)
        np.testing.assert_array_equal(a.obstacle_velocities, b.obstacle_velocities)
        assert a.obstacle_behaviours == b.obstacle_behaviours


def test_deterministic_for_a_seed():
    def run(seed):
        sim = paper_scenario(seed)
        drive(sim, [1.5, 0.3, 0.4], 1.0)
        return sim.history()

    h1, h2, h3 = run(3), run(3), run(4)
    np.testing.assert_array_equal(h1.robot_pose, h2.robot_pose)
    np.testing.assert_array_equal(h1.obstacle_positions, h2.obstacle_positions)
    assert not np.array_equal(h1.obstacle_positions, h3.obstacle_positions)


def test_velocity_step_follows_the_lag_time_constant():
    lag = 0.06
    sim = MujocoSimulator(dataclasses.replace(ALONE, lag=lag), rng=0)
    drive(sim, [0.1, 0.0, 0.0], 1.0)  # small enough that no wheel hits its torque limit
    assert sim.extra_metrics()["wheel_torque_limited"] == 0.0
    v = sim.history().robot_velocity[:, 0]
    t = sim.history().t
    assert v[-1] == pytest.approx(0.1, rel=0.01)  # rolling damping costs < 1 %
    t63 = t[np.argmax(v >= 0.632 * v[-1])]
    assert lag - 1 / 60 <= t63 <= lag + 1 / 60  # the time constant, to a tick


def test_acceleration_is_limited_by_the_wheel_torques():
    physics = PhysicsConfig()
    sim = MujocoSimulator(dataclasses.replace(ALONE, max_speed=10.0), physics=physics, rng=0)
    drive(sim, [3.0, 0.0, 0.0], 0.25)
    h = sim.history()
    accel = np.diff(h.robot_velocity[:, 0]) / np.diff(h.t)
    # Along +x the ramp holds the left wheel at its rim force and the rear two at half
    # of it, at 60° to x: 1 + 2 · 1/2 · 1/2 = 1.5 times the rim force.
    limit = 1.5 * physics.max_rim_force() / physics.robot_mass
    assert limit == pytest.approx(3.5)
    assert 0.9 * limit <= accel.max() <= limit * 1.01
    assert sim.extra_metrics()["wheel_torque_limited"] > 0.0
    assert abs(sim.robot_pose[2]) < 1e-6 and abs(sim.robot_pose[1]) < 1e-6  # straight, no turn


def test_wheel_speed_limit_caps_the_speed():
    physics = PhysicsConfig(max_wheel_speed=40.0)  # 2 m/s at the rim
    sim = MujocoSimulator(dataclasses.replace(ALONE, max_speed=10.0), physics=physics, rng=0)
    drive(sim, [0.0, 5.0, 0.0], 2.0)
    assert np.max(np.abs(sim.wheel_speeds)) <= 40.0 * 1.001
    # Along y the rear wheels drive at cos(30°): the speed limit is 2 / cos(30°).
    assert sim.robot_velocity[1] == pytest.approx(2.0 / math.cos(math.radians(30)), rel=0.02)
    assert sim.extra_metrics()["wheel_speed_limited"] == 1.0


def test_body_command_is_in_the_body_frame():
    sim = MujocoSimulator(ALONE, start_pose=(0, 0, math.pi / 2), rng=0)
    drive(sim, [1.0, 0.0, 0.0], 1.0)  # forward while facing +y
    vx, vy, _ = sim.robot_velocity
    assert vy == pytest.approx(1.0, rel=0.02) and abs(vx) < 0.02
    sim = MujocoSimulator(ALONE, rng=0)
    drive(sim, [0.0, 0.0, 1.0], 1.0)
    assert sim.robot_velocity[2] == pytest.approx(1.0, rel=0.02)
    assert sim.robot_pose[2] == pytest.approx(1.0 - 0.024, abs=0.03)  # about 1 rad, less the lag


@pytest.mark.parametrize("n_wheels", [3, 4])
def test_four_wheels_drive_too(n_wheels):
    sim = MujocoSimulator(ALONE, rng=0, physics=PhysicsConfig(n_wheels=n_wheels))
    drive(sim, [0.8, -0.6, 0.5], 1.0)
    u_v = sim.robot_velocity[:2]
    assert np.hypot(*u_v) == pytest.approx(1.0, rel=0.02)
    assert sim.wheel_speeds.shape == (n_wheels,)


def test_collision_pushes_and_reports_the_impulse():
    ob = ObstacleSpec(position=(1.5, 0.0), behaviour="static")
    sim = MujocoSimulator(ALONE, goal=(5, 0), rng=0, obstacles=[ob])
    drive(sim, [2.0, 0.0, 0.0], 1.5)
    extra = sim.extra_metrics()
    assert sim.contacts == 1 and sim.contact_events[0].obstacle == 0
    assert sim.min_clearance < 0.0
    assert extra["contact_impulse_ns"] > 10.0 and extra["max_contact_force_n"] > 100.0
    # A real response: the obstacle was shoved forward and the robot did not pass through it.
    assert sim.obstacle_positions[0, 0] > 1.8
    assert sim.robot_pose[0] < sim.obstacle_positions[0, 0]
    gap = np.hypot(*(sim.history().robot_pose[:, :2] - sim.history().obstacle_positions[:, 0]).T) - 0.5
    assert gap.min() > -0.1  # soft contact: centimetres of give, not a pass-through


def test_no_contact_no_impulse():
    ob = ObstacleSpec(position=(1.5, 2.0), behaviour="static")
    sim = MujocoSimulator(ALONE, goal=(5, 0), rng=0, obstacles=[ob])
    drive(sim, [2.0, 0.0, 0.0], 1.5)
    assert sim.contacts == 0 and sim.extra_metrics()["contact_impulse_ns"] == 0.0
    assert sim.min_clearance == pytest.approx(1.5, abs=1e-3)


def test_boards_stop_the_robot_at_the_carpet_edge():
    sim = MujocoSimulator(ALONE, start_pose=(9.5, 0, 0), goal=(0, 0), rng=0)
    drive(sim, [2.0, 0.0, 0.0], 2.0)
    assert sim.robot_pose[0] <= 11.0 - 0.25 + 0.05
    assert sim.extra_metrics()["wall_impulse_ns"] > 0.0


def test_obstacles_move_as_in_the_kinematic_simulator_until_they_touch():
    # The same behaviours pick the same targets; only integration differs (bodies pushed
    # by a bounded force instead of clipped velocity changes). Obstacles pass through
    # each other here: their bounces differ by design (elastic vs. MuJoCo's contacts).
    cfg = paper_config(obstacle_collisions=False)
    a, b = paper_scenario(2, config=cfg), kinematic_paper_scenario(2, config=cfg)
    drive(a, [0.0, 0.0, 0.0], 1.5)
    drive(b, [0.0, 0.0, 0.0], 1.5)
    assert a.contacts == b.contacts == 0
    gap = np.linalg.norm(a.history().obstacle_positions - b.history().obstacle_positions, axis=-1)
    assert gap.max() < 0.05


def test_obstacles_follow_their_behaviours():
    cfg = SimConfig(n_obstacles=0, obstacle_max_speed=1.5)
    specs = [
        ObstacleSpec(position=(0.0, 2.5), behaviour="cross", speed=1.0),
        ObstacleSpec(position=(6.0, 0.0), behaviour="chase", speed=1.0),
    ]
    sim = MujocoSimulator(cfg, start_pose=(-4, 0, 0), goal=(4, 0), rng=0, obstacles=specs)
    d_chaser0 = np.hypot(*(sim.obstacle_positions[1] - sim.robot_pose[:2]))
    drive(sim, [0.0, 0.0, 0.0], 2.0)
    h = sim.history()
    # The crosser heads for its far end (0, -3), across the path: 1.75 m in 2 s (0.5 s
    # speeding up to 1 m/s at 2 m/s², then cruising).
    assert h.obstacle_positions[-1, 0] == pytest.approx([0.0, 0.75], abs=0.03)
    # The chaser closes in on the robot the same way.
    d_chaser = np.hypot(*(sim.obstacle_positions[1] - sim.robot_pose[:2]))
    assert d_chaser0 - d_chaser == pytest.approx(1.75, abs=0.03)
    accel = np.linalg.norm(np.diff(h.obstacle_velocities, axis=0), axis=-1) / cfg.dt
    assert accel.max() <= cfg.obstacle_max_accel * 1.01


def test_noise_disturbs_the_velocity():
    quiet = MujocoSimulator(ALONE, rng=0)
    noisy = MujocoSimulator(dataclasses.replace(ALONE, velocity_noise=0.05, rate_noise=0.05), rng=0)
    drive(quiet, [1.0, 0.0, 0.0], 0.5)
    drive(noisy, [1.0, 0.0, 0.0], 0.5)
    assert not np.allclose(quiet.robot_velocity, noisy.robot_velocity, atol=1e-3)


def test_bad_input_names_the_argument():
    sim = MujocoSimulator(ALONE, rng=0)
    with pytest.raises(InvalidInputError, match="command"):
        sim.step([1.0, 0.0])
    with pytest.raises(InvalidInputError, match="physics"):
        MujocoSimulator(ALONE, physics="heavy")
    with pytest.raises(InvalidInputError, match="config"):
        MujocoSimulator({"dt": 0.01})
    with pytest.raises(InvalidInputError, match="start_pose"):
        MujocoSimulator(ALONE, start_pose=(20.0, 0.0, 0.0))
    with pytest.raises(InvalidInputError, match=r"obstacles\[0\]"):
        MujocoSimulator(ALONE, obstacles=[ObstacleSpec(position=(30.0, 0.0))])
    with pytest.raises(InvalidInputError, match="camera"):
        sim.render(camera="side")


def test_import_kinoplan_stays_light():
    import subprocess
    import sys

    code = (
        "import sys, kinoplan, kinoplan.physics, kinoplan.sim; kinoplan.Simulator; kinoplan.physics.PhysicsConfig();"
        "print(sorted(m for m in ('mujoco', 'gymnasium') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"  # the extras load only when a simulator or env is built
