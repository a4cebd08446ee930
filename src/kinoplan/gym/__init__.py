"""kinoplan.gym: a Gymnasium environment of the paper's navigation task, on the kinematic
or the MuJoCo simulator, and kinoplan's Navigator as a reference policy.

Importing this package registers ``"kinoplan/Navigate-v0"``, so ``gymnasium.make`` and
``gymnasium.make_vec`` find it (also as ``"kinoplan.gym:kinoplan/Navigate-v0"`` without
importing first). Needs the ``gym`` extra (``pip install 'kinoplan[gym]'``), and the
``mujoco`` extra for ``sim="mujoco"``.
"""

import gymnasium as _gymnasium

from .baseline import NavigatorPolicy
from .env import ENV_ID, NavigationEnv

__all__ = ["ENV_ID", "NavigationEnv", "NavigatorPolicy"]

if ENV_ID not in _gymnasium.registry:
    # One control tick per step; the environment truncates at its own max_time (40 s).
    _gymnasium.register(id=ENV_ID, entry_point="kinoplan.gym.env:NavigationEnv")
