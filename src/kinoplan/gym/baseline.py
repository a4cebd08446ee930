"""kinoplan as a reference agent: a policy for :class:`NavigationEnv` that calls
:class:`kinoplan.Navigator`, the same runtime a real robot's loop calls.

A learning-based planner is compared against kinoplan by running both in the same
environment with the same seeds::

    env = gym.make("kinoplan/Navigate-v0", sim="mujoco")
    policy = NavigatorPolicy(env)
    obs, info = env.reset(seed=3)
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

import kinoplan as kp

from .._validation import describe
from ..errors import InvalidInputError

if TYPE_CHECKING:
    from ..online.navigator import Navigator

__all__ = ["NavigatorPolicy"]


class NavigatorPolicy:
    """Map observations of :class:`~kinoplan.gym.NavigationEnv` to actions through a
    :class:`kinoplan.Navigator` on the simulated clock (``clock="sim"``: it plans
    synchronously, so the episode is a function of the seeds).

    Parameters
    ----------
    env : NavigationEnv or a wrapper of one
        Read for the field, the robot's radius and the action bounds.
    config : kinoplan.OnlineConfig, optional
        Rates, margins, planner and tracker settings; the Navigator's default.
    limits : kinoplan.RobotLimits, optional
        Default: 3 m/s, 3 m/s², 3 rad/s.
    rng : int or None
        Seed of the planner's sampling; each new episode draws the next seed from it.

    Notes
    -----
    A new episode is detected from the observation's ``time`` (it restarts at 0), so one
    policy can follow one environment across resets without being told. For a vector
    environment use one policy per sub-environment.
    """

    def __init__(self, env, *, config=None, limits=None, rng: int | None = 0):
        base = getattr(env, "unwrapped", env)
        sim_config = getattr(base, "config", None)
        if sim_config is None or not hasattr(base, "action_space"):
            raise InvalidInputError(
                f"env: expected a kinoplan NavigationEnv (or a wrapper of one), got {describe(env)}"
            )
        self._kp = kp
        self._field = kp.Field(length=sim_config.field_length, width=sim_config.field_width)
        self._radius = sim_config.robot_radius
        self._limits = limits if limits is not None else kp.RobotLimits(max_speed=3.0, max_accel=3.0, max_rate=3.0)
        self._config = config
        self._low = base.action_space.low
        self._high = base.action_space.high
        self._seeds = np.random.default_rng(rng)
        self._nav: Navigator | None = None
        self._goal: np.ndarray | None = None
        self._last_t = np.inf

    def reset(self) -> None:
        """Start a fresh Navigator (also done by itself when ``time`` restarts)."""
        self.close()
        kp = self._kp
        kwargs = {} if self._config is None else {"config": self._config}
        self._nav = kp.Navigator(
            field=self._field,
            robot_radius=self._radius,
            limits=self._limits,
            clock="sim",
            rng=int(self._seeds.integers(2**63)),
            **kwargs,
        )
        self._goal = None

    @property
    def navigator(self):
        """The current :class:`kinoplan.Navigator` (``None`` before the first call)."""
        return self._nav

    def __call__(self, observation) -> np.ndarray:
        t = float(observation["time"][0])
        if self._nav is None or t <= self._last_t - 1e-12 or (t == 0.0 and self._last_t != 0.0):
            self.reset()
        self._last_t = t
        nav = self._nav
        assert nav is not None  # reset() made it
        goal = np.asarray(observation["goal"], dtype=np.float64)
        if self._goal is None or not np.array_equal(goal, self._goal):
            nav.set_goal(goal)
            self._goal = goal.copy()
        robot = np.asarray(observation["robot"], dtype=np.float64)
        cmd = nav.update(t, pose=robot[:3], velocity=robot[3:6], obstacles=np.asarray(observation["obstacles"]))
        return np.clip(np.asarray(cmd.body, dtype=np.float32), self._low, self._high)

    def close(self) -> None:
        if self._nav is not None:
            self._nav.close()
            self._nav = None
