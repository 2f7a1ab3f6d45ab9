<?xml version="1.0"?>
<!-- The force-setpoint relay, beside a FerRobotics ACF driver that holds its last force.

       ROS_PACKAGE_PATH=$PWD/launch roslaunch teleosand_ros acf_relay.launch \
           acf_force:=/acf/ACF/force

     It forwards the controller's scalar setpoint (force_setpoint_scalar) to the driver's
     std_msgs/Float32 force topic and publishes zero there at its own rate once the setpoints
     are older than relay_timeout, NaN or negative. Start it on the driver's computer, with the
     driver, so that losing the controller or the network between them leaves the relay and
     the driver together (docs/ros.md, "A force-setpoint relay"); ur_acf.launch includes it
     when both run on one computer. -->
<launch>
  <arg name="acf_force" default="acf/force" doc="the ACF driver's std_msgs/Float32 force topic: ~/ACF/force of the ROS 1 driver's node"/>
  <arg name="relay_timeout" default="150ms"/>

  <node pkg="teleosand_ros" type="ros-relay" name="teleosand_relay" output="screen"
        respawn="true">
    <param name="timeout" value="$(arg relay_timeout)"/>
    <!-- the scalar setpoint: unsigned, whatever ~force_axis and ~force_sign the wrench has -->
    <param name="topics/setpoint" value=""/>
    <param name="topics/setpoint_scalar" value="force_setpoint_scalar"/>
    <param name="topics/command_scalar" value="$(arg acf_force)"/>
  </node>
</launch>
