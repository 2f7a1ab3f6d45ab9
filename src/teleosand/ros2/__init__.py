"""ROS 2 without rclpy: the controller and the simulated plant as DDS participants.

ROS 2 is DDS on the wire, so these nodes speak it through Eclipse Cyclone DDS (the
``cyclonedds`` package, the ``ros2`` extra) and interoperate with ROS 2 nodes on the same
domain: the ROS 2 topic ``/name`` is the DDS topic ``rt/name``, the type
``pkg/msg/Type`` the DDS type ``pkg::msg::dds_::Type_`` (:mod:`.msgs`), with the QoS profiles
of ``rclcpp`` (:mod:`.dds`). The ports, settings and parameters are the ROS 1 nodes'
(:mod:`teleosand.ros.settings`); names are resolved and remapped as ``rcl`` does
(:mod:`.names`). Every session can be written as a ROS 2 bag (MCAP or sqlite3) and a ROS 1
bag, and replayed through the controller offline (:mod:`.bags`).

Only :mod:`.msgs`, :mod:`.dds` and :mod:`.node` import cyclonedds, and :mod:`.bags` rosbags;
:mod:`.names` and :mod:`.ports` are plain Python.
"""
