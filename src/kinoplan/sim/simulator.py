"""The episode simulator: the controlled robot, the other robots, contacts and history.

It stands in for the paper's Gazebo MSL simulation (§IV-D): 60 Hz ticks, a robot driven
by body-frame velocity commands through an actuator model
(:mod:`kinoplan.sim.robot`), other robots that move by their own behaviours and ignore
the controlled one (:mod:`kinoplan.sim.obstacles`). It records the metrics the
experiments report: contact events and the minimum clearance, both exact for the
linear interpolation of the ticks (:mod:`kinoplan.sim.contacts`).

Everything random comes from the ``rng`` passed in, so an episode is a pure function of
its configuration, start, goal, seed and commands.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._validation import as_array, as_vec2, describe
from ..errors import InvalidInputError
from .config import Behaviour, ObstacleSpec, SimConfig, _check_spec_fits
from .contacts import clearance, swept_clearance
from .obstacles import ObstacleCrowd
from .robot import OmniRobot

if TYPE_CHECKING:
    from ..world import World

__all__ = ["ContactEvent", "EpisodeState", "SimHistory", "SimSnapshot", "Simulator", "place_obstacles"]


def _frozen(a) -> np.ndarray:
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True)
class ContactEvent:
    """The controlled robot started to overlap obstacle ``obstacle`` during the tick
    ending at ``t`` [s] (at ``t = 0`` if it overlapped from the start)."""

    t: float
    obstacle: int


@dataclass(frozen=True, slots=True)
class SimSnapshot:
    """The simulator's state at one instant; arrays are read-only copies.

    Attributes
    ----------
    t : float
        Simulation time [s].
    robot_pose : (3,) array
        ``[x, y, θ]`` (m, m, rad; θ in ``(-π, π]``).
    robot_velocity : (3,) array
        World-frame ``[ẋ, ẏ, ω]`` (m/s, m/s, rad/s).
    obstacle_positions, obstacle_velocities : (n, 2) arrays
        Centres [m] and world-frame velocities [m/s] of the other robots.
    obstacle_radii : (n,) array
        Their radii [m].
    robot_radius : float
        [m].
    field_length, field_width : float
        The field [m], centred at the origin.
    """

    t: float
    robot_pose: np.ndarray
    robot_velocity: np.ndarray
    obstacle_positions: np.ndarray
    obstacle_velocities: np.ndarray
    obstacle_radii: np.ndarray
    robot_radius: float
    field_length: float
    field_width: float

    @property
    def robot_state(self) -> np.ndarray:
        """The planner's state ``[x, y, vx, vy]`` of the robot (4,)."""
        return np.concatenate([self.robot_pose[:2], self.robot_velocity[:2]])

    def world(self) -> World:
        """A ``kp.World`` of this instant: obstacles as circles moving at their current
        velocities (paper eqs. 3-4), positions at the World's ``t = 0`` = this snapshot.

        Imports :mod:`kinoplan.world` on first use.
        """
        # Lazy import: the world (~0.3 s of import with its kernels) loads on first use.
        import kinoplan as kp

        obstacles = [
            kp.MovingCircle(position=p, velocity=v, radius=float(r))
            for p, v, r in zip(self.obstacle_positions, self.obstacle_velocities, self.obstacle_radii)
        ]
        field = kp.Field(length=self.field_length, width=self.field_width)
        return kp.World(obstacles=obstacles, field=field, robot_radius=self.robot_radius)


@dataclass(frozen=True, slots=True)
class SimHistory:
    """Everything recorded over an episode, one row per sample (the start and every tick).

    Attributes
    ----------
    t : (k,) array
        Times [s].
    robot_pose : (k, 3) array
        ``[x, y, θ]``.
    robot_velocity : (k, 3) array
        World-frame ``[ẋ, ẏ, ω]``.
    commands : (k - 1, 3) array
        Body-frame ``[u, v, r]`` applied from ``t[i]`` to ``t[i + 1]``.
    obstacle_positions, obstacle_velocities : (k, n, 2) arrays
    clearance : (k,) array
        Smallest robot-obstacle surface distance at each sample [m] (``inf`` without
        obstacles); the episode's ``min_clearance`` also covers the instants between.
    """

    t: np.ndarray
    robot_pose: np.ndarray
    robot_velocity: np.ndarray
    commands: np.ndarray
    obstacle_positions: np.ndarray
    obstacle_velocities: np.ndarray
    clearance: np.ndarray


def place_obstacles(
    config: SimConfig, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator, n: int | None = None
) -> list[ObstacleSpec]:
    """Random initial obstacles between ``start`` and ``goal`` (2,), behaviours cycled
    from ``config.behaviours``.

    Crossers are spread along the path (stratified fractions in ``[0.2, 0.8]``) and put
    on their crossing lines; the others in a band ±4 m about the path between 15 % and
    85 % of it. All start at least ``clearance_from_start`` from the start and the goal,
    0.3 m apart from each other, and move at their cruise speed, drawn in
    ``[0.6, 1] x obstacle_max_speed``.
    """
    n = config.n_obstacles if n is None else n
    along = goal - start
    length = float(np.hypot(*along))
    direction = along / length if length > 0.0 else np.array([1.0, 0.0])
    normal = np.array([-direction[1], direction[0]])
    radius = config.obstacle_radius
    bound = config.half_extent - radius
    behaviours = [config.behaviours[i % len(config.behaviours)] for i in range(n)]
    n_cross = sum(b is Behaviour.CROSS for b in behaviours)
    placed: list[np.ndarray] = []
    specs: list[ObstacleSpec] = []
    k_cross = 0
    for behaviour in behaviours:
        for _attempt in range(2000):
            if behaviour is Behaviour.CROSS:
                frac = 0.2 + 0.6 * (k_cross + rng.uniform()) / n_cross
                lateral = rng.uniform(-config.cross_half_width, config.cross_half_width)
            else:
                frac = rng.uniform(0.15, 0.85)
                lateral = rng.uniform(-4.0, 4.0)
            p = start + frac * length * direction + lateral * normal
            if np.any(np.abs(p) > bound - 0.5):
                continue
            if min(np.hypot(*(p - start)), np.hypot(*(p - goal))) < config.clearance_from_start:
                continue
            if any(np.hypot(*(p - q)) < 2.0 * radius + 0.3 for q in placed):
                continue
            break
        else:
            raise InvalidInputError(
                f"n_obstacles: could not place {n} obstacles of radius {radius} m between start and goal; "
                f"got stuck at obstacle {len(placed)}"
            )
        if behaviour is Behaviour.CROSS:
            k_cross += 1
        cruise = config.obstacle_max_speed * rng.uniform(0.6, 1.0)
        heading = rng.uniform(-math.pi, math.pi)
        velocity = (
            (0.0, 0.0) if behaviour is Behaviour.STATIC else (cruise * math.cos(heading), cruise * math.sin(heading))
        )
        placed.append(p)
        specs.append(ObstacleSpec(position=tuple(p), behaviour=behaviour, velocity=velocity, speed=cruise))
    return specs


class EpisodeState:
    """What every kinoplan simulator keeps the same way: the clock, start and goal, the
    obstacles' behaviours, and the contact bookkeeping (events when a robot-obstacle pair
    goes from separated to overlapping, the least clearance over all instants, and
    whether the robot left the field). :class:`Simulator` and the MuJoCo simulator share
    it; each sets the attributes in its constructor and calls :meth:`_note_contacts`
    after every step."""

    _config: SimConfig
    _t: float
    _step: int
    _start: np.ndarray
    _goal: np.ndarray
    _crowd: ObstacleCrowd
    _events: list[ContactEvent]
    _overlap: np.ndarray
    _min_clearance: float
    _left_field: bool
    _log: dict

    def _note_contacts(self, swept: np.ndarray, gap: np.ndarray) -> None:
        """Fold in one step: ``swept`` the least clearance per obstacle over the step,
        ``gap`` the clearance per obstacle at its end [m]."""
        for i in np.flatnonzero(~self._overlap & (swept < 0.0)):
            self._events.append(ContactEvent(self._t, int(i)))
        self._overlap = gap < 0.0
        if swept.size:
            self._min_clearance = min(self._min_clearance, float(swept.min()))

    @property
    def config(self) -> SimConfig:
        return self._config

    @property
    def t(self) -> float:
        """Simulation time [s] (``steps · dt``, no accumulated rounding)."""
        return self._t

    @property
    def steps(self) -> int:
        return self._step

    @property
    def start_pose(self) -> np.ndarray:
        return self._start

    @property
    def goal(self) -> np.ndarray:
        return self._goal

    @property
    def obstacle_behaviours(self) -> tuple[Behaviour, ...]:
        return self._crowd.behaviours

    @property
    def contacts(self) -> int:
        """Number of contact events so far (separated -> overlapping, per obstacle)."""
        return len(self._events)

    @property
    def contact_events(self) -> tuple[ContactEvent, ...]:
        return tuple(self._events)

    @property
    def min_clearance(self) -> float:
        """Smallest surface distance between the robot and any obstacle so far [m],
        over all instants (linear interpolation between ticks); negative when they
        overlapped, ``inf`` without obstacles."""
        return self._min_clearance

    @property
    def clearance(self) -> float:
        """Smallest surface distance between the robot and any obstacle now [m]."""
        return self._log["gap"][-1]

    @property
    def left_field(self) -> bool:
        """Whether the robot (its whole disc) ever left the field at a tick."""
        return self._left_field


class Simulator(EpisodeState):
    """One episode: the controlled robot among moving obstacle robots, ticked at ``dt``.

    Parameters
    ----------
    config : SimConfig, optional
        Defaults to ``SimConfig()``.
    start_pose : (3,) floats
        The robot's initial ``[x, y, θ]`` (m, m, rad), at rest.
    goal : (2,) floats
        Goal position ``(x, y)`` [m]; crossers shuttle across the start-goal segment.
    rng : numpy.random.Generator or int or None
        The episode's only source of randomness (``np.random.default_rng(rng)``): obstacle
        placement, wander targets, velocity noise.
    obstacles : sequence of ObstacleSpec, optional
        Place the obstacles by hand instead of ``config.n_obstacles`` random ones.

    Notes
    -----
    A tick: the robot moves under the command (lag, limits, noise), then the obstacles
    (chasers steer at the robot's position at the start of the tick), then contacts are
    checked over the tick. Contact events are counted per obstacle, on each transition
    from separated to overlapping (so a long overlap is one event; two obstacles hit are
    two). Clearance is the surface distance ``|p_robot - p_i| - (r_robot + r_i)``.

    Examples
    --------
    >>> import numpy as np
    >>> sim = Simulator(SimConfig(n_obstacles=2), start_pose=(-8, -5, 0), goal=(8, 5), rng=1)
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
    ):
        if config is None:
            config = SimConfig()
        elif not isinstance(config, SimConfig):
            raise InvalidInputError(f"config: expected a SimConfig, got {describe(config)}")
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

        self._config = config
        self._start = _frozen(start)
        self._goal = _frozen(goal)
        start = start.copy()
        start[2] = math.pi - (math.pi - start[2]) % (2.0 * math.pi)
        self._robot = OmniRobot(config, start)
        self._crowd = ObstacleCrowd(config, specs, np.stack([start[:2], goal]), self._rng)
        self._radius_sum = config.robot_radius + self._crowd.radius
        self._step = 0
        self._t = 0.0

        gap = self._gaps()
        self._overlap = gap < 0.0
        self._events: list[ContactEvent] = [ContactEvent(0.0, int(i)) for i in np.flatnonzero(self._overlap)]
        self._min_clearance = float(gap.min()) if gap.size else math.inf
        self._left_field = self._outside_field()
        self._log: dict[str, list] = {k: [] for k in ("t", "pose", "vel", "cmd", "obs_p", "obs_v", "gap")}
        self._record(gap)
        self._history: SimHistory | None = None

    # -- stepping --------------------------------------------------------------------

    def step(self, command) -> None:
        """Advance one tick of ``config.dt`` under the body-frame command ``[u, v, r]``
        (m/s, m/s, rad/s)."""
        cmd = as_array(command, "command")
        if cmd.shape != (3,):
            raise InvalidInputError(f"command: expected shape (3,) [u, v, r], got {describe(command)}")
        robot_before = self._robot.pose[:2].copy()
        obstacles_before = self._crowd.position.copy()
        self._robot.step(cmd, self._rng)
        self._crowd.step(robot_before, self._rng)
        self._step += 1
        self._t = self._step * self._config.dt

        robot_after = self._robot.pose[:2]
        swept = swept_clearance(
            robot_before[None, :] - obstacles_before, robot_after[None, :] - self._crowd.position, self._radius_sum
        )
        gap = self._gaps()
        self._note_contacts(swept, gap)
        self._left_field = self._left_field or self._outside_field()
        self._log["cmd"].append(cmd.copy())
        self._record(gap)
        self._history = None

    def _gaps(self) -> np.ndarray:
        return clearance(self._robot.pose[None, :2] - self._crowd.position, self._radius_sum)

    def _outside_field(self) -> bool:
        return bool(np.any(np.abs(self._robot.pose[:2]) > self._config.half_extent - self._config.robot_radius))

    def _record(self, gap: np.ndarray) -> None:
        log = self._log
        log["t"].append(self._t)
        log["pose"].append(self._robot.pose.copy())
        log["vel"].append(self._robot.velocity.copy())
        log["obs_p"].append(self._crowd.position.copy())
        log["obs_v"].append(self._crowd.velocity.copy())
        log["gap"].append(float(gap.min()) if gap.size else math.inf)

    # -- state -----------------------------------------------------------------------

    @property
    def robot_pose(self) -> np.ndarray:
        """``[x, y, θ]`` now (a copy; θ in ``(-π, π]``)."""
        return self._robot.pose.copy()

    @property
    def robot_velocity(self) -> np.ndarray:
        """World-frame ``[ẋ, ẏ, ω]`` now (a copy)."""
        return self._robot.velocity.copy()

    @property
    def robot_state(self) -> np.ndarray:
        """The planner's state ``[x, y, vx, vy]`` now."""
        return np.concatenate([self._robot.pose[:2], self._robot.velocity[:2]])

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
        return float(np.hypot(*(self._robot.pose[:2] - self._goal)))

    def history(self) -> SimHistory:
        """The recorded episode (arrays, built on demand and cached until the next step)."""
        if self._history is None:
            log, n = self._log, self._crowd.n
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

    def snapshot(self) -> SimSnapshot:
        """An immutable record of now, for the planner (``.world()``) or for logging."""
        cfg = self._config
        return SimSnapshot(
            t=self._t,
            robot_pose=_frozen(self._robot.pose),
            robot_velocity=_frozen(self._robot.velocity),
            obstacle_positions=_frozen(self._crowd.position),
            obstacle_velocities=_frozen(self._crowd.velocity),
            obstacle_radii=_frozen(self._crowd.radius),
            robot_radius=cfg.robot_radius,
            field_length=cfg.field_length,
            field_width=cfg.field_width,
        )

    def world(self) -> World:
        """``kp.World`` of now (see :meth:`SimSnapshot.world`)."""
        return self.snapshot().world()
