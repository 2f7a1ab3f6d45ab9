"""The simulated plant node: :class:`~teleosand.devices.SimRobot` and
:class:`~teleosand.devices.SimForceUnit` behind topics, for a full loop without hardware.

The simulated devices run on a :class:`~teleosand.devices.SimClock` set from ROS time
(seconds since the node started) at every tick of ``~rate``. Commands arrive on rospy's
threads and are queued with their arrival time; the tick applies them in order, so the
robot's delay counts from when the command reached it, as for a real driver. Each tick
then publishes the measured twist, pose and force, all stamped with the tick's ROS time.
With ``/use_sim_time`` set, the ticks follow ``/clock`` as the controller's do
(:class:`~teleosand.ros.pacing.SimTimePacer`): one per period of ROS time, none while the
clock stands still.

With ``~publish_tf`` it is also a simulated arm as a driver states it: the tool on ``/tf`` as
``~base_frame -> ~tool_frame``, the part lying at ``~part_pose`` in the base frame; with
``~topics/twist`` and ``~topics/pose`` set to "" it publishes TF only. ``~twist_type`` and
``~twist_frame`` make it take its velocity command as an arm driver does (an unstamped
``Twist`` in the base frame for a UR ``twist_controller``), rotated into the part frame.

Like a real driver, the plant does not trust a silent client: a velocity or force command
older than ``~command_timeout`` gives way to zero velocity or zero force. A command it
cannot take (NaN, a negative force) is refused the same way.
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any

from ..devices import SimClock
from ..errors import DeviceError
from ._ros1 import (
    Float32,
    PoseStamped,
    TransformStamped,
    Twist,
    TwistStamped,
    WrenchStamped,
    require_ros,
    rospy,
    tf2_ros,
)
from .master import MasterWatch
from .node import private_params, ros_clock_after, run_node
from .pacing import Pacer, SimTimePacer
from .settings import PlantNodeSettings

__all__ = ["PlantNode", "run_plant_node"]


class PlantNode:
    """The simulated robot and force unit as a ROS node; call :meth:`spin`.

    Parameters
    ----------
    settings : PlantNodeSettings

    Notes
    -----
    ``rospy.init_node`` must have been called.
    """

    def __init__(self, settings: PlantNodeSettings) -> None:
        require_ros()
        s = settings
        self.settings = s
        plant = s.plant
        self.clock = SimClock()
        # On ROS time, 0 until the first /clock message: the simulation starts at the first tick.
        self._t0: float | None = None if self._sim_time() else float(rospy.get_time())
        devices = plant.devices(
            self.clock,
            start=s.start,
            max_speed=s.max_speed,
            max_acceleration=s.max_acceleration,
        )
        self.robot = devices.robot
        self.force_unit = devices.force_unit
        # Appended by rospy's threads, drained by the tick; deque appends are atomic.
        self._velocity_commands: deque[tuple[float, float, float]] = deque()
        self._force_commands: deque[tuple[float, float]] = deque()
        self._last_velocity_command = -1.0
        self._last_force_command = -1.0
        self._velocity_live = False
        self._force_live = False
        t = s.topics
        command_type = TwistStamped if s.twist_type == "stamped" else Twist
        self._subscribers = [
            rospy.Subscriber(t.twist_command, command_type, self._on_twist, queue_size=10),
            rospy.Subscriber(t.force_setpoint_scalar, Float32, self._on_force, queue_size=10),
        ]
        self.twist_publisher = (
            rospy.Publisher(t.twist, TwistStamped, queue_size=10) if t.twist else None
        )
        self.pose_publisher = (
            rospy.Publisher(t.pose, PoseStamped, queue_size=10) if t.pose else None
        )
        self.tf_broadcaster = tf2_ros.TransformBroadcaster() if s.publish_tf else None
        self.force_publisher = rospy.Publisher(t.force_measured, WrenchStamped, queue_size=10)
        self.sim_time = self._sim_time()
        self.pacer: Pacer | SimTimePacer
        if self.sim_time:
            self.pacer = SimTimePacer(
                s.rate, clock_after=ros_clock_after, stopped=rospy.is_shutdown
            )
        else:
            self.pacer = Pacer(s.rate)
        self.master_watch = MasterWatch(s.master_check_period)
        self.refused = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="plant", daemon=True)

    @staticmethod
    def _sim_time() -> bool:
        return bool(rospy.get_param("/use_sim_time", False))

    def _now(self) -> float:
        if self._t0 is None:
            return 0.0
        return float(rospy.get_time()) - self._t0

    def _on_twist(self, msg: Any) -> None:
        v = msg.twist.linear if self.settings.twist_type == "stamped" else msg.linear
        vx, vy = float(v.x), float(v.y)
        if self.settings.twist_frame == "base":
            vx, vy, _ = self.settings.part_pose.to_part((v.x, v.y, v.z))
        self._velocity_commands.append((vx, vy, self._now()))

    def _on_force(self, msg: Any) -> None:
        self._force_commands.append((float(msg.data), self._now()))

    def _apply_commands(self, t: float) -> None:
        while self._velocity_commands:
            vx, vy, at = self._velocity_commands.popleft()
            self._last_velocity_command = at
            self._velocity_live = True
            try:
                self.robot.command_velocity((vx, vy), at)
            except DeviceError as err:
                self.refused += 1
                rospy.logwarn_throttle(1.0, "velocity command refused: %s", err)
                self.robot.command_velocity((0.0, 0.0), at)
        while self._force_commands:
            f, at = self._force_commands.popleft()
            self._last_force_command = at
            self._force_live = True
            try:
                self.force_unit.command(f, at)
            except DeviceError as err:
                self.refused += 1
                rospy.logwarn_throttle(1.0, "force command refused: %s", err)
                self.force_unit.command(0.0, at)
        timeout = self.settings.command_timeout
        if self._velocity_live and t - self._last_velocity_command > timeout:
            self._velocity_live = False
            rospy.logwarn("no velocity command for %g s: stopping the robot", timeout)
            self.robot.command_velocity((0.0, 0.0), t)
        if self._force_live and t - self._last_force_command > timeout:
            self._force_live = False
            rospy.logwarn("no force command for %g s: lifting the pad", timeout)
            self.force_unit.command(0.0, t)

    def tick(self, now: float | None = None) -> None:
        """Advance the simulation to now (ROS time, s; None: read it), apply the commands,
        publish the measurements."""
        stamp = rospy.Time.now() if now is None else rospy.Time.from_sec(now)
        if self._t0 is None:
            self._t0 = float(stamp.to_sec())
        t = float(stamp.to_sec()) - self._t0
        self.clock.set(t)
        self._apply_commands(t)
        state = self.robot.state()
        s = self.settings
        twist = TwistStamped()
        twist.header.stamp = stamp
        twist.header.frame_id = s.frame_id
        twist.twist.linear.x, twist.twist.linear.y = state.velocity
        pose = PoseStamped()
        pose.header.stamp = stamp
        pose.header.frame_id = s.frame_id
        pose.pose.position.x, pose.pose.position.y = state.position
        pose.pose.orientation.w = 1.0
        force = WrenchStamped()
        force.header.stamp = stamp
        force.header.frame_id = s.tool_frame
        force.wrench.force.z = self.force_unit.measured().force
        if self.twist_publisher is not None:
            self.twist_publisher.publish(twist)
        if self.pose_publisher is not None:
            self.pose_publisher.publish(pose)
        self.force_publisher.publish(force)
        if self.tf_broadcaster is not None:
            self.tf_broadcaster.sendTransform(self._tool_transform(stamp, state.position))

    def _tool_transform(self, stamp: Any, position: tuple[float, float]) -> Any:
        """``base_frame -> tool_frame``: the tool at ``position`` (m, part frame), oriented
        as the part."""
        s = self.settings
        msg = TransformStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = s.base_frame
        msg.child_frame_id = s.tool_frame
        t, r = msg.transform.translation, msg.transform.rotation
        t.x, t.y, t.z = s.part_pose.point_to_base((position[0], position[1], 0.0))
        r.x, r.y, r.z, r.w = s.part_pose.quaternion
        return msg

    def _run(self) -> None:
        while not self._stop.is_set() and not rospy.is_shutdown():
            tick = self.pacer.wait()
            if tick is None:
                return
            self.tick(tick if self.sim_time else None)

    def _shutdown(self) -> None:
        self._stop.set()
        self.master_watch.stop()

    def spin(self) -> None:
        """Run until shutdown: the simulation on its thread, rospy on this one."""
        rospy.on_shutdown(self._shutdown)
        self.master_watch.start()
        self._thread.start()
        p = self.settings.plant
        rospy.loginfo("teleosand plant at %g Hz: %s", self.settings.rate, p.name or "custom")
        rospy.spin()
        self._thread.join(timeout=1.0)


def run_plant_node(name: str, ros_args: Sequence[str], defaults: Mapping[str, Any]) -> int:
    """Start the plant node and spin until shutdown; 0 on a clean exit (see
    :func:`teleosand.ros.node.run_controller_node` for the arguments)."""
    return run_node(
        name, ros_args, lambda: PlantNode(PlantNodeSettings.from_params(private_params(defaults)))
    )
