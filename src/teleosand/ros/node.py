"""The controller node: :class:`~teleosand.teleop.TeleopLoop` on ROS devices.

The loop runs on its own thread at ``~rate``, paced by :class:`~teleosand.ros.pacing.Pacer`
on the wall clock, or, with ``/use_sim_time`` set, by
:class:`~teleosand.ros.pacing.SimTimePacer` on ROS time from ``/clock`` (no tick before the
clock's first message or while it stands still, one per period of ROS time, a fresh start
when it jumps back); the main thread spins rospy. Each tick takes the ROS time once and runs
the shared loop: operator (Joy), robot state (twist, pose), the part's curvature under the
tool, the controller, the force setpoint (wrench and scalar) and the twist command. Inputs
are stamped on ROS time too, so the watchdog's ages are on the clock of the ticks.

A status message (:mod:`teleosand.ros.status`: JSON on ``~status``, numbers on
``~status_values``) goes out at every change of reason, contact case, stationary flag or
mode, and ``~status_rate`` times a second besides, on a fixed schedule of the tick's clock;
a ``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics`` once a second and at every change
of level.

On shutdown (SIGINT, SIGTERM, ``rosnode kill``) the node commands zero force and zero
velocity before rospy closes its topics, under the lock the ticks hold, so that no tick
publishes after the zero.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import IO, Any, Protocol

from ..control import (
    PROFILES,
    CommandReason,
    ControlInputs,
    ControllerConfig,
    ForceCommand,
    StickMapping,
)
from ..control import TeleopController as _Controller
from ..errors import InvalidParameterError, TeleosandError
from ..parts import Part
from ..removal.tilt import pad_load_from_wrench
from ..teleop.loop import TeleopLoop
from ..teleop.operators import GamepadOperator, OperatorInput, StickMotion
from ..teleop.run import part_curvature
from ..teleop.warmup import warm_up
from ._ros1 import (
    DiagnosticArray,
    DiagnosticStatus,
    Float32MultiArray,
    KeyValue,
    MultiArrayDimension,
    String,
    TransformStamped,
    require_ros,
    rospy,
    tf2_ros,
)
from .adapters import (
    OrbitalSpeedInput,
    RosForceUnit,
    RosJoyGamepad,
    RosRobot,
    TfToolState,
    TwistCommand,
)
from .frames import PartPose
from .master import MasterWatch
from .pacing import Pacer, SimTimePacer
from .settings import ControllerNodeSettings, controller_config_from_params, load_part
from .status import (
    STATUS_VALUES,
    diagnostic_level,
    diagnostic_values,
    due_on_schedule,
    status_payload,
    status_values,
)

__all__ = [
    "ControllerNode",
    "RosTeleopController",
    "command_line_params",
    "init_node",
    "part_transform",
    "private_params",
    "run_controller_node",
    "run_node",
]

StepHook = Callable[[float, ControlInputs | None, ForceCommand], None]

#: Diagnostics once a second (of the tick's clock), and at every change of level.
DIAGNOSTICS_PERIOD = 1.0


def ros_clock_after(last: float | None, timeout: float) -> float:
    """ROS time (s) once it differs from ``last``, or after ``timeout`` s of wall time.

    rospy sets the time from ``/clock`` and then notifies its time condition; reading the time
    under that condition's lock and waiting on it cannot miss an update.
    """
    cond = rospy.rostime.get_rostime_cond()
    with cond:
        now = rospy.get_rostime().to_sec()
        if now == last:
            cond.wait(timeout)
            now = rospy.get_rostime().to_sec()
    return float(now)


def _resolved(topic: str) -> str:
    return str(rospy.resolve_name(topic)) if topic else "(none)"


class RosTeleopController(_Controller):
    """The controller, with the measured orbital speed added to the loop's inputs.

    :class:`~teleosand.teleop.TeleopLoop` builds the inputs from operator, robot and part;
    the orbital speed comes from a topic of its own. Once such a source is given, it is a
    required input like the others: none yet means no input, and its arrival time counts
    as one of the inputs' stamps, so that a silent topic goes stale.

    Parameters
    ----------
    config : ControllerConfig
    orbital_speed : callable, optional
        ``() -> (rad/s, stamp in s)`` or None before the first measurement.
    moments : callable, optional
        ``() -> ((M_x, M_y) in N m about the part frame's axes, stamp in s)`` or None before
        the first measurement: the inputs' ``moments``, stamped as ``"moments"`` (a silent
        wrench goes stale; none yet is refused by the controller, naming it).
    on_step : callable, optional
        ``on_step(t, inputs, command)`` after every step, with the inputs the step saw.
    """

    def __init__(
        self,
        config: ControllerConfig,
        orbital_speed: Callable[[], tuple[float, float] | None] | None = None,
        on_step: StepHook | None = None,
        moments: Callable[[], tuple[tuple[float, float], float] | None] | None = None,
    ) -> None:
        super().__init__(config)
        self._orbital = orbital_speed
        self._on_step = on_step
        self._moments = moments

    def step(self, t: float, inputs: ControlInputs | None) -> ForceCommand:
        if inputs is not None and self._orbital is not None:
            w = self._orbital()
            if w is None:
                inputs = None
            else:
                inputs = replace(
                    inputs,
                    stamp=min(inputs.stamp, w[1]),
                    orbital_speed=w[0],
                    stamps=(*inputs.stamps, ("orbital_speed", w[1])),
                )
        if inputs is not None and self._moments is not None:
            m = self._moments()
            if m is not None:
                inputs = replace(inputs, moments=m[0], stamps=(*inputs.stamps, ("moments", m[1])))
        cmd = super().step(t, inputs)
        if self._on_step is not None:
            self._on_step(t, inputs, cmd)
        return cmd


def part_transform(pose: PartPose, base_frame: str, part_frame: str) -> Any:
    """The ``geometry_msgs/TransformStamped`` ``base_frame -> part_frame`` of ``pose``, for
    ``/tf_static`` (stamped now)."""
    require_ros()
    msg = TransformStamped()
    msg.header.stamp = rospy.Time.now()
    msg.header.frame_id = base_frame
    msg.child_frame_id = part_frame
    t, r = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = pose.xyz
    r.x, r.y, r.z, r.w = pose.quaternion
    return msg


def _inputs_record(u: ControlInputs | None) -> dict[str, Any] | None:
    if u is None:
        return None
    d, c = u.k2_direction, u.commanded_velocity
    return {
        "velocity": [u.velocity[0], u.velocity[1]],
        "k1": u.k1,
        "k2": u.k2,
        "k2_direction": d if isinstance(d, float | int) else [d[0], d[1]],
        "trigger": u.trigger,
        "mode": u.mode.value,
        "stamp": u.stamp,
        "orbital_speed": u.orbital_speed,
        "stick": u.stick,
        "stamps": [[name, stamp] for name, stamp in u.stamps],
        "commanded_velocity": None if c is None else [c[0], c[1]],
        "command_stamp": u.command_stamp,
        "moments": None if u.moments is None else [u.moments[0], u.moments[1]],
    }


class ControllerNode:
    """The controller node's devices, loop and publishers; call :meth:`spin`.

    Parameters
    ----------
    settings : ControllerNodeSettings
    config : ControllerConfig
    part : Part
        The part model, for the curvature under the tool and the distance to its ends.

    Notes
    -----
    ``rospy.init_node`` must have been called (see :func:`init_node`).
    """

    def __init__(
        self, settings: ControllerNodeSettings, config: ControllerConfig, part: Part
    ) -> None:
        require_ros()
        s = settings
        self.settings = s
        self.config = config
        topics = s.topics
        self.gamepad = RosJoyGamepad(topics.joy, s.joy)
        # TF only where something is looked up in it: the tool, or the part for a base-frame
        # command whose orientation no parameter gives.
        base_command = s.twist_frame == "base"
        self.tf_buffer: Any = None
        if s.tool_pose_source == "tf" or (base_command and s.part_pose is None):
            self.tf_buffer = tf2_ros.Buffer()
            self._tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self._static_tf: Any = None
        if s.part_pose is not None:
            # Latched on /tf_static: the node's own lookups, and any other node's, see it.
            self._static_tf = tf2_ros.StaticTransformBroadcaster()
            self._static_tf.sendTransform(part_transform(s.part_pose, s.base_frame, s.frame_id))
        tool_state = None
        if s.tool_pose_source == "tf":
            tool_state = TfToolState(self.tf_buffer, s.frame_id, s.tool_frame, s.tf_window)
        command = TwistCommand(
            topics.twist_command,
            stamped=s.twist_type == "stamped",
            part_frame=s.frame_id,
            base_frame=s.base_frame if base_command else None,
            part_pose=s.part_pose,
            buffer=self.tf_buffer,
        )
        self.robot = RosRobot(topics.twist, topics.pose, command, s.frame_id, tool_state)
        self.force_unit = RosForceUnit(
            topics.force_setpoint,
            topics.force_setpoint_scalar,
            topics.force_measured,
            s.force_frame,
            s.force_axis,
            s.force_sign,
        )
        self.orbital = OrbitalSpeedInput(topics.orbital_speed) if topics.orbital_speed else None
        # The first start after an install compiles the law's kernels (the controller's law is
        # built here, the warm-up below runs it): half a minute that must not look like a hang.
        rospy.loginfo("teleosand controller: preparing the removal law before the loop starts")
        moments = None
        if config.moments == "measured":
            if not topics.force_measured:
                raise InvalidParameterError(
                    "~topics/force_measured",
                    "",
                    "a WrenchStamped topic with ~moments: measured (the moments are its torque)",
                )
            moments = self._pad_moments
        elif config.moments == "tilt" and config.tilt is None:
            raise InvalidParameterError(
                "~tilt", None, "a fixed tilt [about x, about y] with ~moments: tilt (the node "
                "has no tilt topic)",
            )  # fmt: skip
        self.controller = RosTeleopController(config, self.orbital, self._on_step, moments)
        travel = s.travel
        if travel is None:
            # As `teleosand teleop`: the whole pad on the part, with room for the robot to
            # brake from an instant stop of the commanded path.
            travel = 0.5 * part.length - config.pad_reach - 10e-3
        if not travel > 0.0:
            raise InvalidParameterError(
                "~operator/travel", travel, "> 0 m (the part is too short for the pad)"
            )
        mapping = StickMapping(PROFILES[s.profile], (-travel, travel), 0.0)
        self.operator = GamepadOperator(self.gamepad, s.mode)
        self._stick_motion = StickMotion(mapping, s.axis)
        self._step: tuple[float, ControlInputs | None, ForceCommand] | None = None
        self._commanded: tuple[float | None, tuple[float, float]] | None = None
        self.loop = TeleopLoop(
            self.controller,
            self.robot,
            self.force_unit,
            self.operator,
            self._motion,
            part_curvature(part),
            velocity_feed=s.velocity_feed,
            log_limit=1,  # the loop's log is for offline runs; close() reads the last row
            part=part,
        )
        self.status_publisher = rospy.Publisher(topics.status, String, queue_size=10)
        self.values_publisher = (
            rospy.Publisher(topics.status_values, Float32MultiArray, queue_size=10)
            if topics.status_values
            else None
        )
        self.diagnostics_publisher = (
            rospy.Publisher(topics.diagnostics, DiagnosticArray, queue_size=10)
            if topics.diagnostics
            else None
        )
        self.warm_up_time = warm_up(config, part)
        self._record: IO[str] | None = None
        if s.record:
            Path(s.record).parent.mkdir(parents=True, exist_ok=True)
            # Open for the node's lifetime; the shutdown hook closes it after the last tick.
            self._record = Path(s.record).open("w", encoding="utf-8")  # noqa: SIM115
        self.sim_time = bool(rospy.get_param("/use_sim_time", False))
        self.pacer: Pacer | SimTimePacer
        if self.sim_time:
            self.pacer = SimTimePacer(
                s.rate,
                clock_after=ros_clock_after,
                stopped=rospy.is_shutdown,
                on_jump=self._on_clock_jump,
            )
        else:
            self.pacer = Pacer(s.rate)
        self.master_watch = MasterWatch(s.master_check_period)
        self._lock = threading.Lock()
        self._stopping = False
        self._last_key: tuple[Any, ...] | None = None
        self._next_status: float | None = None
        self._faults_reported = 0
        self.watchdog_trips = 0  # entries into a fault state after good inputs
        self._was_good = False
        self._next_diagnostic: float | None = None
        self._last_level: int | None = None
        self._diag_mark = (0, 0)  # faults, skipped at the previous diagnostic
        self._rate_mark: tuple[float, int] | None = None  # (t, ticks) of the previous one
        self.tick_rate: float | None = None
        self._thread = threading.Thread(target=self._run, name="teleop-loop", daemon=True)
        self.last_command: ForceCommand | None = None

    def _pad_moments(self) -> tuple[tuple[float, float], float] | None:
        """The measured wrench's moments about the pad face (N m) and its stamp (s)."""
        got = self.force_unit.measured_wrench()
        if got is None:
            return None
        force, torque, stamp = got
        try:
            load = pad_load_from_wrench(
                force,
                torque,
                sensor_to_pad=self.settings.sensor_to_pad,
                z_into_part=self.settings.wrench_z_into_part,
            )
        except TeleosandError as err:  # a NaN or infinite component: the controller refuses it
            # the status can only say the moments are not finite; say which component was
            rospy.logwarn_throttle(
                5.0,
                "teleosand controller: the wrench on %s: %s; zero force",
                _resolved(self.settings.topics.force_measured),
                err,
            )
            return (math.nan, math.nan), stamp
        return (load.moment_x, load.moment_y), stamp

    # ------------------------------------------------------------------ loop

    def _on_step(self, t: float, inputs: ControlInputs | None, cmd: ForceCommand) -> None:
        self._step = (t, inputs, cmd)

    def _motion(self, t: float, operator: OperatorInput | None) -> tuple[float, float]:
        v = self._stick_motion(t, operator)
        self._commanded = (None if operator is None else operator.stick, v)
        return v

    def _write_record(self, record: IO[str]) -> None:
        """One JSON line: what the controller and the stick mapping saw, and what they said."""
        if self._step is None:
            return
        t, inputs, cmd = self._step
        robot = self.robot.used_stamps
        stick, v = self._commanded if self._commanded is not None else (None, (0.0, 0.0))
        row = {
            "t": t,
            "inputs": _inputs_record(inputs),
            "used": {
                "joy": self.gamepad.used_stamp,
                "twist": None if robot is None else robot[0],
                "pose": None if robot is None else robot[1],
            },
            "force": cmd.force,
            "requested": cmd.requested,
            "reason": cmd.reason.value,
            "tilted": cmd.tilted,
            "detail": cmd.detail,
            "stick": stick,
            "velocity_command": [v[0], v[1]],
            # the sheet as the controller estimates it (1 and 0 without a wear model)
            "efficiency": self.loop.controller.efficiency,
            "paper_used": self.loop.controller.paper_used,
        }
        record.write(json.dumps(row) + "\n")

    def _on_clock_jump(self, previous: float, now: float) -> None:
        rospy.logwarn(
            "ROS time went back from %.3f s to %.3f s: the loop starts again from it",
            previous,
            now,
        )
        self._next_status = self._next_diagnostic = None
        self._rate_mark = None

    @property
    def faults(self) -> int:
        """Source or device failures, plus the watchdog's trips after good inputs."""
        return self.loop.faults + self.watchdog_trips

    def _run(self) -> None:
        try:
            while not rospy.is_shutdown():
                tick = self.pacer.wait()
                if tick is None:
                    return
                with self._lock:
                    if self._stopping:
                        return
                    # On ROS time the tick is the clock's time that reached the deadline:
                    # reading it again could give a later one, or repeat the previous tick's.
                    t = tick if self.sim_time else float(rospy.Time.now().to_sec())
                    cmd = self.loop.tick(t)
                    if self._record is not None:
                        self._write_record(self._record)
                    self.last_command = cmd
                    self._count_trips(cmd)
                    self._status(cmd)
        except Exception as err:  # a bug, not a device: stop safely, loudly
            rospy.logfatal("teleop loop failed: %r", err)
            rospy.signal_shutdown(f"teleop loop failed: {err!r}")
            raise

    def _count_trips(self, cmd: ForceCommand) -> None:
        """Count the watchdog's entries into a fault state from good inputs (not start-up)."""
        faulted = cmd.fault and cmd.reason is not CommandReason.NO_INPUT
        if faulted and self._was_good:
            self.watchdog_trips += 1
        if cmd.reason is not CommandReason.NO_INPUT:
            self._was_good = not faulted

    def _ages(self, t: float) -> dict[str, float | None]:
        robot = self.robot.used_stamps
        stamps: dict[str, float | None] = {
            "operator": self.gamepad.used_stamp,
            "twist": None if robot is None else robot[0],
        }
        if self.settings.topics.pose:
            stamps["pose"] = None if robot is None else robot[1]
        if self.orbital is not None:
            w = self.orbital()
            stamps["orbital_speed"] = None if w is None else w[1]
        return {name: None if s is None else t - s for name, s in stamps.items()}

    def _status(self, cmd: ForceCommand) -> None:
        mode = self.operator.mode if self.gamepad.used_stamp is not None else None
        flag = cmd.stationary > self.config.stationary_threshold
        key = (cmd.reason, cmd.case, flag, mode)
        t = cmd.t
        due, self._next_status = due_on_schedule(
            self._next_status, t, 1.0 / self.settings.status_rate
        )
        # A change of the state's level (the reason's) is sent at once; recent faults and
        # skipped deadlines raise the level of the next scheduled diagnostic only.
        state_level = diagnostic_level(cmd, recent_faults=0, recent_skipped=0)
        diag_due, next_diag = due_on_schedule(self._next_diagnostic, t, DIAGNOSTICS_PERIOD)
        diag_due = diag_due or state_level != self._last_level
        changed = key != self._last_key
        if not (changed or due or diag_due):
            return
        self._last_key = key
        faults = self.faults
        payload = status_payload(
            cmd,
            threshold=self.config.stationary_threshold,
            mode=mode,
            faults=faults,
            recent_faults=faults - self._faults_reported,
            last_error=self.loop.last_error,
            ticks=self.pacer.ticks,
            skipped=self.pacer.skipped,
        )
        if diag_due:
            self._next_diagnostic = next_diag
            level = diagnostic_level(
                cmd,
                recent_faults=faults - self._diag_mark[0],
                recent_skipped=self.pacer.skipped - self._diag_mark[1],
            )
            self._last_level = state_level
            self._publish_diagnostics(payload, cmd, level)
        if changed or due:
            self._faults_reported = faults
            self.status_publisher.publish(String(json.dumps(payload)))
            if self.values_publisher is not None:
                self.values_publisher.publish(self._values_message(payload, cmd))

    def _measured_rate(self, t: float) -> float | None:
        mark, ticks = self._rate_mark, self.pacer.ticks
        self._rate_mark = (t, ticks)
        if mark is None or not t > mark[0]:
            return self.tick_rate
        self.tick_rate = (ticks - mark[1]) / (t - mark[0])
        return self.tick_rate

    def _values_message(self, payload: Mapping[str, Any], cmd: ForceCommand) -> Any:
        step = self._step
        inputs = None if step is None else step[1]
        speed = None if inputs is None else math.hypot(*inputs.velocity)
        trigger = None if inputs is None else inputs.trigger
        msg = Float32MultiArray()
        msg.layout.dim = [
            MultiArrayDimension(
                label=",".join(STATUS_VALUES), size=len(STATUS_VALUES), stride=len(STATUS_VALUES)
            )
        ]
        msg.data = status_values(
            payload, cmd, speed=speed, trigger=trigger, tick_rate=self.tick_rate
        )
        return msg

    def _publish_diagnostics(
        self, payload: Mapping[str, Any], cmd: ForceCommand, level: int
    ) -> None:
        self._diag_mark = (self.faults, self.pacer.skipped)
        rate = self._measured_rate(cmd.t)
        if self.diagnostics_publisher is None:
            return
        status = DiagnosticStatus()
        status.level = level
        status.name = f"{rospy.get_name()}: controller"
        status.hardware_id = self.settings.tool_frame
        detail = f": {cmd.detail}" if cmd.detail else ""
        status.message = f"{cmd.reason.value}{detail}"
        status.values = [
            KeyValue(key=k, value=v)
            for k, v in diagnostic_values(
                payload,
                ages=self._ages(cmd.t),
                tick_rate=rate,
                rate=self.settings.rate,
                clock="ros (/clock)" if self.sim_time else "wall",
            )
        ]
        msg = DiagnosticArray()
        msg.header.stamp = rospy.Time.from_sec(cmd.t)
        msg.status = [status]
        self.diagnostics_publisher.publish(msg)

    def _shutdown(self) -> None:
        with self._lock:
            self._stopping = True
            self.loop.close()  # zero force, zero velocity
        # The publishers' threads send the zero; give them a moment before rospy closes them.
        time.sleep(0.1)
        self.master_watch.stop()
        if self._record is not None:
            self._record.close()

    def spin(self) -> None:
        """Run until shutdown: the loop on its thread, rospy on this one."""
        rospy.on_shutdown(self._shutdown)
        self.master_watch.start()
        self._thread.start()
        s, t = self.settings, self.settings.topics
        tool = (
            f"TF {s.frame_id} <- {s.tool_frame}"
            if s.tool_pose_source == "tf"
            else f"{_resolved(t.twist)}, {_resolved(t.pose)}"
        )
        # the moments are a required input: name where they come from, or that none do
        moments = (
            f"; moments from the torque of {_resolved(t.force_measured)}"
            if self.controller.config.moments == "measured"
            else ""
        )
        rospy.loginfo(
            "teleosand controller at %g Hz on %s: %s, %s -> %s, %s, %s; status %s%s "
            "(warm-up %.0f ms)",
            s.rate,
            "ROS time (/clock)" if self.sim_time else "the wall clock",
            _resolved(t.joy),
            tool,
            _resolved(t.force_setpoint),
            _resolved(t.force_setpoint_scalar),
            _resolved(t.twist_command),
            self.status_publisher.resolved_name,
            moments,
            self.warm_up_time * 1e3,
        )
        rospy.spin()
        self._thread.join(timeout=1.0)


def init_node(name: str, ros_args: Sequence[str]) -> None:
    """``rospy.init_node`` with the command line's remappings and ``_param:=value`` items.

    Unless ``ROS_IP`` or ``ROS_HOSTNAME`` says otherwise, the node advertises 127.0.0.1:
    rospy would otherwise advertise the host's name, reachable from the network, and a sanding
    cell's controller is not something to expose by default.
    """
    require_ros()
    if not (os.environ.get("ROS_IP") or os.environ.get("ROS_HOSTNAME")):
        os.environ["ROS_IP"] = "127.0.0.1"
    rospy.init_node(name, argv=["teleosand", *ros_args], anonymous=False)


def private_params(defaults: Mapping[str, Any]) -> dict[str, Any]:
    """The node's private parameters over ``defaults`` (a namespace merges key by key)."""
    got = rospy.get_param("~", {})
    merged = dict(defaults)
    for key, value in dict(got).items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return merged


def run_controller_node(name: str, ros_args: Sequence[str], defaults: Mapping[str, Any]) -> int:
    """Start the controller node and spin until shutdown; 0 on a clean exit.

    Parameters
    ----------
    name : str
        Node name (``__name:=`` in ``ros_args`` overrides it).
    ros_args : sequence of str
        Remappings and private parameters, ``topic:=other`` and ``_rate:=500Hz``.
    defaults : mapping
        Private parameters used where the parameter server has none (the CLI's options).
    """

    def build() -> ControllerNode:
        params = private_params(defaults)
        settings = ControllerNodeSettings.from_params(params)
        config = controller_config_from_params(params, settings.config or None)
        return ControllerNode(settings, config, load_part(settings.part))

    return run_node(name, ros_args, build)


def command_line_params(ros_args: Sequence[str]) -> list[str]:
    """The private parameters (``~name``) that ``_name:=value`` items of ``ros_args`` set.

    Examples
    --------
    >>> command_line_params(["joy:=/gamepad", "_rat:=100", "__name:=x", "_limits/max_force:=4N"])
    ['~rat', '~limits/max_force']
    """
    out = []
    for arg in ros_args:
        key, sep, _ = arg.partition(":=")
        if sep and key.startswith("_") and not key.startswith("__") and len(key) > 1:
            out.append("~" + key[1:])
    return out


class _Spinning(Protocol):
    def spin(self) -> None: ...


def run_node(name: str, ros_args: Sequence[str], build: Callable[[], _Spinning]) -> int:
    """Register the node ``name``, build it from its parameters and spin until shutdown.

    A parameter that cannot be read is logged as fatal on ``/rosout``, shuts the node down
    and is raised (the command line prints it and exits 2); 0 on a clean exit.
    """
    init_node(name, ros_args)
    try:
        node = build()
    except InvalidParameterError as err:
        rospy.logfatal("%s", err)
        # rospy put this command line's ``_name:=value`` items on the parameter server, where
        # they outlive the node: a misspelt one would refuse the next start too.
        for param in command_line_params(ros_args):
            with contextlib.suppress(KeyError):
                rospy.delete_param(param)
            # `_tool/x:=...` also made the namespace `~tool`; left empty, it would read as a
            # table of its own (an empty [tool] refuses every later start)
            parent = param.rpartition("/")[0]
            while parent not in ("", "~"):
                with contextlib.suppress(KeyError):
                    if rospy.get_param(parent) != {}:
                        break
                    rospy.delete_param(parent)
                parent = parent.rpartition("/")[0]
        rospy.signal_shutdown(str(err))
        raise
    node.spin()
    return 0
