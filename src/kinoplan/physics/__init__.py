"""kinoplan.physics: the episode simulator in MuJoCo (the paper's Gazebo role).

A 30 kg MSL robot on three or four omni wheels with speed and torque limits, obstacle
robots as bodies driven by the same behaviours as :mod:`kinoplan.sim`, real contacts
with their impulses reported, boards around the 22 x 14 m carpet and the MSL lines. It
has the face of :class:`kinoplan.sim.SimulatorLike`, so every front end drives it like
the kinematic simulator (``kinoplan simulate --sim mujoco``).

Needs the ``mujoco`` extra (``pip install 'kinoplan[mujoco]'``); importing this package
without it works, building a simulator raises an ImportError that says so. The
simulation needs no GL context; only :meth:`MujocoSimulator.render` does.

Tracking under physics
----------------------
The online loop's PI tracker (paper gains ``a_P = 3``, ``a_I = 5``; feed-forward read
75 ms ahead, ``TrackerConfig.feedforward_lookahead``) was tuned on the kinematic base's
60 ms lag. The wheel model's speed loops are given the same translational time constant
(``PhysicsConfig.wheel_gain``), so the same look-ahead is best against them too.
``kinoplan bench physics`` measured, over the paper's episode with seeds 1-10 (mean
distance robot-reference):

==========================  =========  ======  =====
look-ahead, a_P, a_I        kinematic  MuJoCo  ratio
==========================  =========  ======  =====
0 ms, 3, 5 (paper)          15.6 mm    14.4    0.93
50 ms, 3, 5                 6.8        7.7     1.13
75 ms, 3, 5 (default)       4.9        6.1     1.24
100 ms, 3, 5                8.0        9.4     1.18
75 ms, 5, 10                6.1        5.4     0.89
75 ms, 2, 3                 5.7        7.1     1.25
==========================  =========  ======  =====

Every episode reached the goal without contact in both simulators. The default stays:
it is best for the kinematic base and within 1.25x of it in MuJoCo; stiffer gains
(5, 10) would gain 12 % in MuJoCo and lose 23 % on the kinematic base.
"""

from .config import PhysicsConfig
from .scenarios import paper_scenario
from .simulator import MujocoSimulator, require_mujoco
from .wheels import OmniKinematics

__all__ = ["MujocoSimulator", "OmniKinematics", "PhysicsConfig", "paper_scenario", "require_mujoco"]
