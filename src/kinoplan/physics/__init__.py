"""kinoplan.physics: the episode simulator in MuJoCo (the paper's Gazebo role).

A 30 kg MSL robot on three or four omni wheels with speed and torque limits, obstacle
robots as bodies driven by the same behaviours as :mod:`kinoplan.sim`, real contacts
with their impulses reported, boards around the 22 x 14 m carpet and the MSL lines. It
has the face of :class:`kinoplan.sim.SimulatorLike`, so every front end drives it like
the kinematic simulator (``kinoplan simulate --sim mujoco``).

Needs the ``mujoco`` extra (``pip install 'kinoplan[mujoco]'``); importing this package
without it works, building a simulator raises an ImportError that says so. The
simulation needs no GL context; only :meth:`MujocoSimulator.render` does.
"""

from .config import PhysicsConfig
from .scenarios import paper_scenario
from .simulator import MujocoSimulator, require_mujoco
from .wheels import OmniKinematics

__all__ = ["MujocoSimulator", "OmniKinematics", "PhysicsConfig", "paper_scenario", "require_mujoco"]
