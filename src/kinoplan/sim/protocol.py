"""The face every episode simulator shows to the front ends (``SimulatorLike``).

Front ends (``kinoplan simulate``, ``demo``, ``bench online``, the Gymnasium adapter)
drive a simulator only through these names, so kinoplan's kinematic
:class:`~kinoplan.sim.Simulator` and the MuJoCo physics simulator
(:class:`kinoplan.physics.MujocoSimulator`) are interchangeable. A simulator for one's
own robot model can slot in the same way: it needs these members, nothing else.

The protocol is structural (``typing.Protocol``): nothing has to inherit from it, and
``isinstance(sim, SimulatorLike)`` checks that the members exist (not their types).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    import numpy as np

    from .simulator import SimHistory, SimSnapshot

__all__ = ["SimConfigLike", "SimulatorLike"]


@runtime_checkable
class SimConfigLike(Protocol):
    """What a front end reads from ``sim.config``."""

    @property
    def dt(self) -> float:
        """One :meth:`SimulatorLike.step` [s]; the control period must be a whole multiple."""
        ...

    @property
    def robot_radius(self) -> float:
        """Radius of the controlled robot [m]."""
        ...

    @property
    def field_length(self) -> float: ...

    @property
    def field_width(self) -> float: ...


@runtime_checkable
class SimulatorLike(Protocol):
    """One episode of the controlled robot among obstacle robots, advanced by body commands.

    Members
    -------
    step(command)
        Advance ``config.dt`` under the body-frame command ``[u, v, r]`` (m/s, m/s, rad/s).
    t
        Simulation time [s].
    config
        A :class:`SimConfigLike` (``dt``, ``robot_radius``, field size).
    robot_pose, robot_velocity
        ``[x, y, θ]`` and world-frame ``[ẋ, ẏ, ω]`` now (copies).
    goal
        ``(x, y)`` of the episode's goal [m]; ``distance_to_goal`` from the robot's centre.
    contacts, min_clearance
        Contact events so far (separated -> overlapping, per obstacle) and the smallest
        robot-obstacle surface distance so far [m] (negative after an overlap).
    snapshot()
        A :class:`~kinoplan.sim.SimSnapshot` of now (the planner's view).
    history()
        A :class:`~kinoplan.sim.SimHistory` of the episode so far.
    """

    @property
    def config(self) -> SimConfigLike: ...

    @property
    def t(self) -> float: ...

    @property
    def robot_pose(self) -> np.ndarray: ...

    @property
    def robot_velocity(self) -> np.ndarray: ...

    @property
    def goal(self) -> np.ndarray: ...

    @property
    def distance_to_goal(self) -> float: ...

    @property
    def contacts(self) -> int: ...

    @property
    def min_clearance(self) -> float: ...

    def step(self, command) -> None: ...

    def snapshot(self) -> SimSnapshot: ...

    def history(self) -> SimHistory: ...
