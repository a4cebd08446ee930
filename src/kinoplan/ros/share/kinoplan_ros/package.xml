<?xml version="1.0"?>
<!-- A ROS package only so that roslaunch finds the launch file and the two node scripts
     (put the folder above this one on ROS_PACKAGE_PATH); kinoplan itself is a pip package. -->
<package format="2">
  <name>kinoplan_ros</name>
  <version>0.1.0</version>
  <description>Launch files for kinoplan's ROS 1 nodes: the Navigator node and the simulator node.</description>
  <maintainer email="kinoplan@example.invalid">kinoplan</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
</package>
