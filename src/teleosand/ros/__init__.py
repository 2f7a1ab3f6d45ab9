"""ROS 1 adapters: the teleoperation loop as a rospy node, and a simulated plant node.

The node is :class:`~teleosand.teleop.TeleopLoop` with ROS devices behind the project's
hardware interfaces (:mod:`.adapters`): a :class:`~teleosand.devices.Gamepad` reading
``sensor_msgs/Joy``, a :class:`~teleosand.devices.Robot` reading the measured
``geometry_msgs/TwistStamped`` and publishing the commanded one, a
:class:`~teleosand.devices.ForceUnit` publishing the setpoint as
``geometry_msgs/WrenchStamped`` and ``std_msgs/Float32``. The plant node (:mod:`.plant`)
puts :class:`~teleosand.devices.SimRobot` and :class:`~teleosand.devices.SimForceUnit`
behind topics, for a full loop without hardware. For arm drivers, the node can read the tool
from TF and send a driver's twist and wrench (:class:`~.adapters.TfToolState`,
:class:`~.adapters.TwistCommand`; the part's pose in the base frame is
:class:`~.frames.PartPose`).

Only :mod:`.adapters`, :mod:`.master`, :mod:`.node` and :mod:`.plant` import rospy, and they
import it guarded: without ROS 1 they can be imported (for documentation and doctests) but
not used. :mod:`.settings`, :mod:`.frames`, :mod:`.joy`, :mod:`.status` and :mod:`.pacing` are plain
Python.
"""

from .joy import JoyMapping, JoyReader, MalformedMessageError
from .pacing import Pacer
from .settings import (
    ControllerNodeSettings,
    ControllerTopics,
    PlantNodeSettings,
    PlantTopics,
    controller_config_from_params,
    load_part,
)
from .status import status_payload

__all__ = [
    "ControllerNodeSettings",
    "ControllerTopics",
    "JoyMapping",
    "JoyReader",
    "MalformedMessageError",
    "Pacer",
    "PlantNodeSettings",
    "PlantTopics",
    "controller_config_from_params",
    "load_part",
    "status_payload",
]
