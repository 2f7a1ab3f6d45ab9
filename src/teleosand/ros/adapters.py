"""ROS devices behind the project's hardware interfaces, so the loop cannot tell them apart.

Each subscriber keeps only the newest message with its arrival time; rospy delivers it on its
own thread, and the loop reads it on the next tick. Nothing here waits for a message: a
topic that falls silent leaves the last message to age, and the controller's watchdog puts
the force in the safe state once it is older than ``max_input_age``. A message that cannot be
read (too few axes, a wrong frame) raises :class:`~teleosand.ros.joy.MalformedMessageError`
from ``read``/``state``; :class:`~teleosand.teleop.TeleopLoop` counts it and keeps the last
good reading, which then ages the same way.

Publishers use a queue, so that a slow or stalled subscriber delays its own connection's
thread rather than the control loop.
"""

from __future__ import annotations

import math
from typing import Any

from ..devices import ForceSample, ForceUnit, Gamepad, GamepadState, Robot, RobotState
from ..errors import NoMessageYetError
from ._ros1 import (
    Float32,
    Float64,
    Joy,
    PoseStamped,
    TwistStamped,
    WrenchStamped,
    require_ros,
    rospy,
    stamp_seconds,
)
from .joy import JoyMapping, JoyReader, MalformedMessageError

__all__ = ["Latest", "OrbitalSpeedInput", "RosForceUnit", "RosJoyGamepad", "RosRobot"]

_QUEUE = 10  # messages per outgoing connection; the setpoint is small and sent at the tick


class Latest:
    """The newest message of one topic and when it arrived (ROS time, s).

    Parameters
    ----------
    topic : str
    msg_type : type
        The rospy message class.
    """

    def __init__(self, topic: str, msg_type: Any) -> None:
        require_ros()
        # One tuple, replaced whole: under the GIL the loop reads a consistent pair.
        self.value: tuple[Any, float] | None = None
        self.count = 0
        self.subscriber = rospy.Subscriber(topic, msg_type, self._on_message, queue_size=1)
        self.topic = self.subscriber.resolved_name

    def _on_message(self, msg: Any) -> None:
        self.value = (msg, rospy.get_time())
        self.count += 1

    def get(self) -> tuple[Any, float]:
        """``(message, arrival time)``; raises :class:`NoMessageYetError` before the first."""
        got = self.value
        if got is None:
            raise NoMessageYetError(f"no message on {self.topic} yet")
        return got

    def close(self) -> None:
        """Stop listening."""
        self.subscriber.unregister()


def _check_frame(msg: Any, frame: str, topic: str) -> None:
    got = msg.header.frame_id
    if got and frame and got != frame:
        # No TF here: a vector in another frame would be read as if it were in this one.
        raise MalformedMessageError(f"{topic}: frame_id {got!r}, expected {frame!r}")


class RosJoyGamepad(Gamepad):
    """A :class:`~teleosand.devices.Gamepad` reading ``sensor_msgs/Joy``.

    Parameters
    ----------
    topic : str
    mapping : JoyMapping

    Attributes
    ----------
    used_stamp : float or None
        Stamp of the message the last successful :meth:`read` returned, s.
    """

    def __init__(self, topic: str, mapping: JoyMapping) -> None:
        self._latest = Latest(topic, Joy)
        self._reader = JoyReader(mapping)
        self.used_stamp: float | None = None

    def read(self) -> GamepadState:
        self._require_open()
        msg, received = self._latest.get()
        stick, trigger, pressed = self._reader.read(msg.axes, msg.buttons)
        stamp = stamp_seconds(msg.header, received)
        self.used_stamp = stamp
        return GamepadState(stick, trigger, pressed, stamp)


class RosRobot(Robot):
    """A :class:`~teleosand.devices.Robot`: measured twist (and pose) in, twist command out.

    Parameters
    ----------
    twist_topic : str
        ``geometry_msgs/TwistStamped``, the tool's velocity in the part frame (linear x, y).
    pose_topic : str
        ``geometry_msgs/PoseStamped``, the tool's position in the part frame; "" for none, in
        which case the position reads as the part's origin.
    command_topic : str
        Where the commanded ``TwistStamped`` goes.
    frame_id : str
        The part frame.

    Attributes
    ----------
    used_stamps : tuple of float or None
        Stamps of the twist and pose messages of the last successful :meth:`state`, s
        (the pose's is None without a pose topic).
    """

    def __init__(
        self, twist_topic: str, pose_topic: str, command_topic: str, frame_id: str
    ) -> None:
        self._twist = Latest(twist_topic, TwistStamped)
        self._pose = Latest(pose_topic, PoseStamped) if pose_topic else None
        self._pub = rospy.Publisher(command_topic, TwistStamped, queue_size=_QUEUE)
        self.frame_id = frame_id
        self.used_stamps: tuple[float, float | None] | None = None

    def state(self) -> RobotState:
        self._require_open()
        msg, received = self._twist.get()
        _check_frame(msg, self.frame_id, self._twist.topic)
        v = msg.twist.linear
        stamp = stamp_seconds(msg.header, received)
        position = (0.0, 0.0)
        pose_stamp = None
        if self._pose is not None:
            pose, pose_received = self._pose.get()
            _check_frame(pose, self.frame_id, self._pose.topic)
            p = pose.pose.position
            position = (float(p.x), float(p.y))
            pose_stamp = stamp_seconds(pose.header, pose_received)
            stamp = min(stamp, pose_stamp)  # the state is as old as its oldest part
        twist_stamp = stamp_seconds(msg.header, received)
        self.used_stamps = (twist_stamp, pose_stamp)
        # Each judged on its own: the older one must not hide one stamped in the future.
        parts = () if pose_stamp is None else (("twist", twist_stamp), ("pose", pose_stamp))
        return RobotState(position, (float(v.x), float(v.y)), stamp, parts)

    def command_velocity(self, velocity: tuple[float, float], t: float) -> None:
        self._require_open()
        msg = TwistStamped()
        msg.header.stamp = rospy.Time.from_sec(t)
        msg.header.frame_id = self.frame_id
        msg.twist.linear.x = float(velocity[0])
        msg.twist.linear.y = float(velocity[1])
        self._pub.publish(msg)


class RosForceUnit(ForceUnit):
    """A :class:`~teleosand.devices.ForceUnit` that publishes its setpoint.

    Parameters
    ----------
    wrench_topic : str
        ``geometry_msgs/WrenchStamped``: the setpoint as ``wrench.force.z`` (N, >= 0, the
        force the pad presses along the tool's z axis; 0 lifts the pad), torque zero.
    scalar_topic : str
        ``std_msgs/Float32``: the same setpoint, N.
    measured_topic : str
        ``geometry_msgs/WrenchStamped`` of the unit's measured force (``force.z``); "" for
        none. Without a measurement :meth:`measured` gives NaN.
    tool_frame : str
        ``frame_id`` of the wrench.
    """

    def __init__(
        self, wrench_topic: str, scalar_topic: str, measured_topic: str, tool_frame: str
    ) -> None:
        require_ros()
        self._wrench = rospy.Publisher(wrench_topic, WrenchStamped, queue_size=_QUEUE)
        self._scalar = rospy.Publisher(scalar_topic, Float32, queue_size=_QUEUE)
        self._measured = Latest(measured_topic, WrenchStamped) if measured_topic else None
        self.tool_frame = tool_frame

    def command(self, force: float, t: float) -> None:
        f = self._checked_command(force)
        msg = WrenchStamped()
        msg.header.stamp = rospy.Time.from_sec(t)
        msg.header.frame_id = self.tool_frame
        msg.wrench.force.z = f
        self._wrench.publish(msg)
        self._scalar.publish(Float32(f))

    def measured(self) -> ForceSample:
        self._require_open()
        got = None if self._measured is None else self._measured.value
        if got is None:
            return ForceSample(math.nan, math.nan)
        msg, received = got
        return ForceSample(float(msg.wrench.force.z), stamp_seconds(msg.header, received))


class OrbitalSpeedInput:
    """The measured orbital speed from ``std_msgs/Float64`` (rad/s), stamped on arrival.

    Parameters
    ----------
    topic : str
    """

    def __init__(self, topic: str) -> None:
        self._latest = Latest(topic, Float64)

    def __call__(self) -> tuple[float, float] | None:
        """``(orbital speed in rad/s, arrival time in s)``, or None before the first message."""
        got = self._latest.value
        if got is None:
            return None
        msg, received = got
        return float(msg.data), received
