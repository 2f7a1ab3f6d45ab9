"""The controller's ports without a transport: inputs held as messages, outputs as values.

The DDS node (:mod:`.node`) and the offline replay of a bag (:mod:`.bags`) run the same
:class:`ControllerCore`: each tick, the messages that arrived since the last are put into
the input holders (:class:`Latest`), the loop ticks at the given time, and the outputs go
to one ``sink(port, t, value)``. The devices here read any object with the message's
fields (a Cyclone DDS sample, a message rosbags read from a bag), so that a replay needs
neither DDS nor ROS.

Time is integer nanoseconds since the epoch at this edge, as in a ROS 2 stamp and a bag's
log time, and seconds (``ns * 1e-9``) inside the loop, computed the same way live and in a
replay so that both give the same floats.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from ..control import PROFILES, ControllerConfig, ForceCommand, StickMapping
from ..devices import ForceSample, ForceUnit, Gamepad, GamepadState, Robot, RobotState
from ..errors import InvalidParameterError, NoMessageYetError
from ..parts import Part
from ..ros.joy import JoyReader, MalformedMessageError
from ..ros.node import RosTeleopController
from ..ros.settings import ControllerNodeSettings
from ..ros.status import due_on_schedule, status_payload
from ..teleop.loop import TeleopLoop
from ..teleop.operators import GamepadOperator, StickMotion
from ..teleop.run import part_curvature

__all__ = [
    "INPUTS",
    "OUTPUTS",
    "ControllerCore",
    "Latest",
    "MessageForceUnit",
    "MessageGamepad",
    "MessageRobot",
    "Sink",
    "seconds",
    "split_ns",
    "stamp_seconds",
]

#: The controller's input ports (fields of :class:`~teleosand.ros.settings.ControllerTopics`).
INPUTS = ("joy", "twist", "pose", "orbital_speed", "force_measured")
#: Its output ports.
OUTPUTS = ("force_setpoint", "force_setpoint_scalar", "twist_command", "status")

Sink = Callable[[str, int, Any], None]


def seconds(ns: int) -> float:
    """Nanoseconds (int) as seconds, the one conversion of tick times."""
    return ns * 1e-9


def split_ns(ns: int) -> tuple[int, int]:
    """``(sec, nanosec)`` of a ``builtin_interfaces/Time`` for ``ns`` nanoseconds.

    Examples
    --------
    >>> split_ns(1_700_000_000_250_000_001)
    (1700000000, 250000001)
    """
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return sec, nanosec


def stamp_seconds(header: Any, received: float) -> float:
    """A header's stamp in s, or ``received`` (s) if the publisher left it zero (unstamped)."""
    stamp = header.stamp
    if stamp.sec == 0 and stamp.nanosec == 0:
        return received
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


class Latest:
    """The newest message of one port and when the loop took it (s).

    Parameters
    ----------
    topic : str
        The resolved topic, for messages.
    """

    def __init__(self, topic: str) -> None:
        self.topic = topic
        self.value: tuple[Any, float] | None = None
        self.count = 0

    def put(self, msg: Any, received: float) -> None:
        self.value = (msg, received)
        self.count += 1

    def get(self) -> tuple[Any, float]:
        """``(message, arrival time)``; raises :class:`NoMessageYetError` before the first."""
        got = self.value
        if got is None:
            raise NoMessageYetError(f"no message on {self.topic} yet")
        return got


def _check_frame(msg: Any, frame: str, topic: str) -> None:
    got = msg.header.frame_id
    if got and frame and got != frame:
        raise MalformedMessageError(f"{topic}: frame_id {got!r}, expected {frame!r}")


class MessageGamepad(Gamepad):
    """A :class:`~teleosand.devices.Gamepad` reading ``sensor_msgs/Joy`` messages."""

    def __init__(self, latest: Latest, reader: JoyReader) -> None:
        self._latest = latest
        self._reader = reader
        self.used_stamp: float | None = None

    def read(self) -> GamepadState:
        self._require_open()
        msg, received = self._latest.get()
        stick, trigger, pressed = self._reader.read(list(msg.axes), list(msg.buttons))
        stamp = stamp_seconds(msg.header, received)
        self.used_stamp = stamp
        return GamepadState(stick, trigger, pressed, stamp)


class MessageRobot(Robot):
    """A :class:`~teleosand.devices.Robot`: measured twist (and pose) in, commands to a sink."""

    def __init__(
        self, twist: Latest, pose: Latest | None, frame_id: str, sink: Callable[[float, Any], None]
    ) -> None:
        self._twist = twist
        self._pose = pose
        self._sink = sink
        self.frame_id = frame_id

    def state(self) -> RobotState:
        self._require_open()
        msg, received = self._twist.get()
        _check_frame(msg, self.frame_id, self._twist.topic)
        v = msg.twist.linear
        twist_stamp = stamp_seconds(msg.header, received)
        stamp, position, pose_stamp = twist_stamp, (0.0, 0.0), None
        if self._pose is not None:
            pose, pose_received = self._pose.get()
            _check_frame(pose, self.frame_id, self._pose.topic)
            p = pose.pose.position
            position = (float(p.x), float(p.y))
            pose_stamp = stamp_seconds(pose.header, pose_received)
            stamp = min(stamp, pose_stamp)  # the state is as old as its oldest part
        parts = () if pose_stamp is None else (("twist", twist_stamp), ("pose", pose_stamp))
        return RobotState(position, (float(v.x), float(v.y)), stamp, parts)

    def command_velocity(self, velocity: tuple[float, float], t: float) -> None:
        self._require_open()
        self._sink(t, (float(velocity[0]), float(velocity[1])))


class MessageForceUnit(ForceUnit):
    """A :class:`~teleosand.devices.ForceUnit` whose setpoint goes to a sink."""

    def __init__(self, sink: Callable[[float, float], None], measured: Latest | None) -> None:
        self._sink = sink
        self._measured = measured

    def command(self, force: float, t: float) -> None:
        self._sink(t, self._checked_command(force))

    def measured(self) -> ForceSample:
        self._require_open()
        got = None if self._measured is None else self._measured.value
        if got is None:
            return ForceSample(math.nan, math.nan)
        msg, received = got
        return ForceSample(float(msg.wrench.force.z), stamp_seconds(msg.header, received))


class ControllerCore:
    """The controller node's loop on message ports, without a transport.

    Parameters
    ----------
    settings : ControllerNodeSettings
        The ROS nodes' settings (rate, part, mode, operator, frames, Joy mapping, ...).
    config : ControllerConfig
    part : Part
    topics : dict of str
        The resolved topic of each port in use (a port left out is not used).
    sink : callable
        ``sink(port, t_ns, value)`` for every output: ``force_setpoint`` (N),
        ``twist_command`` ((vx, vy), m/s), ``status`` (the status dict).
    """

    def __init__(
        self,
        settings: ControllerNodeSettings,
        config: ControllerConfig,
        part: Part,
        topics: dict[str, str],
        sink: Sink,
    ) -> None:
        s = settings
        self.settings = s
        self.config = config
        self.sink = sink
        self.inputs = {port: Latest(topics[port]) for port in INPUTS if topics.get(port)}
        for port in ("joy", "twist"):
            if port not in self.inputs:
                raise InvalidParameterError(f"topics.{port}", "", "a topic name")
        self._t_ns = 0
        self.gamepad = MessageGamepad(self.inputs["joy"], JoyReader(s.joy))
        self.robot = MessageRobot(
            self.inputs["twist"],
            self.inputs.get("pose"),
            s.frame_id,
            lambda _t, v: self.sink("twist_command", self._t_ns, v),
        )
        self.force_unit = MessageForceUnit(
            lambda _t, f: self.sink("force_setpoint", self._t_ns, f),
            self.inputs.get("force_measured"),
        )
        orbital = self.inputs.get("orbital_speed")
        self.controller = RosTeleopController(
            config, None if orbital is None else self._orbital_speed
        )
        travel = s.travel
        if travel is None:  # as the ROS 1 node and `teleosand teleop`
            travel = 0.5 * part.length - config.pad_reach - 10e-3
        if not travel > 0.0:
            raise InvalidParameterError(
                "operator.travel", travel, "> 0 m (the part is too short for the pad)"
            )
        mapping = StickMapping(PROFILES[s.profile], (-travel, travel), 0.0)
        self.operator = GamepadOperator(self.gamepad, s.mode)
        self._stick_motion = StickMotion(mapping, s.axis)
        self.loop = TeleopLoop(
            self.controller,
            self.robot,
            self.force_unit,
            self.operator,
            self._stick_motion,
            part_curvature(part),
            velocity_feed=s.velocity_feed,
            log_limit=1,
        )
        self._last_key: tuple[Any, ...] | None = None
        self._next_status: float | None = None
        self._faults_reported = 0
        self.ticks = 0
        self.skipped = 0

    def _orbital_speed(self) -> tuple[float, float] | None:
        got = self.inputs["orbital_speed"].value
        if got is None:
            return None
        msg, received = got
        return float(msg.data), received

    def put(self, port: str, msg: Any, t_ns: int) -> None:
        """A message of ``port`` that the tick at ``t_ns`` takes."""
        self.inputs[port].put(msg, seconds(t_ns))

    def tick(self, t_ns: int) -> ForceCommand:
        """One tick at ``t_ns`` (ns since the epoch); the outputs go to the sink."""
        self._t_ns = t_ns
        t = seconds(t_ns)
        cmd = self.loop.tick(t)
        self.ticks += 1
        self._status(cmd, t)
        return cmd

    def _status(self, cmd: ForceCommand, t: float) -> None:
        mode = self.operator.mode if self.gamepad.used_stamp is not None else None
        flag = cmd.stationary > self.config.stationary_threshold
        key = (cmd.reason, cmd.case, flag, mode)
        due, self._next_status = due_on_schedule(
            self._next_status, t, 1.0 / self.settings.status_rate
        )
        if key == self._last_key and not due:
            return
        self._last_key = key
        payload = status_payload(
            cmd,
            threshold=self.config.stationary_threshold,
            mode=mode,
            faults=self.loop.faults,
            recent_faults=self.loop.faults - self._faults_reported,
            last_error=self.loop.last_error,
            ticks=self.ticks,
            skipped=self.skipped,
        )
        self._faults_reported = self.loop.faults
        self.sink("status", self._t_ns, payload)

    def close(self) -> None:
        """Zero force and zero velocity (to the sink)."""
        self.loop.close()
