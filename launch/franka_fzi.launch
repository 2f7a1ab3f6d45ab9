<?xml version="1.0"?>
<!-- teleosand on a Franka arm under FZI's cartesian_controllers (a cartesian_force_controller,
     or the force side of a cartesian_compliance_controller).

       ROS_PACKAGE_PATH=$PWD/launch roslaunch teleosand_ros franka_fzi.launch \
           fzi_controller:=cartesian_force_controller part_xyz:="['500mm', '0mm', '100mm']"

     Started beside franka_control and the FZI controller:
     - the tool's pose and velocity come from TF (base_frame <- tool_frame, from the arm's
       robot_state_publisher); tool_frame must be the pad centre;
     - the part lies at part_xyz / part_rpy in base_frame (published on /tf_static);
     - the force setpoint goes to <fzi_controller>/target_wrench as a WrenchStamped whose
       force is on force_axis with force_sign: the FZI controller reads the wrench in its
       end_effector_link whatever the frame_id says, so force_axis and force_sign must say
       which way that link's axis presses the pad into the part (check it with the pad off
       the part at a low force); force_frame, the frame_id written, names that link;
     - the velocity command goes to twist_topic as a TwistStamped in base_frame. FZI's ROS 1
       controllers take a target pose (target_frame), not a twist: point twist_topic at the
       cell's Cartesian velocity interface.
     sim:=true starts the simulated plant in the arm's place (TF in base_frame, the twist
     command in base_frame, the force from the scalar setpoint). -->
<launch>
  <arg name="rate" default="100Hz" doc="controller loop rate, with its unit"/>
  <arg name="part" default="table41-unconstrained-depth"/>
  <arg name="config" default=""/>
  <arg name="record" default=""/>
  <arg name="base_frame" default="panda_link0"/>
  <arg name="tool_frame" default="panda_hand_tcp" doc="the pad centre's frame on /tf"/>
  <arg name="part_frame" default="part"/>
  <arg name="part_xyz" default="['0m', '0m', '0m']" doc="part origin in base_frame, with units"/>
  <arg name="part_rpy" default="['0deg', '0deg', '0deg']" doc="part roll, pitch, yaw in base_frame"/>
  <arg name="fzi_controller" default="cartesian_force_controller"/>
  <arg name="force_axis" default="z" doc="x, y or z of the FZI end_effector_link"/>
  <arg name="force_sign" default="1" doc="1 or -1"/>
  <arg name="force_frame" default="panda_hand_tcp" doc="the FZI end_effector_link"/>
  <arg name="twist_topic" default="cartesian_velocity/command"/>
  <arg name="sim" default="false" doc="the simulated plant in the arm's place"/>
  <arg name="use_sim_time" default="false" doc="tick on ROS time from /clock"/>

  <!-- Set, not inherited: a /use_sim_time left true by an earlier launch would stall the loop. -->
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>

  <node pkg="teleosand_ros" type="ros-node" name="teleosand_controller" output="screen"
        required="true">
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
    <param name="force_axis" value="$(arg force_axis)"/>
    <param name="force_sign" type="int" value="$(arg force_sign)"/>
    <param name="force_frame" value="$(arg force_frame)"/>
    <param name="topics/force_setpoint" value="$(arg fzi_controller)/target_wrench"/>
    <param name="twist_type" value="stamped"/>
    <param name="twist_frame" value="base"/>
    <param name="topics/twist_command" value="$(arg twist_topic)"/>
    <param name="topics/force_measured" value=""/>
  </node>

  <node if="$(arg sim)" pkg="teleosand_ros" type="ros-plant" name="teleosand_sim_arm"
        output="screen" required="true">
    <param name="publish_tf" value="true"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="tool_frame" value="$(arg tool_frame)"/>
    <param name="frame_id" value="$(arg part_frame)"/>
    <param name="part_pose/xyz" type="yaml" value="$(arg part_xyz)"/>
    <param name="part_pose/rpy" type="yaml" value="$(arg part_rpy)"/>
    <param name="twist_type" value="stamped"/>
    <param name="twist_frame" value="base"/>
    <param name="topics/twist_command" value="$(arg twist_topic)"/>
    <param name="topics/twist" value="sim/tool_twist"/>
    <param name="topics/pose" value="sim/tool_pose"/>
  </node>
</launch>
