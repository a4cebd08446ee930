"""The Gymnasium environment: checker, determinism, reward terms, vector envs, both simulators."""

import math
import os

import numpy as np
import pytest

if os.environ.get("CI", "").lower() == "true":
    import gymnasium as gym  # CI installs the gym extra: a missing one must fail
else:
    gym = pytest.importorskip("gymnasium", reason="gymnasium is not installed (pip install 'kinoplan[gym]')")

from gymnasium.utils.env_checker import check_env

import kinoplan.gym
from kinoplan import InvalidInputError
from kinoplan.gym import ENV_ID, NavigationEnv


def have_mujoco() -> bool:
    if os.environ.get("CI", "").lower() == "true":
        return True
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


SIMS = [
    "kinematic",
    pytest.param(
        "mujoco",
        marks=pytest.mark.skipif(not have_mujoco(), reason="mujoco is not installed (pip install 'kinoplan[mujoco]')"),
    ),
]


def toward(obs, target, speed=3.0):
    """Body-frame command driving straight at ``target`` (x, y)."""
    x, y, theta = obs["robot"][:3]
    d = np.asarray(target) - [x, y]
    world = speed * d / max(np.hypot(*d), 1e-9)
    c, s = math.cos(theta), math.sin(theta)
    return np.array([c * world[0] + s * world[1], -s * world[0] + c * world[1], 0.0], dtype=np.float32)


@pytest.mark.parametrize("sim", SIMS)
def test_check_env_passes(sim):
    env = NavigationEnv(sim=sim, n_obstacles=4, render_mode=None)
    # MuJoCo's frames need a GL context (tests/physics/test_physics_render.py covers them).
    check_env(env, skip_render_check=sim == "mujoco")


@pytest.mark.parametrize("sim", SIMS)
def test_registered_for_make_and_make_vec(sim):
    assert ENV_ID in gym.registry
    env = gym.make(ENV_ID, sim=sim, n_obstacles=2)
    assert isinstance(env.unwrapped, NavigationEnv) and env.unwrapped.sim_kind == sim
    vec = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="sync", sim=sim, n_obstacles=2)
    obs, _ = vec.reset(seed=7)
    assert obs["robot"].shape == (3, 6) and obs["obstacles"].shape == (3, 2, 5)
    # Sub-environments get different seeds, so different obstacles.
    assert not np.array_equal(obs["obstacles"][0], obs["obstacles"][1])
    obs, reward, terminated, truncated, _ = vec.step(np.zeros((3, 3), dtype=np.float32))
    assert reward.shape == terminated.shape == truncated.shape == (3,)
    np.testing.assert_allclose(reward, -1.0 / 60, atol=1e-9)  # standing still: the time penalty only
    vec.close()


@pytest.mark.parametrize("sim", SIMS)
def test_reset_with_a_seed_is_deterministic(sim):
    env = NavigationEnv(sim=sim, n_obstacles=5)

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        rows = [obs["obstacles"]]
        for _ in range(30):
            obs, *_ = env.step(np.array([1.5, 0.5, 0.3], dtype=np.float32))
            rows.append(obs["obstacles"])
        return np.array(rows), obs["robot"]

    a, b, c = episode(11), episode(11), episode(12)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


@pytest.mark.parametrize("sim", SIMS)
def test_observation_is_the_simulator_state(sim):
    env = NavigationEnv(sim=sim, n_obstacles=3)
    env.reset(seed=0)
    obs, *_ = env.step(np.array([1.0, 0.0, 0.2], dtype=np.float32))
    s = env.simulator
    np.testing.assert_array_equal(obs["robot"], np.concatenate([s.robot_pose, s.robot_velocity]))
    np.testing.assert_array_equal(obs["obstacles"][:, :2], s.obstacle_positions)
    np.testing.assert_array_equal(obs["obstacles"][:, 2:4], s.obstacle_velocities)
    np.testing.assert_array_equal(obs["obstacles"][:, 4], s.obstacle_radii)
    np.testing.assert_allclose(obs["goal"], [8.0, 5.0, math.pi / 2])
    assert obs["time"][0] == pytest.approx(1 / 60)
    assert env.observation_space.contains(obs)


def test_progress_rewards_sum_to_the_distance_covered():
    env = NavigationEnv(n_obstacles=0, time_penalty=0.5)
    obs, info = env.reset(seed=0)
    d0, total, steps = info["distance_to_goal"], 0.0, 120
    for _ in range(steps):
        obs, reward, _, _, info = env.step(toward(obs, obs["goal"][:2], 2.0))
        total += reward
    assert total == pytest.approx(d0 - info["distance_to_goal"] - 0.5 * steps / 60, abs=1e-9)
    assert d0 - info["distance_to_goal"] > 2.0


def test_arrival_terminates_with_the_bonus():
    env = NavigationEnv(n_obstacles=0, goal_bonus=7.0)
    obs, _ = env.reset(seed=0)
    for _ in range(2000):
        goal = obs["goal"][:2]
        gap = np.hypot(*(goal - obs["robot"][:2]))
        obs, reward, terminated, truncated, info = env.step(toward(obs, goal, min(2.5, 1.5 * gap)))
        if terminated or truncated:
            break
    assert terminated and not truncated and info["reached_goal"]
    assert reward > 6.0  # the bonus, less a step's penalty and progress


@pytest.mark.parametrize("sim", SIMS)
def test_contact_is_penalised_and_can_terminate(sim):
    env = NavigationEnv(sim=sim, n_obstacles=1, terminate_on_contact=True, contact_penalty=4.0)
    obs, _ = env.reset(seed=1)
    for _ in range(1000):
        obs, reward, terminated, truncated, info = env.step(toward(obs, obs["obstacles"][0, :2]))
        if terminated or truncated:
            break
    assert terminated and info["contacts"] == 1 and not info["reached_goal"]
    assert reward < -3.0 and info["min_clearance"] < 0.0


def test_truncation_and_clipping():
    env = NavigationEnv(n_obstacles=0, max_time=0.5, max_speed=1.0)
    env.reset(seed=0)
    for k in range(30):
        _, _, terminated, truncated, _ = env.step(np.array([50.0, 0.0, 0.0], dtype=np.float32))
        assert truncated == (k == 29) and not terminated
    assert env.simulator.history().commands[:, 0].max() == 1.0  # clipped to the action box


def test_random_scenario_draws_start_and_goal():
    env = NavigationEnv(scenario="random", n_obstacles=2)
    a, _ = env.reset(seed=1)
    b, _ = env.reset(seed=2)
    assert not np.allclose(a["goal"], b["goal"])
    assert np.hypot(*(a["goal"][:2] - a["robot"][:2])) >= 8.0


def test_kinematic_render_is_a_top_view():
    env = NavigationEnv(n_obstacles=2, render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (350, 550, 3) and img.dtype == np.uint8
    # The robot (yellow) is drawn at (-8, -5): pixel column (−8 + 11)·25, row (7 + 5)·25.
    assert tuple(img[300, 75]) == (242, 204, 26)


def test_bad_arguments_name_themselves():
    with pytest.raises(InvalidInputError, match="sim"):
        NavigationEnv(sim="gazebo")
    with pytest.raises(InvalidInputError, match="scenario"):
        NavigationEnv(scenario="corner")
    with pytest.raises(InvalidInputError, match="render_mode"):
        NavigationEnv(render_mode="human")
    with pytest.raises(InvalidInputError, match="max_time"):
        NavigationEnv(max_time=0.0)
    with pytest.raises(gym.error.ResetNeeded):
        NavigationEnv().step(np.zeros(3, dtype=np.float32))


def test_import_registers_once():
    import importlib

    importlib.reload(kinoplan.gym)  # registering twice would warn or raise
    assert ENV_ID in gym.registry
