r"""A Gymnasium environment of the paper's navigation task, on either simulator.

An episode is the paper's dynamic experiment (§IV-D): the robot starts at rest in one
corner of the play area and must reach the opposite one, while obstacle robots cross
its path, wander and chase it. ``scenario="random"`` draws start and goal instead. The
simulator behind it is kinoplan's kinematic one (``sim="kinematic"``, fast) or the
MuJoCo physics one (``sim="mujoco"``, wheels, inertia and contacts); both have the face
:class:`kinoplan.sim.SimulatorLike`, and the environment uses nothing else.

Observation (a ``Dict``; wrap it in ``gymnasium.wrappers.FlattenObservation`` for a
flat vector), all in the world frame and SI units:

* ``"robot"`` (6,): ``[x, y, θ, ẋ, ẏ, ω]``;
* ``"goal"`` (3,): ``[x, y, θ]`` of the goal pose;
* ``"obstacles"`` (K, 5): rows ``[x, y, vx, vy, radius]``, the other robots' measured
  state (what :class:`kinoplan.Navigator` takes as ``obstacles``);
* ``"time"`` (1,): seconds since the episode started (at most ``max_time``).

Action: the body-frame velocity command ``[u, v, r]`` (m/s, m/s, rad/s), in the box
``±max_speed, ±max_speed, ±max_rate``; values outside it are clipped.

Reward per step of ``dt`` (one control tick, 1/60 s):

.. math::

    r_k = (d_{k-1} - d_k) - c_t\,dt - c_c\,n_k + c_g\,[\text{arrived}]

with ``d`` the distance from the robot's centre to the goal [m] (so the progress terms
sum to the distance covered), ``c_t = time_penalty`` [1/s], ``n_k`` the new contact
events with obstacles in the step (``c_c = contact_penalty`` each) and ``c_g =
goal_bonus`` once, when the robot arrives. It *arrives* when it is within
``goal_tolerance`` of the goal and slower than ``goal_speed_tolerance`` (the online
loop's test): the episode then terminates. It also terminates at the first contact
with ``terminate_on_contact=True``, and is truncated at ``max_time``.

``info`` holds ``distance_to_goal``, ``contacts``, ``min_clearance``, ``reached_goal``
and ``t``.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .._validation import describe, nonnegative_float, positive_float, positive_int
from ..errors import InvalidInputError
from ..sim import PAPER_GOAL, PAPER_START_POSE, SimConfig, Simulator, paper_config

__all__ = ["ENV_ID", "NavigationEnv"]

#: The registered id: ``gymnasium.make(ENV_ID, sim="mujoco")``.
ENV_ID = "kinoplan/Navigate-v0"

_SIMULATORS = ("kinematic", "mujoco")
_SCENARIOS = ("paper", "random")


class NavigationEnv(gym.Env):
    """Drive an MSL robot to a goal among moving robots (see the module docstring).

    Parameters
    ----------
    sim : {"kinematic", "mujoco"}, default "kinematic"
        The simulator behind the environment.
    scenario : {"paper", "random"}, default "paper"
        ``"paper"``: start (-8, -5) facing +x, goal (8, 5) facing +y. ``"random"``: start
        and goal drawn on the play area at least 8 m apart, headings at random.
    n_obstacles : int, default 8
    obstacle_speed : float, default 1.5
        Obstacles' speed limit [m/s].
    max_time : float, default 40.0
        Truncation [s].
    max_speed, max_rate : float, default 3.0, 3.0
        Bounds of the action box [m/s], [rad/s].
    time_penalty, contact_penalty, goal_bonus : float, default 1.0, 10.0, 10.0
        Reward weights (module docstring).
    goal_tolerance, goal_speed_tolerance : float, default 0.15, 0.3
        Arrival test [m], [m/s].
    terminate_on_contact : bool, default False
    config : SimConfig, optional
        Simulator settings; default :func:`kinoplan.sim.paper_config` with
        ``n_obstacles`` and ``obstacle_speed``. Its ``dt`` is the step.
    physics : kinoplan.physics.PhysicsConfig, optional
        For ``sim="mujoco"``.
    render_mode : {"rgb_array"} or None
        ``"rgb_array"``: :meth:`render` returns an image of the field (MuJoCo's
        camera for ``sim="mujoco"``, which needs ``MUJOCO_GL=egl`` headless; a plain
        top view drawn with numpy for ``sim="kinematic"``).

    Examples
    --------
    >>> import gymnasium as gym
    >>> import kinoplan.gym
    >>> env = gym.make("kinoplan/Navigate-v0", n_obstacles=3)
    >>> obs, info = env.reset(seed=0)
    >>> obs["robot"].shape, obs["obstacles"].shape, env.action_space.shape
    ((6,), (3, 5), (3,))
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    """

    # gymnasium declares metadata an instance attribute; by its convention a class sets it.
    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 60}  # type: ignore[misc]

    def __init__(
        self,
        sim: str = "kinematic",
        *,
        scenario: str = "paper",
        n_obstacles: int = 8,
        obstacle_speed: float = 1.5,
        max_time: float = 40.0,
        max_speed: float = 3.0,
        max_rate: float = 3.0,
        time_penalty: float = 1.0,
        contact_penalty: float = 10.0,
        goal_bonus: float = 10.0,
        goal_tolerance: float = 0.15,
        goal_speed_tolerance: float = 0.3,
        terminate_on_contact: bool = False,
        config: SimConfig | None = None,
        physics=None,
        render_mode: str | None = None,
    ):
        if sim not in _SIMULATORS:
            raise InvalidInputError(f"sim: expected one of {_SIMULATORS}, got {describe(sim)}")
        if scenario not in _SCENARIOS:
            raise InvalidInputError(f"scenario: expected one of {_SCENARIOS}, got {describe(scenario)}")
        if render_mode not in (None, "rgb_array"):
            raise InvalidInputError(f"render_mode: expected None or 'rgb_array', got {describe(render_mode)}")
        if config is None:
            n = positive_int(n_obstacles, "n_obstacles", minimum=0)
            config = paper_config(n_obstacles=n, obstacle_max_speed=positive_float(obstacle_speed, "obstacle_speed"))
        elif not isinstance(config, SimConfig):
            raise InvalidInputError(f"config: expected a SimConfig, got {describe(config)}")
        if sim == "mujoco":
            # Lazy import: optional extra (mujoco).
            from ..physics import PhysicsConfig, require_mujoco

            require_mujoco()
            if physics is not None and not isinstance(physics, PhysicsConfig):
                raise InvalidInputError(f"physics: expected a PhysicsConfig, got {describe(physics)}")
        self.sim_kind = sim
        self.max_time = positive_float(max_time, "max_time")
        self.scenario = scenario
        self.config = config
        self.physics = physics
        self.render_mode = render_mode
        self.time_penalty = nonnegative_float(time_penalty, "time_penalty")
        self.contact_penalty = nonnegative_float(contact_penalty, "contact_penalty")
        self.goal_bonus = nonnegative_float(goal_bonus, "goal_bonus")
        self.goal_tolerance = positive_float(goal_tolerance, "goal_tolerance")
        self.goal_speed_tolerance = positive_float(goal_speed_tolerance, "goal_speed_tolerance")
        self.terminate_on_contact = bool(terminate_on_contact)
        self.dt = config.dt

        k = config.n_obstacles
        hx, hy = config.half_extent
        reach = np.array([hx + 1.0, hy + 1.0])
        fast = 20.0  # [m/s], [rad/s]: beyond anything either simulator reaches, even in a crash
        big = max(config.obstacle_radius, config.robot_radius) * 4.0
        self.observation_space = spaces.Dict(
            {
                "robot": spaces.Box(
                    low=np.array([-reach[0], -reach[1], -math.pi, -fast, -fast, -fast]),
                    high=np.array([reach[0], reach[1], math.pi, fast, fast, fast]),
                    dtype=np.float64,
                ),
                "goal": spaces.Box(
                    low=np.array([-hx, -hy, -math.pi]), high=np.array([hx, hy, math.pi]), dtype=np.float64
                ),
                "obstacles": spaces.Box(
                    low=np.tile([-reach[0], -reach[1], -fast, -fast, 0.0], (k, 1)),
                    high=np.tile([reach[0], reach[1], fast, fast, big], (k, 1)),
                    dtype=np.float64,
                ),
                "time": spaces.Box(low=0.0, high=self.max_time, shape=(1,), dtype=np.float64),
            }
        )
        limit = np.array([max_speed, max_speed, max_rate], dtype=np.float32)
        self.action_space = spaces.Box(low=-limit, high=limit, dtype=np.float32)
        self._low, self._high = self.action_space.low.astype(np.float64), self.action_space.high.astype(np.float64)
        self._sim: Any = None
        self._goal_pose = np.zeros(3)
        self._distance = 0.0
        self._image = None

    # -- episode -----------------------------------------------------------------------

    def _draw_start_goal(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        if self.scenario == "paper":
            return np.array(PAPER_START_POSE), np.array([PAPER_GOAL[0], PAPER_GOAL[1], math.pi / 2])
        half = self.config.half_extent - self.config.target_margin
        while True:
            start, goal = rng.uniform(-half, half, size=(2, 2))
            if np.hypot(*(goal - start)) >= 8.0:
                heading = rng.uniform(-math.pi, math.pi, size=2)
                return np.append(start, heading[0]), np.append(goal, heading[1])

    def _make_sim(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator):
        if self.sim_kind == "mujoco":
            # Lazy import: optional extra (mujoco).
            from ..physics import MujocoSimulator

            return MujocoSimulator(self.config, start, goal[:2], rng, physics=self.physics)
        return Simulator(self.config, start, goal[:2], rng)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start a new episode; the same ``seed`` gives the same episode (placement and
        every obstacle's motion)."""
        super().reset(seed=seed)
        if self._sim is not None and hasattr(self._sim, "close"):
            self._sim.close()
        rng = np.random.default_rng(self.np_random.integers(2**63))
        start, goal = self._draw_start_goal(rng)
        self._goal_pose = goal
        self._sim = self._make_sim(start, goal, rng)
        self._distance = self._sim.distance_to_goal
        self._contacts = self._sim.contacts
        return self._observation(), self._info(False)

    def step(self, action):
        sim = self._sim
        if sim is None:
            raise gym.error.ResetNeeded("step() before reset()")
        command = np.minimum(np.maximum(np.asarray(action, dtype=np.float64), self._low), self._high)
        sim.step(command)
        distance = sim.distance_to_goal
        contacts = sim.contacts
        new_contacts = contacts - self._contacts
        velocity = sim.robot_velocity
        arrived = distance <= self.goal_tolerance and math.hypot(velocity[0], velocity[1]) <= self.goal_speed_tolerance
        reward = (
            (self._distance - distance)
            - self.time_penalty * self.dt
            - self.contact_penalty * new_contacts
            + (self.goal_bonus if arrived else 0.0)
        )
        self._distance, self._contacts = distance, contacts
        terminated = arrived or (self.terminate_on_contact and new_contacts > 0)
        truncated = not terminated and sim.t >= self.max_time - 1e-9
        return self._observation(velocity), float(reward), terminated, truncated, self._info(arrived)

    def _observation(self, velocity: np.ndarray | None = None) -> dict:
        sim = self._sim
        if velocity is None:
            velocity = sim.robot_velocity
        snap_obstacles = np.concatenate(
            [sim.obstacle_positions, sim.obstacle_velocities, sim.obstacle_radii[:, None]], axis=1
        )
        return {
            "robot": np.concatenate([sim.robot_pose, velocity]),
            "goal": self._goal_pose.copy(),
            "obstacles": snap_obstacles,
            "time": np.array([min(sim.t, self.max_time)]),
        }

    def _info(self, arrived: bool) -> dict:
        sim = self._sim
        return {
            "distance_to_goal": self._distance,
            "contacts": sim.contacts,
            "min_clearance": sim.min_clearance,
            "reached_goal": arrived,
            "t": sim.t,
        }

    @property
    def simulator(self):
        """The simulator of the current episode (``None`` before the first reset)."""
        return self._sim

    # -- rendering ---------------------------------------------------------------------

    def render(self):
        if self.render_mode != "rgb_array" or self._sim is None:
            return None
        if self.sim_kind == "mujoco":
            return self._sim.render(width=640, height=480)
        return _top_view(self._sim, self._goal_pose, self.config)

    def close(self):
        if self._sim is not None and hasattr(self._sim, "close"):
            self._sim.close()


def _top_view(sim, goal: np.ndarray, config: SimConfig, scale: float = 25.0) -> np.ndarray:
    """A top view of the kinematic episode drawn with numpy (``scale`` pixels per metre)."""
    hx, hy = config.half_extent
    w, h = round(2 * hx * scale), round(2 * hy * scale)
    img = np.empty((h, w, 3), dtype=np.uint8)
    img[:] = (34, 128, 46)
    ys, xs = np.mgrid[0:h, 0:w]
    px = (xs + 0.5) / scale - hx
    py = hy - (ys + 0.5) / scale

    def disc(centre, radius, colour):
        img[(px - centre[0]) ** 2 + (py - centre[1]) ** 2 <= radius**2] = colour

    disc(goal[:2], 0.3, (200, 180, 60))
    for p, r in zip(sim.obstacle_positions, sim.obstacle_radii):
        disc(p, r, (40, 40, 46))
    disc(sim.robot_pose[:2], config.robot_radius, (242, 204, 26))
    return img
