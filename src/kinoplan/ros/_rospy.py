"""Import ``rospy`` from Debian's ROS 1 packages, also into a venv interpreter.

Debian bookworm packages ROS 1 (``python3-rospy`` and friends) for ``/usr/bin/python3``
under ``/usr/lib/python3/dist-packages``. A venv made from another Python 3.11 does not
see that directory. Rather than a ``.pth`` file, which would put every Debian package on
the path of every program in the venv, :func:`import_rospy` appends the directory to
``sys.path`` only when ``rospy`` is not importable otherwise, and only in the process
that asks for ROS. Appended last, it never shadows the venv's own numpy or others.
"""

from __future__ import annotations

import importlib
import os
import sys
from types import ModuleType

__all__ = ["DEBIAN_DIST_PACKAGES", "RosUnavailableError", "import_rospy", "ros_available"]

#: Where Debian installs Python packages for its own interpreter (ROS 1 among them).
DEBIAN_DIST_PACKAGES = "/usr/lib/python3/dist-packages"

_HOW_TO = (
    "apt-get install -y --no-install-recommends python3-rospy python3-rosmaster python3-geometry-msgs "
    "python3-nav-msgs python3-visualization-msgs python3-tf2-ros ros-core"
)


class RosUnavailableError(ImportError):
    """ROS 1's Python packages are not installed (see the README's "with ROS")."""


def import_rospy() -> ModuleType:
    """``rospy``, importing it from :data:`DEBIAN_DIST_PACKAGES` if needed.

    Raises
    ------
    RosUnavailableError
        With the apt line that installs ROS 1, when ``rospy`` cannot be imported.
    """
    try:
        return importlib.import_module("rospy")
    except ImportError:
        pass
    if os.path.isdir(DEBIAN_DIST_PACKAGES) and DEBIAN_DIST_PACKAGES not in sys.path:
        sys.path.append(DEBIAN_DIST_PACKAGES)
    try:
        return importlib.import_module("rospy")
    except ImportError as exc:
        raise RosUnavailableError(f"rospy (ROS 1) is not importable ({exc}); install it with: {_HOW_TO}") from exc


def ros_available() -> tuple[bool, str]:
    """Whether ROS 1 can be used here, and why not (the install line) when it cannot."""
    try:
        import_rospy()
        for name in ("geometry_msgs.msg", "nav_msgs.msg", "visualization_msgs.msg", "std_msgs.msg"):
            importlib.import_module(name)
    except ImportError as exc:
        return False, str(exc) if isinstance(exc, RosUnavailableError) else f"{exc}; install with: {_HOW_TO}"
    return True, ""
