<?xml version="1.0"?>
<!-- This folder is a ROS package only so that roslaunch can find teleosand's two nodes
     (nodes/ros-node, nodes/ros-plant): put it on ROS_PACKAGE_PATH. Nothing here is built. -->
<package format="2">
  <name>teleosand_ros</name>
  <version>0.1.0</version>
  <description>teleosand's teleoperated-sanding controller and simulated plant as ROS 1 nodes</description>
  <maintainer email="teleosand@example.invalid">teleosand</maintainer>
  <license>MIT</license>
  <exec_depend>rospy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
</package>
