<?xml version="1.0"?>
<!-- The whole teleoperation loop without hardware: teleosand's controller node, the simulated
     plant (robot + force unit), and joy_node where the ROS joy package is installed.

       ROS_PACKAGE_PATH=$PWD/launch roslaunch teleosand_ros sim.launch [rate:=500Hz] [joy:=true]
         [ns:=cell1] [use_sim_time:=true]

     The nodes' topics resolve in the namespace `ns` (the root by default): joy, tool_twist,
     force_setpoint, ... meet there without remapping, and two cells in two namespaces do not
     collide; the controller's status is its own (~status, ~status_values), its diagnostics go
     to the standard /diagnostics. Without joy_node, publish sensor_msgs/Joy on joy (in `ns`)
     yourself (README, "ROS integration"). With use_sim_time:=true both nodes tick on /clock
     (a simulator, or rosbag play with its clock option).
     Every parameter of the controller configuration file can be set as a <param> of the
     controller node under the same name, e.g. <param name="limits/max_force" value="40N"/>. -->
<launch>
  <arg name="rate" default="100Hz" doc="controller loop rate, with its unit (500Hz)"/>
  <arg name="plant_rate" default="200Hz" doc="plant measurement rate, with its unit (200Hz)"/>
  <arg name="part" default="table41-unconstrained-depth"
       doc="built-in scenario name, or a TOML file with a scenario-style [part] table"/>
  <arg name="config" default="" doc="controller configuration TOML (teleosand teleop --config)"/>
  <arg name="plant" default="lag+delay" doc="ideal, lag, delay, lag+delay or full"/>
  <arg name="record" default="" doc="JSON-lines file of every tick's inputs and command"/>
  <arg name="joy" default="false" doc="start joy_node (needs the ROS joy package)"/>
  <arg name="joy_dev" default="/dev/input/js0"/>
  <arg name="ns" default="/" doc="namespace of the cell's nodes and topics"/>
  <arg name="use_sim_time" default="false" doc="tick on ROS time from /clock"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <group ns="$(arg ns)">

    <node pkg="teleosand_ros" type="ros-plant" name="teleosand_plant" output="screen"
          required="true">
      <param name="plant" value="$(arg plant)"/>
      <param name="rate" value="$(arg plant_rate)"/>
    </node>

    <node pkg="teleosand_ros" type="ros-node" name="teleosand_controller" output="screen"
          required="true">
      <param name="rate" value="$(arg rate)"/>
      <param name="part" value="$(arg part)"/>
      <param name="config" value="$(arg config)"/>
      <param name="record" value="$(arg record)"/>
    </node>

    <node if="$(arg joy)" pkg="joy" type="joy_node" name="joy_node" output="screen">
      <param name="dev" value="$(arg joy_dev)"/>
      <param name="autorepeat_rate" value="50"/>
    </node>
  </group>
</launch>
