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
from ..errors import DeviceError, InvalidParameterError, NoMessageYetError
from ._ros1 import (
    Float32,
    Float64,
    Joy,
    PoseStamped,
    Twist,
    TwistStamped,
    WrenchStamped,
    require_ros,
    rospy,
    stamp_seconds,
    tf2_ros,
)
from .frames import PartPose, Quaternion, Vector, rotate, unit_quaternion
from .joy import JoyMapping, JoyReader, MalformedMessageError

__all__ = [
    "Latest",
    "OrbitalSpeedInput",
    "RosForceUnit",
    "RosJoyGamepad",
    "RosRobot",
    "TfToolState",
    "TwistCommand",
]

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
        # Topics are not transformed (TF is ~tool_pose_source: tf): a vector in another frame
        # would be read as if it were in this one.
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


def _lookup(buffer: Any, target: str, source: str, at: Any) -> Any:
    """``buffer.lookup_transform``, a failure as :class:`DeviceError` naming the frames."""
    try:
        return buffer.lookup_transform(target, source, at)
    except tf2_ros.TransformException as err:
        raise DeviceError(f"TF {target} <- {source}: {err}") from None


class TfToolState:
    """The tool's position and velocity in the part frame, read from TF.

    Parameters
    ----------
    buffer : tf2_ros.Buffer
        Filled by a ``tf2_ros.TransformListener`` from ``/tf`` and ``/tf_static``.
    part_frame, tool_frame : str
        The lookup is ``part_frame <- tool_frame``: the tool frame's origin (the pad centre)
        in the part frame.
    window : float
        Time between the two lookups the velocity comes from, s.

    Notes
    -----
    The velocity is the difference of two lookups in the buffer: the newest transform (its
    stamp ``t1``) and the one at ``t1 - window``, which tf2 interpolates between the samples
    it holds, divided by ``window``. A finite difference of the newest transforms of
    successive ticks would depend on how the tick and the driver's TF fall against each
    other: with a robot_state_publisher at 50 Hz under a 100 Hz loop every other tick sees
    the sample it saw before (no motion) and the next one twice the motion. Two lookups a
    fixed window apart on the TF's own stamps measure over the same span at every tick,
    whatever the two rates: the mean velocity over the window, ``window / 2`` old. Since the
    difference is taken in the part frame, it is the velocity in that frame, rotation
    included, for a part at rest in the base frame.

    The state is stamped ``t1``: a TF that stops leaves it to age, and the controller's
    watchdog takes the force to its safe state; the same newest sample read again gives the
    same state with the same stamp, never a division by a zero interval. A lookup that fails
    (a frame unknown, no path between them, a buffer that does not yet reach ``window``
    back), a tool that TF holds static (stamp zero) or a non-finite position raise
    :class:`~teleosand.errors.DeviceError`: the loop counts the fault and keeps its last good
    state, which ages the same way. Until the first good read, the same failures raise its
    :class:`~teleosand.errors.NoMessageYetError`: no input yet, not a fault.
    """

    def __init__(self, buffer: Any, part_frame: str, tool_frame: str, window: float) -> None:
        require_ros()
        if not window > 0.0:
            raise InvalidParameterError("~tf_window", window, "> 0 s")
        self.buffer = buffer
        self.part_frame = part_frame
        self.tool_frame = tool_frame
        self.window = float(window)
        self._span = rospy.Duration.from_sec(self.window)
        self._read_once = False

    def read(self) -> tuple[tuple[float, float], tuple[float, float], float]:
        """``(position m, velocity m/s, stamp s)`` of the tool, in the part frame."""
        try:
            state = self._read()
        except DeviceError as err:
            if not self._read_once:  # TF not heard from yet (or not a window of it): no fault
                raise NoMessageYetError(str(err)) from None
            raise
        self._read_once = True
        return state

    def _read(self) -> tuple[tuple[float, float], tuple[float, float], float]:
        newest = _lookup(self.buffer, self.part_frame, self.tool_frame, rospy.Time(0))
        t1 = newest.header.stamp
        if t1.is_zero():
            raise DeviceError(
                f"TF {self.part_frame} <- {self.tool_frame} is static (stamp 0): no motion to "
                "measure; the tool must come from the arm's /tf"
            )
        before = _lookup(self.buffer, self.part_frame, self.tool_frame, t1 - self._span)
        dt = (t1 - before.header.stamp).to_sec()
        if not dt > 0.0:  # tf2 stamps the interpolated one at the time asked; keep it honest
            raise DeviceError(f"TF {self.tool_frame}: lookups {dt:g} s apart, expected > 0")
        p1, p0 = newest.transform.translation, before.transform.translation
        position = (float(p1.x), float(p1.y))
        velocity = ((p1.x - p0.x) / dt, (p1.y - p0.y) / dt)
        if not all(math.isfinite(c) for c in (*position, *velocity)):
            raise DeviceError(f"TF {self.tool_frame}: not finite ({position}, {velocity})")
        return position, velocity, float(t1.to_sec())


class TwistCommand:
    """Publishes the commanded tool velocity, stamped or not, in the part or the base frame.

    Parameters
    ----------
    topic : str
    stamped : bool
        ``geometry_msgs/TwistStamped`` if true, else ``geometry_msgs/Twist`` (a UR
        ``twist_controller``'s ``command``).
    part_frame : str
    base_frame : str or None
        None: the command is in the part frame, as the controller works. A frame: the command
        is rotated into it by the part's orientation there (``part_pose``, or else TF's
        ``base_frame <- part_frame`` looked up at every command).
    part_pose : PartPose, optional
    buffer : tf2_ros.Buffer, optional
        Needed for a base frame without ``part_pose``.

    Notes
    -----
    The command is a linear velocity in the part's plane (z = 0 there), angular zero. Where
    the part's orientation cannot be had (TF does not know it yet), the command goes out as
    zero, which is zero in every frame, and :meth:`publish` raises
    :class:`~teleosand.errors.DeviceError`, which the loop counts as a fault.
    """

    def __init__(
        self,
        topic: str,
        *,
        stamped: bool,
        part_frame: str,
        base_frame: str | None = None,
        part_pose: PartPose | None = None,
        buffer: Any = None,
    ) -> None:
        require_ros()
        if base_frame is not None and part_pose is None and buffer is None:
            raise InvalidParameterError(
                "~twist_frame", "base", "with ~part_pose, or with TF to look the part up in"
            )
        self.stamped = stamped
        self.part_frame = part_frame
        self.base_frame = base_frame
        self.part_pose = part_pose
        self.buffer = buffer
        self.frame_id = part_frame if base_frame is None else base_frame
        msg_type = TwistStamped if stamped else Twist
        self.publisher = rospy.Publisher(topic, msg_type, queue_size=_QUEUE)

    def _rotation(self) -> Quaternion:
        if self.part_pose is not None:
            return self.part_pose.quaternion
        assert self.base_frame is not None
        tf = _lookup(self.buffer, self.base_frame, self.part_frame, rospy.Time(0))
        r = tf.transform.rotation
        try:
            return unit_quaternion((r.x, r.y, r.z, r.w), f"TF {self.base_frame} <- part")
        except InvalidParameterError as err:
            raise DeviceError(str(err)) from None

    def publish(self, velocity: tuple[float, float], t: float) -> None:
        """Send ``velocity`` (m/s, part frame) stamped ``t`` (s)."""
        v: Vector = (float(velocity[0]), float(velocity[1]), 0.0)
        if self.base_frame is not None:
            try:
                v = rotate(self._rotation(), v)
            except DeviceError:
                self._send((0.0, 0.0, 0.0), t)
                raise
        self._send(v, t)

    def _send(self, v: Vector, t: float) -> None:
        twist = Twist()
        twist.linear.x, twist.linear.y, twist.linear.z = v
        if self.stamped:
            msg = TwistStamped()
            msg.header.stamp = rospy.Time.from_sec(t)
            msg.header.frame_id = self.frame_id
            msg.twist = twist
            self.publisher.publish(msg)
        else:
            self.publisher.publish(twist)


class RosRobot(Robot):
    """A :class:`~teleosand.devices.Robot`: measured twist and pose in, twist command out.

    Parameters
    ----------
    twist_topic : str
        ``geometry_msgs/TwistStamped``, the tool's velocity in the part frame (linear x, y).
    pose_topic : str
        ``geometry_msgs/PoseStamped``, the tool's position in the part frame; "" for none, in
        which case the position reads as the part's origin.
    command : TwistCommand
        Where the commanded velocity goes, and as what.
    frame_id : str
        The part frame.
    tool_state : TfToolState, optional
        The tool's pose and twist from TF instead: the two topics are then not subscribed.

    Attributes
    ----------
    used_stamps : tuple of float or None
        Stamps of the twist and pose messages of the last successful :meth:`state`, s
        (the pose's is None without a pose topic; from TF, both the TF's).
    """

    def __init__(
        self,
        twist_topic: str,
        pose_topic: str,
        command: TwistCommand,
        frame_id: str,
        tool_state: TfToolState | None = None,
    ) -> None:
        self._tf = tool_state
        if tool_state is None:
            self._twist = Latest(twist_topic, TwistStamped)
            self._pose = Latest(pose_topic, PoseStamped) if pose_topic else None
        self.command = command
        self.frame_id = frame_id
        self.used_stamps: tuple[float, float | None] | None = None

    def state(self) -> RobotState:
        self._require_open()
        if self._tf is not None:
            position, velocity, tf_stamp = self._tf.read()
            self.used_stamps = (tf_stamp, tf_stamp)
            return RobotState(position, velocity, tf_stamp)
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
        self.command.publish(velocity, t)


class RosForceUnit(ForceUnit):
    """A :class:`~teleosand.devices.ForceUnit` that publishes its setpoint.

    Parameters
    ----------
    wrench_topic : str
        ``geometry_msgs/WrenchStamped``: the setpoint (N, >= 0, the force the pad presses;
        0 lifts the pad) times ``sign`` on the force component ``axis``, the other
        components and the torque zero.
    scalar_topic : str
        ``std_msgs/Float32``: the same setpoint, N, unsigned.
    measured_topic : str
        ``geometry_msgs/WrenchStamped`` of the unit's measured force (``force.z``); "" for
        none. Without a measurement :meth:`measured` gives NaN.
    tool_frame : str
        ``frame_id`` of the wrench.
    axis : {"x", "y", "z"}
        The component of ``wrench.force`` that carries the setpoint (z: a force unit
        pressing along the tool's z axis).
    sign : int
        +1 or -1: e.g. -1 for a controller whose positive axis points out of the part (an
        FZI ``cartesian_force_controller``'s ``target_wrench`` in a flange frame whose z
        points away from the surface it presses on).
    """

    def __init__(
        self,
        wrench_topic: str,
        scalar_topic: str,
        measured_topic: str,
        tool_frame: str,
        axis: str = "z",
        sign: int = 1,
    ) -> None:
        require_ros()
        if axis not in ("x", "y", "z"):
            raise InvalidParameterError("~force_axis", axis, "one of 'x', 'y', 'z'")
        if sign not in (1, -1):
            raise InvalidParameterError("~force_sign", sign, "+1 or -1")
        self._wrench = rospy.Publisher(wrench_topic, WrenchStamped, queue_size=_QUEUE)
        self._scalar = rospy.Publisher(scalar_topic, Float32, queue_size=_QUEUE)
        self._measured = Latest(measured_topic, WrenchStamped) if measured_topic else None
        self.tool_frame = tool_frame
        self.axis = axis
        self.sign = sign

    def command(self, force: float, t: float) -> None:
        f = self._checked_command(force)
        msg = WrenchStamped()
        msg.header.stamp = rospy.Time.from_sec(t)
        msg.header.frame_id = self.tool_frame
        # + 0.0: a zero setpoint with sign -1 goes out as 0.0, not -0.0
        setattr(msg.wrench.force, self.axis, self.sign * f + 0.0)
        self._wrench.publish(msg)
        self._scalar.publish(Float32(f))

    def measured_wrench(
        self,
    ) -> tuple[tuple[float, float, float], tuple[float, float, float], float] | None:
        """``(force N, torque N m, stamp s)`` of the last measured wrench, in its own frame;
        None before the first (or without a measured topic)."""
        got = None if self._measured is None else self._measured.value
        if got is None:
            return None
        msg, received = got
        f, m = msg.wrench.force, msg.wrench.torque
        return (
            (float(f.x), float(f.y), float(f.z)),
            (float(m.x), float(m.y), float(m.z)),
            stamp_seconds(msg.header, received),
        )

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
