"""kinoplan.ros: ROS 1 nodes around the :class:`~kinoplan.Navigator` and kinoplan's simulator.

An adapter (docs/architecture.md, "Layers"): the nodes convert messages and call the runtime; every
decision (planning, tracking, fallbacks, obstacle velocity estimates) stays in the
``Navigator``. ``import kinoplan`` never imports this package, and importing it does not
import ``rospy``: that happens when a node is built (:mod:`kinoplan.ros._rospy` finds
Debian's ROS 1 packages for a venv interpreter).

* :mod:`kinoplan.ros.conversions` — messages to arrays and back (no ROS needed to read).
* :mod:`kinoplan.ros.node` — ``kinoplan ros``: odometry, goal and obstacles in; body-frame
  ``cmd_vel`` at 60 Hz, the plan, markers and a status out.
* :mod:`kinoplan.ros.sim_node` — ``kinoplan ros-sim``: the paper's scenario as a node
  (odometry, obstacles, ``/clock``; takes ``cmd_vel``).

A ROS 2 node would be a sibling of :mod:`~kinoplan.ros.node` of the same size: the
conversions read messages by field name, and ROS 2's messages have the same fields.
"""

from __future__ import annotations

from .._lazy import lazy_namespace

# The nodes and conversions load on first use; none of them imports rospy at import.
_EXPORTS = {
    "RosUnavailableError": "kinoplan.ros._rospy",
    "ros_available": "kinoplan.ros._rospy",
    "NavigatorNode": "kinoplan.ros.node",
    "NodeConfig": "kinoplan.ros.node",
    "NodeStatus": "kinoplan.ros.node",
    "SimNode": "kinoplan.ros.sim_node",
    "SimNodeConfig": "kinoplan.ros.sim_node",
    "Transform2D": "kinoplan.ros.conversions",
    "obstacles_from_markers": "kinoplan.ros.conversions",
    "markers_from_obstacles": "kinoplan.ros.conversions",
    "goal_from_pose_stamped": "kinoplan.ros.conversions",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
