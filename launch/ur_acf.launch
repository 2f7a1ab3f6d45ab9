<?xml version="1.0"?>
<!-- teleosand on a Universal Robots arm with a FerRobotics ACF on its flange.

       ROS_PACKAGE_PATH=$PWD/launch roslaunch teleosand_ros ur_acf.launch \
           acf_force:=/acf/ACF/force part_xyz:="['600mm', '0mm', '20mm']" \
           part_rpy:="['0deg', '0deg', '90deg']"

     Started beside ur_robot_driver (with its twist_controller running) and the ACF driver:
     - the tool's pose and velocity come from TF (base_frame <- tool_frame, which the driver's
       robot_state_publisher puts on /tf); tool_frame must be the pad centre (a frame of the
       URDF, or a static transform from tool0);
     - the part lies at part_xyz / part_rpy in base_frame: the controller publishes it on
       /tf_static as base_frame -> part_frame;
     - the velocity command goes to twist_controller/command as an unstamped
       geometry_msgs/Twist in base_frame, which is what the twist_controller takes;
     - the force setpoint goes through the relay (teleosand ros-relay), which zeroes the ACF
       when the controller goes quiet, to the ACF driver's scalar force topic acf_force.
     sim:=true starts the simulated plant in the arm's and the ACF's place: it publishes the
     tool on /tf in base_frame and takes the same Twist and force topics (for a check on a
     machine without the robot). -->
<launch>
  <arg name="rate" default="100Hz" doc="controller loop rate, with its unit"/>
  <arg name="part" default="table41-unconstrained-depth"
       doc="built-in scenario name, or a TOML file with a scenario-style [part] table"/>
  <arg name="config" default="" doc="controller configuration TOML"/>
  <arg name="record" default="" doc="JSON-lines file of every tick's inputs and command"/>
  <arg name="base_frame" default="base" doc="the frame the twist_controller commands in"/>
  <arg name="tool_frame" default="tool0" doc="the pad centre's frame on /tf"/>
  <arg name="part_frame" default="part"/>
  <arg name="part_xyz" default="['0m', '0m', '0m']" doc="part origin in base_frame, with units"/>
  <arg name="part_rpy" default="['0deg', '0deg', '0deg']" doc="part roll, pitch, yaw in base_frame"/>
  <arg name="twist_topic" default="twist_controller/command"/>
  <arg name="acf_force" default="acf/force" doc="the ACF driver's std_msgs/Float32 force topic: ~/ACF/force of the ROS 1 driver's node"/>
  <arg name="relay_timeout" default="150ms"/>
  <arg name="relay" default="true" doc="start the force relay here (false: acf_relay.launch runs beside the driver)"/>
  <arg name="sim" default="false" doc="the simulated plant in the arm's and the ACF's place"/>
  <arg name="use_sim_time" default="false" doc="tick on ROS time from /clock"/>

  <!-- Set, not inherited: a /use_sim_time left true by an earlier launch would stall the loop. -->
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>

  <!-- Not required: a controller that dies must leave the relay zeroing the ACF. -->
  <node pkg="teleosand_ros" type="ros-node" name="teleosand_controller" output="screen">
    <param name="rate" value="$(arg rate)"/>
    <param name="part" value="$(arg part)"/>
    <param name="config" value="$(arg config)"/>
    <param name="record" value="$(arg record)"/>
    <param name="tool_pose_source" value="tf"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="tool_frame" value="$(arg tool_frame)"/>
    <param name="frame_id" value="$(arg part_frame)"/>
    <param name="part_pose/xyz" type="yaml" value="$(arg part_xyz)"/>
    <param name="part_pose/rpy" type="yaml" value="$(arg part_rpy)"/>
    <param name="twist_type" value="unstamped"/>
    <param name="twist_frame" value="base"/>
    <param name="topics/twist_command" value="$(arg twist_topic)"/>
    <!-- the ACF's own force reading is not a WrenchStamped: nothing to log it from -->
    <param name="topics/force_measured" value=""/>
  </node>

  <!-- Beside the ACF driver: only the relay publishes on the driver's force topic. On a cell
       where the driver runs on another computer, start acf_relay.launch there, beside it, and
       this file with relay:=false. -->
  <include if="$(arg relay)" file="$(dirname)/acf_relay.launch">
    <arg name="acf_force" value="$(arg acf_force)"/>
    <arg name="relay_timeout" value="$(arg relay_timeout)"/>
  </include>

  <node if="$(arg sim)" pkg="teleosand_ros" type="ros-plant" name="teleosand_sim_arm"
        output="screen" required="true">
    <param name="publish_tf" value="true"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="tool_frame" value="$(arg tool_frame)"/>
    <param name="frame_id" value="$(arg part_frame)"/>
    <param name="part_pose/xyz" type="yaml" value="$(arg part_xyz)"/>
    <param name="part_pose/rpy" type="yaml" value="$(arg part_rpy)"/>
    <param name="twist_type" value="unstamped"/>
    <param name="twist_frame" value="base"/>
    <param name="topics/twist_command" value="$(arg twist_topic)"/>
    <param name="topics/force_setpoint_scalar" value="$(arg acf_force)"/>
    <!-- what the arm really does, in the part frame, for a check; the controller uses TF -->
    <param name="topics/twist" value="sim/tool_twist"/>
    <param name="topics/pose" value="sim/tool_pose"/>
  </node>
</launch>
