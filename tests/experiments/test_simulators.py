"""--sim kinematic|mujoco: make_simulator, the episode runner and the command line."""

import json
import os
import subprocess
import sys

import pytest

from kinoplan import InvalidInputError
from kinoplan.experiments.simulators import make_simulator, simulator_metrics
from kinoplan.sim import Simulator, SimulatorLike

if os.environ.get("CI", "").lower() == "true":
    import mujoco  # CI installs the mujoco extra: a missing one must fail

    HAVE_MUJOCO = True
else:
    try:
        import mujoco  # noqa: F401

        HAVE_MUJOCO = True
    except ImportError:
        HAVE_MUJOCO = False
needs_mujoco = pytest.mark.skipif(not HAVE_MUJOCO, reason="mujoco is not installed (pip install 'kinoplan[mujoco]')")


def test_kinematic_is_kinoplans_simulator():
    sim = make_simulator("kinematic", 0)
    assert type(sim) is Simulator and isinstance(sim, SimulatorLike)
    assert simulator_metrics(sim) == {"simulator": "kinematic"}


@needs_mujoco
def test_mujoco_has_the_same_face_and_placement():
    from kinoplan.physics import MujocoSimulator

    sim = make_simulator("mujoco", 4)
    assert isinstance(sim, MujocoSimulator) and isinstance(sim, SimulatorLike)
    assert (sim.obstacle_positions == make_simulator("kinematic", 4).obstacle_positions).all()
    extra = simulator_metrics(sim)
    assert extra["simulator"] == "mujoco" and extra["contact_impulse_ns"] == 0.0


def test_bad_kind_is_refused():
    with pytest.raises(InvalidInputError, match="sim: expected one of"):
        make_simulator("gazebo", 0)
    with pytest.raises(InvalidInputError, match="physics"):
        make_simulator("kinematic", 0, physics=object())


@needs_mujoco
def test_episode_in_mujoco_reports_physics_metrics():
    from dataclasses import replace

    from kinoplan.experiments.episode import episode
    from kinoplan.online.config import OnlineConfig

    result = episode(seed=2, simulator="mujoco", sections={"online": replace(OnlineConfig(), max_time=3.0)})
    m = result.metrics
    assert m["simulator"] == "mujoco" and m["collisions"] == 0
    assert {"contact_impulse_ns", "max_contact_force_n", "wheel_torque_limited"} <= set(m)
    assert result.history.robot_pose.shape[0] == len(result.t) + 1  # every tick recorded, plus the start
    assert result.pose[-1, 0] > -6.0  # it drove off towards the goal


@needs_mujoco
def test_simulate_command_with_mujoco(tmp_path):
    config = tmp_path / "short.toml"
    config.write_text("[online]\nmax_time = 2.0\n")
    out = subprocess.run(
        [sys.executable, "-m", "kinoplan", "simulate", "--sim", "mujoco", "--config", str(config)]
        + ["--out", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["simulator"] == "mujoco" and m["episode_time"] <= 2.0 + 1e-9


def test_frames_need_mujoco_sim(tmp_path):
    from kinoplan.experiments.demo import run

    with pytest.raises(InvalidInputError, match="frames"):
        run(tmp_path, sim="kinematic", frames=True)
