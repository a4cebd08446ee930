"""The MuJoCo episode simulator: the paper's Gazebo role, with wheels, inertia and contacts.

It shows the same face as kinoplan's kinematic :class:`~kinoplan.sim.Simulator`
(:class:`~kinoplan.sim.SimulatorLike`), so every front end drives either one. What
differs is underneath:

* **The controlled robot** is a 30 kg rigid body (:class:`PhysicsConfig`) on three or
  four omni wheels. A body command ``[u, v, r]`` is clipped to the base's top speed and
  turn rate (``SimConfig.max_speed`` / ``max_rate``, as the kinematic base does), turned
  into rim-speed set-points by inverse kinematics (:mod:`kinoplan.physics.wheels`),
  scaled as a whole to the wheel speed limit, and approached through a ramp that keeps
  every wheel within its torque (or traction) limit while keeping the wheels'
  proportions (so a hard start does not turn the robot); each wheel's speed loop
  (MuJoCo ``velocity`` actuator, hard-limited to that force) tracks it. Lag and acceleration limits
  are not imposed: they come out of the mass, the loop gain and the torque limits.
* **Obstacle robots** move by the same behaviours as in the kinematic simulator (the
  same :class:`~kinoplan.sim.obstacles.ObstacleCrowd` picks their targets and desired
  velocities from the measured bodies), but as 30 kg bodies pushed by a force of at
  most ``obstacle_mass · obstacle_max_accel``; they are pushed back when hit.
* **Contacts** have MuJoCo's (soft, frictional) response, against each other and the
  boards around the carpet. The normal impulse and the peak force on the controlled
  robot are reported by :meth:`MujocoSimulator.extra_metrics`.

Contact events and clearance are measured as in the kinematic simulator (robot discs,
exact over the linear interpolation of each tick), so the two report the same metric.
The simulation needs no GL context; :meth:`MujocoSimulator.render` does.

Everything random comes from the ``rng`` passed in: the same seed gives the same
obstacle placement as the kinematic simulator, and the same episode every run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .._validation import as_array, as_vec2, describe
from ..errors import InvalidInputError
from ..sim.config import Behaviour, ObstacleSpec, SimConfig, _check_spec_fits
from ..sim.contacts import clearance, swept_clearance
from ..sim.obstacles import ObstacleCrowd
from ..sim.simulator import ContactEvent, EpisodeState, SimHistory, SimSnapshot, place_obstacles
from .config import PhysicsConfig
from .model import build_mjcf
from .wheels import OmniKinematics

if TYPE_CHECKING:
    from ..world import World

__all__ = ["MujocoSimulator", "require_mujoco"]


def require_mujoco():
    """The ``mujoco`` module, or an ImportError that says how to install it."""
    try:
        # Lazy import: optional extra (mujoco).
        import mujoco
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError("kinoplan.physics needs MuJoCo: pip install 'kinoplan[mujoco]' (the mujoco package)") from exc
    return mujoco


def _frozen(a) -> np.ndarray:
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


def _wrap(theta: float) -> float:
    return math.pi - (math.pi - theta) % (2.0 * math.pi)


class MujocoSimulator(EpisodeState):
    """One episode in MuJoCo: the controlled robot among obstacle robots, ticked at ``dt``.

    Parameters
    ----------
    config : SimConfig, optional
        Tick, field, robot radius, obstacles and their behaviours; ``SimConfig()`` by
        default. ``lag`` sets the wheels' speed-loop gain (:class:`PhysicsConfig`);
        ``max_accel`` and ``max_angular_accel`` are not used (the torque limits and the
        inertia decide); ``velocity_noise`` / ``rate_noise`` become random force
        disturbances that change the velocity by that much per tick.
    start_pose : (3,) floats
        The robot's initial ``[x, y, θ]`` (m, m, rad), at rest.
    goal : (2,) floats
        Goal position ``(x, y)`` [m]; crossers shuttle across the start-goal segment.
    rng : numpy.random.Generator or int or None
        The episode's only source of randomness.
    obstacles : sequence of ObstacleSpec, optional
        Place the obstacles by hand instead of ``config.n_obstacles`` random ones.
    physics : PhysicsConfig, optional
        Masses, wheels, limits, friction; ``PhysicsConfig()`` by default.

    Notes
    -----
    A tick: the command becomes wheel set-points, the obstacles' steering forces are
    chosen from the bodies' state at the start of the tick (chasers aim at the robot's
    position then), and MuJoCo takes ``ceil(dt / physics.timestep)`` equal steps, the
    contact forces on the robot read after each. Contact events are counted per
    obstacle on each transition from separated to overlapping discs, and clearance is
    ``|p_robot - p_i| - (r_robot + r_i)``, as in :class:`~kinoplan.sim.Simulator`.

    Examples
    --------
    >>> sim = MujocoSimulator(SimConfig(n_obstacles=2), start_pose=(-8, -5, 0), goal=(8, 5), rng=1)
    >>> sim.step([1.0, 0.0, 0.0])
    >>> round(sim.t, 4), sim.obstacle_positions.shape, sim.history().robot_pose.shape
    (0.0167, (2, 2), (2, 3))
    """

    def __init__(
        self,
        config: SimConfig | None = None,
        start_pose=(0.0, 0.0, 0.0),
        goal=(0.0, 0.0),
        rng: np.random.Generator | int | None = None,
        *,
        obstacles: Sequence[ObstacleSpec] | None = None,
        physics: PhysicsConfig | None = None,
    ):
        mujoco = require_mujoco()
        if config is None:
            config = SimConfig()
        elif not isinstance(config, SimConfig):
            raise InvalidInputError(f"config: expected a SimConfig, got {describe(config)}")
        if physics is None:
            physics = PhysicsConfig()
        elif not isinstance(physics, PhysicsConfig):
            raise InvalidInputError(f"physics: expected a PhysicsConfig, got {describe(physics)}")
        start = as_array(start_pose, "start_pose")
        if start.shape != (3,):
            raise InvalidInputError(f"start_pose: expected shape (3,) [x, y, theta], got {describe(start_pose)}")
        goal = as_vec2(goal, "goal")
        if isinstance(rng, np.random.Generator):
            self._rng = rng
        elif rng is None or (isinstance(rng, int | np.integer) and not isinstance(rng, bool) and rng >= 0):
            self._rng = np.random.default_rng(rng)
        else:
            raise InvalidInputError(f"rng: expected a numpy Generator, a seed >= 0 or None, got {describe(rng)}")
        if np.any(np.abs(start[:2]) > config.half_extent - config.robot_radius):
            raise InvalidInputError(
                f"start_pose: expected the robot on the field (|x|, |y| <= "
                f"{(config.half_extent - config.robot_radius).tolist()} m), got {start[:2].tolist()}"
            )
        if obstacles is None:
            specs = place_obstacles(config, start[:2], goal, self._rng)
        else:
            if isinstance(obstacles, ObstacleSpec) or not isinstance(obstacles, Sequence):
                raise InvalidInputError(f"obstacles: expected a sequence of ObstacleSpec, got {describe(obstacles)}")
            specs = list(obstacles)
            for i, spec in enumerate(specs):
                if not isinstance(spec, ObstacleSpec):
                    raise InvalidInputError(f"obstacles[{i}]: expected an ObstacleSpec, got {describe(spec)}")
                _check_spec_fits(spec, config, i)

        self._mujoco = mujoco
        self._config = config
        self._physics = physics
        self._start = _frozen(start)
        self._goal = _frozen(goal)
        self._crowd = ObstacleCrowd(config, specs, np.stack([start[:2], goal]), self._rng)
        n = self._crowd.n
        self._n = n
        self._substeps = max(1, math.ceil(config.dt / physics.timestep - 1e-9))
        timestep = config.dt / self._substeps
        self._kinematics = OmniKinematics(physics)
        self._n_wheels = physics.n_wheels
        self._rim_force = physics.max_rim_force()
        self._speed_gain = physics.speed_gain(config.lag)
        xml = build_mjcf(
            config,
            physics,
            self._crowd.radius.tolist(),
            goal=(float(goal[0]), float(goal[1])),
            timestep=timestep,
            speed_gain=self._speed_gain,
        )
        self._xml = xml
        model = mujoco.MjModel.from_xml_string(xml)
        data = mujoco.MjData(model)
        self._model, self._data = model, data
        # qpos / qvel layout: robot x, y, yaw, then x, y per obstacle (all hinge/slide: nq == nv).
        data.qpos[0:2] = start[:2]
        data.qpos[2] = start[2]
        data.qpos[3:] = self._crowd.position.ravel()
        data.qvel[3:] = self._crowd.velocity.ravel()
        mujoco.mj_forward(model, data)

        geom = mujoco.mjtObj.mjOBJ_GEOM
        self._robot_geom = mujoco.mj_name2id(model, geom, "robot")
        self._obstacle_of_geom = np.full(model.ngeom, -1, dtype=np.int64)
        for k in range(n):
            self._obstacle_of_geom[mujoco.mj_name2id(model, geom, f"obstacle{k}")] = k
        self._is_board = np.zeros(model.ngeom, dtype=bool)
        for name in ("board_px", "board_nx", "board_py", "board_ny"):
            self._is_board[mujoco.mj_name2id(model, geom, name)] = True
        self._force6 = np.zeros(6)
        self._timestep = timestep
        self._accel_force = physics.obstacle_mass * config.obstacle_max_accel
        self._static = self._crowd.code == list(Behaviour).index(Behaviour.STATIC)

        self._radius_sum = config.robot_radius + self._crowd.radius
        self._step = 0
        self._t = 0.0
        self._impulse = np.zeros(n)  # normal impulse of the robot-obstacle contacts [N s]
        self._wall_impulse = 0.0
        self._peak_force = 0.0
        self._torque_limited_ticks = 0
        self._speed_scaled_ticks = 0
        self._renderers: dict = {}

        pose, _ = self._robot_state()
        gap = self._gaps(pose[:2], self._crowd.position)
        self._overlap = gap < 0.0
        self._events: list[ContactEvent] = [ContactEvent(0.0, int(i)) for i in np.flatnonzero(self._overlap)]
        self._min_clearance = float(gap.min()) if gap.size else math.inf
        self._left_field = self._outside_field(pose)
        self._log: dict[str, list] = {k: [] for k in ("t", "pose", "vel", "cmd", "obs_p", "obs_v", "gap", "wheel")}
        self._record(pose, self._data.qvel[0:3].copy(), gap)
        self._history: SimHistory | None = None

    # -- state readout ---------------------------------------------------------------

    def _robot_state(self) -> tuple[np.ndarray, np.ndarray]:
        q = self._data.qpos
        pose = np.array([q[0], q[1], _wrap(float(q[2]))])
        return pose, self._data.qvel[0:3].copy()

    def _obstacle_state(self) -> tuple[np.ndarray, np.ndarray]:
        d = self._data
        return d.qpos[3:].reshape(self._n, 2).copy(), d.qvel[3:].reshape(self._n, 2).copy()

    def _gaps(self, robot_xy: np.ndarray, obstacles_xy: np.ndarray) -> np.ndarray:
        return clearance(robot_xy[None, :] - obstacles_xy, self._radius_sum)

    def _outside_field(self, pose: np.ndarray) -> bool:
        return bool(np.any(np.abs(pose[:2]) > self._config.half_extent - self._config.robot_radius))

    # -- stepping --------------------------------------------------------------------

    def step(self, command) -> None:
        """Advance one tick of ``config.dt`` under the body-frame command ``[u, v, r]``
        (m/s, m/s, rad/s)."""
        cmd = as_array(command, "command")
        if cmd.shape != (3,):
            raise InvalidInputError(f"command: expected shape (3,) [u, v, r], got {describe(command)}")
        cfg, mujoco, model, data = self._config, self._mujoco, self._model, self._data
        dt = cfg.dt
        robot_before, _ = self._robot_state()
        obstacles_before, obstacle_velocity = self._obstacle_state()

        # The base's firmware limits, as in the kinematic simulator, then the wheels.
        u, v, r = (float(c) for c in cmd)
        speed = math.hypot(u, v)
        if speed > cfg.max_speed:
            u, v = u * cfg.max_speed / speed, v * cfg.max_speed / speed
        r = min(max(r, -cfg.max_rate), cfg.max_rate)
        rim, scale = self._kinematics.wheel_commands((u, v, r))
        self._speed_scaled_ticks += scale < 1.0
        nw = self._n_wheels

        if self._n:
            # Behaviours on the measured bodies; steering force toward the desired velocity,
            # enough to reach it within the tick, at most obstacle_mass * obstacle_max_accel.
            crowd = self._crowd
            crowd.position, crowd.velocity = obstacles_before, obstacle_velocity
            crowd.advance_targets(dt, self._rng)
            change = crowd.desired_velocity(robot_before[:2]) - obstacle_velocity
            force = self._physics.obstacle_mass * change / dt
            norm = np.hypot(force[:, 0], force[:, 1])
            force *= np.minimum(1.0, self._accel_force / np.where(norm > 0.0, norm, 1.0))[:, None]
            data.ctrl[nw:] = force.ravel()
        if cfg.velocity_noise > 0.0 or cfg.rate_noise > 0.0:
            # A random push that changes the velocity by N(0, noise) over the tick.
            ph = self._physics
            data.qfrc_applied[0:2] = ph.robot_mass * self._rng.normal(0.0, cfg.velocity_noise, 2) / dt
            data.qfrc_applied[2] = ph.robot_inertia * self._rng.normal(0.0, cfg.rate_noise) / dt

        watch = self._robot_contact_possible(robot_before, obstacles_before, obstacle_velocity)
        left, ramped = self._substeps, True
        self._torque_limited_ticks += self._drive_wheels(rim)
        while left:
            if not (ramped or watch):  # nothing left to watch: one call for the rest
                mujoco.mj_step(model, data, left)
                break
            mujoco.mj_step(model, data)
            left -= 1
            if watch and data.sensordata[0] > 0.0:
                self._read_contacts()
            if ramped and left:  # once the set-points are reached they stay (the actuators' own limit holds)
                ramped = self._drive_wheels(rim)

        self._step += 1
        self._t = self._step * dt
        pose, velocity = self._robot_state()
        obstacles_after, _ = self._obstacle_state()
        self._crowd.position = obstacles_after
        self._crowd.velocity = data.qvel[3:].reshape(self._n, 2).copy()
        swept = swept_clearance(
            robot_before[None, :2] - obstacles_before, pose[None, :2] - obstacles_after, self._radius_sum
        )
        gap = self._gaps(pose[:2], obstacles_after)
        self._note_contacts(swept, gap)
        self._left_field = self._left_field or self._outside_field(pose)
        self._log["cmd"].append(cmd.copy())
        self._record(pose, velocity, gap)
        self._history = None

    def _drive_wheels(self, rim: np.ndarray) -> bool:
        """Set the wheels' speed-loop set-points toward the rim speeds ``rim``; whether
        the ramp had to hold them back.

        The drive's set-point ramp (run at every physics step, as a motor controller
        runs far faster than the control loop): when some wheel would need more than its
        force limit to head for its set-point, every wheel's step is cut by the same
        factor, so the base accelerates in the commanded direction without turning.
        """
        nw = self._n_wheels
        data = self._data
        speed = data.actuator_velocity[:nw]
        error = rim - speed
        peak = float(np.max(np.abs(error))) * self._speed_gain
        if peak <= self._rim_force:
            data.ctrl[:nw] = rim
            return False
        data.ctrl[:nw] = speed + (self._rim_force / peak) * error
        return True

    def _robot_contact_possible(self, pose: np.ndarray, obstacles: np.ndarray, velocity: np.ndarray) -> bool:
        """Whether anything might touch the robot within the coming tick (conservative).

        Bodies accelerate by their actuators only (a few m/s²) unless they collide; a
        collision between two obstacles beside the robot can at most about double an
        obstacle's speed (equal masses), hence the factor 3 on the fastest obstacle.
        """
        if self._data.sensordata[0] > 0.0:  # touching something now
            return True
        dt = self._config.dt
        v = self._data.qvel
        robot_speed = math.hypot(v[0], v[1])
        obstacle_speed = max(float(np.max(np.hypot(velocity[:, 0], velocity[:, 1]))) if self._n else 0.0, 1.0)
        reach = (robot_speed + 3.0 * obstacle_speed + 10.0 * dt) * dt + 0.02
        if self._n and float(np.min(self._gaps(pose[:2], obstacles))) < reach:
            return True
        wall = float(np.min(self._config.half_extent - np.abs(pose[:2]))) - self._config.robot_radius
        return wall < (robot_speed + 10.0 * dt) * dt + 0.02

    def _read_contacts(self) -> None:
        """Accumulate the normal impulse of the contacts touching the robot this step."""
        data, mujoco = self._data, self._mujoco
        contact = data.contact
        g1, g2 = contact.geom1, contact.geom2
        robot = self._robot_geom
        for i in np.flatnonzero((g1 == robot) | (g2 == robot)):
            other = int(g2[i] if g1[i] == robot else g1[i])
            mujoco.mj_contactForce(self._model, data, int(i), self._force6)
            normal = abs(float(self._force6[0]))
            k = self._obstacle_of_geom[other]
            if k >= 0:
                self._impulse[k] += normal * self._timestep
                self._peak_force = max(self._peak_force, normal)
            elif self._is_board[other]:
                self._wall_impulse += normal * self._timestep

    def _record(self, pose: np.ndarray, velocity: np.ndarray, gap: np.ndarray) -> None:
        log = self._log
        log["t"].append(self._t)
        log["pose"].append(pose)
        log["vel"].append(velocity)
        log["obs_p"].append(self._crowd.position.copy())
        log["obs_v"].append(self._crowd.velocity.copy())
        log["gap"].append(float(gap.min()) if gap.size else math.inf)
        log["wheel"].append(self._data.actuator_velocity[: self._n_wheels] / self._physics.wheel_radius)

    # -- state -----------------------------------------------------------------------

    @property
    def physics(self) -> PhysicsConfig:
        return self._physics

    @property
    def substeps(self) -> int:
        """MuJoCo steps per tick."""
        return self._substeps

    @property
    def timestep(self) -> float:
        """MuJoCo's step [s] (``config.dt / substeps``)."""
        return self._timestep

    @property
    def model(self):
        """The ``mujoco.MjModel`` (read it; changing it changes the episode)."""
        return self._model

    @property
    def data(self):
        """The ``mujoco.MjData`` (read it; changing it changes the episode)."""
        return self._data

    @property
    def mjcf(self) -> str:
        """The scene's MJCF text."""
        return self._xml

    @property
    def robot_pose(self) -> np.ndarray:
        """``[x, y, θ]`` now (a copy; θ in ``(-π, π]``)."""
        return self._robot_state()[0]

    @property
    def robot_velocity(self) -> np.ndarray:
        """World-frame ``[ẋ, ẏ, ω]`` now (a copy)."""
        return self._data.qvel[0:3].copy()

    @property
    def robot_state(self) -> np.ndarray:
        """The planner's state ``[x, y, vx, vy]`` now."""
        q, v = self._data.qpos, self._data.qvel
        return np.array([q[0], q[1], v[0], v[1]])

    @property
    def wheel_speeds(self) -> np.ndarray:
        """Angular speeds of the wheels now (n_wheels,) [rad/s]."""
        return self._data.actuator_velocity[: self._n_wheels] / self._physics.wheel_radius

    @property
    def wheel_torques(self) -> np.ndarray:
        """Torques of the wheel motors in the last physics step (n_wheels,) [N m]."""
        return self._data.actuator_force[: self._n_wheels] * self._physics.wheel_radius

    @property
    def obstacle_positions(self) -> np.ndarray:
        """(n, 2) centres [m] (a copy)."""
        return self._crowd.position.copy()

    @property
    def obstacle_velocities(self) -> np.ndarray:
        """(n, 2) world-frame velocities [m/s] (a copy)."""
        return self._crowd.velocity.copy()

    @property
    def obstacle_radii(self) -> np.ndarray:
        return self._crowd.radius.copy()

    @property
    def distance_to_goal(self) -> float:
        q = self._data.qpos
        return float(math.hypot(q[0] - self._goal[0], q[1] - self._goal[1]))

    @property
    def contact_impulses(self) -> np.ndarray:
        """Normal impulse between the robot and each obstacle so far (n,) [N s]."""
        return self._impulse.copy()

    def extra_metrics(self) -> dict:
        """Physics metrics for ``metrics.json``, beside the shared ones.

        ``contact_impulse_ns``: total normal impulse between the robot and the obstacles
        [N s]; ``max_contact_force_n``: the largest normal force of one such contact in
        a physics step [N]; ``wall_impulse_ns``: the same impulse against the boards;
        ``wheel_torque_limited``: fraction of ticks in which the set-point ramp held
        some wheel to its torque (or traction) limit; ``wheel_speed_limited``: fraction of commands scaled down to
        the wheel speed limit; ``physics_timestep_ms``.
        """
        ticks = max(self._step, 1)
        return {
            "simulator": "mujoco",
            "contact_impulse_ns": float(self._impulse.sum()),
            "max_contact_force_n": float(self._peak_force),
            "wall_impulse_ns": float(self._wall_impulse),
            "wheel_torque_limited": self._torque_limited_ticks / ticks,
            "wheel_speed_limited": self._speed_scaled_ticks / ticks,
            "physics_timestep_ms": self._timestep * 1e3,
        }

    def history(self) -> SimHistory:
        """The recorded episode (arrays, built on demand and cached until the next step)."""
        if self._history is None:
            log, n = self._log, self._n
            self._history = SimHistory(
                t=_frozen(log["t"]),
                robot_pose=_frozen(log["pose"]),
                robot_velocity=_frozen(log["vel"]),
                commands=_frozen(np.reshape(log["cmd"], (-1, 3))),
                obstacle_positions=_frozen(np.array(log["obs_p"]).reshape(len(log["t"]), n, 2)),
                obstacle_velocities=_frozen(np.array(log["obs_v"]).reshape(len(log["t"]), n, 2)),
                clearance=_frozen(log["gap"]),
            )
        return self._history

    def wheel_history(self) -> np.ndarray:
        """Wheel speeds at every sample (k, n_wheels) [rad/s]."""
        return _frozen(self._log["wheel"])

    def snapshot(self) -> SimSnapshot:
        """An immutable record of now, for the planner (``.world()``) or for logging."""
        cfg = self._config
        pose, velocity = self._robot_state()
        return SimSnapshot(
            t=self._t,
            robot_pose=_frozen(pose),
            robot_velocity=_frozen(velocity),
            obstacle_positions=_frozen(self._crowd.position),
            obstacle_velocities=_frozen(self._crowd.velocity),
            obstacle_radii=_frozen(self._crowd.radius),
            robot_radius=cfg.robot_radius,
            field_length=cfg.field_length,
            field_width=cfg.field_width,
        )

    def world(self) -> World:
        """``kp.World`` of now (see :meth:`~kinoplan.sim.SimSnapshot.world`)."""
        return self.snapshot().world()

    # -- rendering -------------------------------------------------------------------

    def render(self, *, camera: str = "overview", width: int = 640, height: int = 480) -> np.ndarray:
        """An RGB image of now (height, width, 3) uint8, from camera ``"overview"`` (a
        raised view from the -y side) or ``"top"``.

        Needs an OpenGL context: headless, set ``MUJOCO_GL=egl`` (Mesa's software
        renderer works; Debian packages ``libegl1 libgl1-mesa-dri``) or
        ``MUJOCO_GL=osmesa`` (``libosmesa6``) before importing mujoco.
        """
        return self._render(self._data, camera, width, height)

    def render_state(
        self, robot_pose, obstacle_positions, *, camera: str = "overview", width: int = 640, height: int = 480
    ) -> np.ndarray:
        """An RGB image of this scene posed at ``robot_pose`` ``[x, y, θ]`` and
        ``obstacle_positions`` (n, 2), e.g. a row of :meth:`history`; the episode's own
        state is left alone. Needs an OpenGL context, as :meth:`render`."""
        pose = as_array(robot_pose, "robot_pose")
        obstacles = as_array(obstacle_positions, "obstacle_positions")
        if pose.shape != (3,):
            raise InvalidInputError(f"robot_pose: expected shape (3,) [x, y, theta], got {describe(robot_pose)}")
        if obstacles.shape != (self._n, 2):
            raise InvalidInputError(f"obstacle_positions: expected shape ({self._n}, 2), got {obstacles.shape}")
        scratch = self._mujoco.MjData(self._model)
        scratch.qpos[0:3] = pose
        scratch.qpos[3:] = obstacles.ravel()
        self._mujoco.mj_forward(self._model, scratch)
        return self._render(scratch, camera, width, height)

    def _render(self, data, camera: str, width: int, height: int) -> np.ndarray:
        if camera not in ("overview", "top"):
            raise InvalidInputError(f"camera: expected 'overview' or 'top', got {describe(camera)}")
        key = (width, height)
        renderer = self._renderers.get(key)
        if renderer is None:
            renderer = self._mujoco.Renderer(self._model, height=height, width=width)
            self._renderers[key] = renderer
        renderer.update_scene(data, camera=camera)
        return renderer.render()

    def close(self) -> None:
        """Free the renderers' GL contexts (the simulation itself holds none)."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
