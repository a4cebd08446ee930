"""The reference agent: NavigatorPolicy drives NavigationEnv through kinoplan.Navigator."""

import os
import types
import typing

import numpy as np
import pytest

if os.environ.get("CI", "").lower() == "true":
    import gymnasium  # noqa: F401
else:
    pytest.importorskip("gymnasium", reason="gymnasium is not installed (pip install 'kinoplan[gym]')")

import kinoplan as kp
from kinoplan.gym import NavigationEnv, NavigatorPolicy


class FakeNavigator:
    """Records the calls the policy makes; commands 5 m/s forward (beyond the action box)."""

    made: typing.ClassVar[list] = []

    def __init__(self, **kwargs):
        self.kwargs, self.goals, self.updates, self.closed = kwargs, [], [], False
        FakeNavigator.made.append(self)

    def set_goal(self, goal):
        self.goals.append(np.array(goal))

    def update(self, t, *, pose, velocity, obstacles):
        self.updates.append((t, np.array(pose), np.array(velocity), np.array(obstacles)))
        return types.SimpleNamespace(body=np.array([5.0, 0.0, 0.1]))

    def close(self):
        self.closed = True


@pytest.fixture
def fake(monkeypatch):
    FakeNavigator.made = []
    monkeypatch.setattr(kp, "Navigator", FakeNavigator, raising=False)
    monkeypatch.setattr(kp, "RobotLimits", lambda **kw: kw, raising=False)
    return FakeNavigator


def test_policy_passes_the_observation_to_the_navigator(fake):
    env = NavigationEnv(n_obstacles=3)
    policy = NavigatorPolicy(env, rng=1)
    obs, _ = env.reset(seed=0)
    action = policy(obs)
    nav = fake.made[0]
    assert nav.kwargs["clock"] == "sim" and nav.kwargs["robot_radius"] == env.config.robot_radius
    np.testing.assert_array_equal(nav.goals[0], obs["goal"])
    t, pose, velocity, obstacles = nav.updates[0]
    assert t == 0.0
    np.testing.assert_array_equal(pose, obs["robot"][:3])
    np.testing.assert_array_equal(velocity, obs["robot"][3:])
    np.testing.assert_array_equal(obstacles, obs["obstacles"])
    assert action.dtype == np.float32 and env.action_space.contains(action)
    assert action[0] == env.action_space.high[0]  # 5 m/s clipped to the box


def test_policy_starts_a_new_navigator_each_episode(fake):
    env = NavigationEnv(n_obstacles=1)
    policy = NavigatorPolicy(env, rng=1)
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        obs, *_ = env.step(policy(obs))
    assert len(fake.made) == 1 and len(fake.made[0].goals) == 1 and len(fake.made[0].updates) == 3
    obs, _ = env.reset(seed=1)
    policy(obs)
    assert len(fake.made) == 2 and fake.made[0].closed
    assert fake.made[0].kwargs["rng"] != fake.made[1].kwargs["rng"]


def test_policy_refuses_other_envs():
    with pytest.raises(kp.InvalidInputError, match="env"):
        NavigatorPolicy(object())


def _run(env, policy, seed):
    obs, info = env.reset(seed=seed)
    total = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += reward
        if terminated or truncated:
            return info, total


needs_navigator = pytest.mark.skipif(
    "Navigator" not in kp.__all__, reason="kp.Navigator is not in this build yet (the runtime issue)"
)


@needs_navigator
def test_reference_agent_reaches_the_goal_in_the_kinematic_env():
    env = NavigationEnv()
    with_policy = NavigatorPolicy(env, rng=0)
    info, total = _run(env, with_policy, seed=1)
    with_policy.close()
    assert info["reached_goal"] and info["contacts"] == 0
    assert total > 10.0  # the bonus plus the ~19 m of progress, less the time penalty


@needs_navigator
def test_reference_agent_reaches_the_goal_in_mujoco():
    if os.environ.get("CI", "").lower() != "true":
        pytest.importorskip("mujoco", reason="mujoco is not installed (pip install 'kinoplan[mujoco]')")
    env = NavigationEnv(sim="mujoco")
    policy = NavigatorPolicy(env, rng=0)
    info, _ = _run(env, policy, seed=1)
    policy.close()
    assert info["reached_goal"] and info["contacts"] == 0
