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
The runtime's PI tracker (paper gains ``a_P = 3``, ``a_I = 5``; feed-forward read 75 ms
ahead, ``TrackerConfig.feedforward_lookahead``) was tuned on the kinematic base's 60 ms
lag. The wheel model's speed loops are given the same translational time constant
(``PhysicsConfig.wheel_gain``), so the same look-ahead is best against them too.
``kinoplan bench physics`` measured, over the paper's episode with seeds 1-10 and the
product default ``OnlineConfig()`` (mean distance between robot and reference):

==========================  =========  ======  =====
look-ahead, a_P, a_I        kinematic  MuJoCo  ratio
==========================  =========  ======  =====
0 ms, 3, 5 (paper's law)    16.5 mm    16.8    1.02
50 ms, 3, 5                 4.7        4.6     0.97
75 ms, 3, 5 (default)       1.5        1.8     1.22
100 ms, 3, 5                7.4        7.4     1.00
75 ms, 5, 10                0.9        1.1     1.25
75 ms, 2, 3                 2.1        2.5     1.22
==========================  =========  ======  =====

Every episode reached the goal without contact in both simulators. The 75 ms
look-ahead is best in both; under the wheel model the error stays within 1.25x of the
kinematic base's for every variant. Stiffer gains (5, 10) cut the error by a third in
both simulators (a candidate default for the tracker; the paper's gains are kept here).
"""

from .config import PhysicsConfig
from .scenarios import paper_scenario
from .simulator import MujocoSimulator, require_mujoco
from .wheels import OmniKinematics

__all__ = ["MujocoSimulator", "OmniKinematics", "PhysicsConfig", "paper_scenario", "require_mujoco"]
