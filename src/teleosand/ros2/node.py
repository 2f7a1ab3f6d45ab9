"""The controller and the simulated plant as ROS 2 nodes over Cyclone DDS (no rclpy).

Both nodes take the ROS 1 nodes' parameters (:mod:`teleosand.ros.settings`) as ROS 2
parameters (``-p rate:=200Hz -p limits.max_force:=40N``) and resolve their topic names as a
ROS 2 node does (:mod:`.names`); the ports are the ROS 1 nodes'.

The controller's loop runs on its own thread, paced by :class:`~teleosand.ros.pacing.Pacer`.
Each tick takes every sample that arrived since the last from the DDS readers (keep-last
history, so a burst cannot queue up), stamps the tick with the wall clock (ROS 2's system
time) in integer nanoseconds, and runs :class:`~teleosand.ros2.ports.ControllerCore`, whose
outputs go to the DDS writers and, with ``-p bag:=PATH``, into bags of the session
(:mod:`.bags`). On SIGINT or SIGTERM it commands zero force and zero velocity, after the
last tick, before the participant is deleted.

The plant runs :class:`~teleosand.devices.SimRobot` and :class:`~teleosand.devices.SimForceUnit`
as the ROS 1 plant node does: commands are applied in the order they arrived, a command
older than ``command_timeout`` gives way to zero, and the measurements go out every tick with
the sensor-data QoS a driver uses.
"""

from __future__ import annotations

import json
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from ..control import ControllerConfig
from ..devices import SimClock
from ..errors import DeviceError, InvalidParameterError
from ..ros.pacing import Pacer
from ..ros.settings import (
    ControllerNodeSettings,
    PlantNodeSettings,
    controller_config_from_params,
    load_part,
)
from ..teleop.warmup import warm_up
from . import msgs
from .dds import Participant
from .names import NodeNames, RosArgs
from .ports import INPUTS, OUTPUTS, ControllerCore, seconds, split_ns

__all__ = [
    "CONTROLLER_NAME",
    "PLANT_NAME",
    "PORT_TYPES",
    "ControllerNode",
    "PlantNode",
    "output_messages",
    "run_controller_node",
    "run_plant_node",
]

CONTROLLER_NAME = "teleosand_controller"
PLANT_NAME = "teleosand_plant"

#: The message type of each controller port.
PORT_TYPES: dict[str, type] = {
    "joy": msgs.Joy,
    "twist": msgs.TwistStamped,
    "pose": msgs.PoseStamped,
    "orbital_speed": msgs.Float64,
    "force_measured": msgs.WrenchStamped,
    "force_setpoint": msgs.WrenchStamped,
    "force_setpoint_scalar": msgs.Float32,
    "twist_command": msgs.TwistStamped,
    "status": msgs.String,
}

#: Parameters of the ROS 2 nodes besides the ROS 1 nodes'.
_OWN = ("bag", "bag_storage")


def log(text: str) -> None:
    """One line on stderr, as a node's console output."""
    print(text, file=sys.stderr, flush=True)


def _header(t_ns: int, frame: str) -> msgs.Header:
    return msgs.Header(msgs.Time(*split_ns(t_ns)), frame)


def output_messages(
    port: str, t_ns: int, value: Any, settings: ControllerNodeSettings
) -> list[tuple[str, Any]]:
    """The messages of one output of :class:`~teleosand.ros2.ports.ControllerCore`'s sink.

    ``force_setpoint`` (N) gives the wrench (on ``force_axis`` times ``force_sign``, in
    ``force_frame``) and the unsigned scalar, ``twist_command`` ((vx, vy) m/s) the stamped
    twist, ``status`` (the status dict) its JSON; each as ``(port, message)``.
    """
    s = settings
    if port == "force_setpoint":
        wrench = msgs.WrenchStamped(_header(t_ns, s.force_frame))
        setattr(wrench.wrench.force, s.force_axis, s.force_sign * float(value))
        return [("force_setpoint", wrench), ("force_setpoint_scalar", msgs.Float32(float(value)))]
    if port == "twist_command":
        twist = msgs.TwistStamped(_header(t_ns, s.frame_id))
        twist.twist.linear.x, twist.twist.linear.y = value
        return [("twist_command", twist)]
    if port == "status":
        return [("status", msgs.String(json.dumps(value)))]
    return []


#: Options of the ROS 1 node that need TF or a driver's twist type, with the value that is
#: the ROS 2 node's only behaviour.
ROS1_ONLY = {
    "tool_pose_source": "topic",
    "twist_type": "stamped",
    "twist_frame": "part",
    "part_pose": None,
}


def refuse_ros1_only(settings: ControllerNodeSettings) -> None:
    """Refuse the options the ROS 2 node does not implement, rather than ignore them: it has
    no TF (the tool comes from its pose and twist topics) and sends a ``TwistStamped`` in the
    part frame. The wrench's ``force_axis``, ``force_sign`` and ``force_frame`` it honours."""
    for key, only in ROS1_ONLY.items():
        value = getattr(settings, key)
        if value != only:
            shown = "set" if key == "part_pose" else repr(value)
            raise InvalidParameterError(
                key,
                shown,
                f"{'unset' if only is None else repr(only)}: the ROS 2 node has no TF and sends "
                "a TwistStamped in the part frame (this option is the ROS 1 node's)",
            )


def refuse_measured_moments(settings: ControllerNodeSettings, config: ControllerConfig) -> None:
    """Refuse the moments the ROS 2 node cannot measure: it reads no wrench torque and no
    tilt topic. A fixed ``~tilt`` (``moments: tilt``) it honours, as the controller does."""
    if config.moments == "measured":
        raise InvalidParameterError(
            "moments",
            "measured",
            "'none' or 'tilt' with a fixed ~tilt: the ROS 2 node reads no wrench torque "
            "(measured moments are the ROS 1 node's)",
        )
    if config.moments == "tilt" and config.tilt is None:
        raise InvalidParameterError(
            "tilt", None, "a fixed tilt [about x, about y] with moments: tilt (no tilt topic)"
        )
    for key, default in (("sensor_to_pad", (0.0, 0.0, 0.0)), ("wrench_z_into_part", False)):
        if getattr(settings, key) != default:
            raise InvalidParameterError(
                key,
                getattr(settings, key),
                f"{default!r}: the ROS 2 node reads no wrench torque (the ROS 1 node's option)",
            )


def merged_params(defaults: Mapping[str, Any], given: Mapping[str, Any]) -> dict[str, Any]:
    """``given`` over ``defaults``; a namespace merges key by key."""
    merged = dict(defaults)
    for key, value in given.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return merged


def bag_paths(value: Any) -> list[str]:
    """The ``bag`` parameter: a path, a comma-separated list of paths, or a list."""
    if value in (None, ""):
        return []
    items = value if isinstance(value, list) else str(value).split(",")
    return [str(i).strip() for i in items if str(i).strip()]


class ControllerNode:
    """The controller as a DDS participant; call :meth:`spin`.

    Parameters
    ----------
    names : NodeNames
    params : mapping
        The ROS 1 node's parameters (nested), plus ``bag`` and ``bag_storage``.
    participant : Participant, optional
    """

    def __init__(
        self,
        names: NodeNames,
        params: Mapping[str, Any],
        participant: Participant | None = None,
    ) -> None:
        own = {k: params[k] for k in _OWN if k in params}
        rest = {k: v for k, v in params.items() if k not in _OWN}
        self.settings = s = ControllerNodeSettings.from_params(rest)
        refuse_ros1_only(s)
        self.config = controller_config_from_params(rest, s.config or None)
        refuse_measured_moments(s, self.config)
        part = load_part(s.part)
        self.names = names
        self.topics = {
            port: names.resolve(getattr(s.topics, port))
            for port in (*INPUTS, *OUTPUTS)
            if getattr(s.topics, port)
        }
        self.participant = participant or Participant()
        self.core = ControllerCore(s, self.config, part, self.topics, self._sink)
        p = self.participant
        self.readers = {
            port: p.reader(self.topics[port], PORT_TYPES[port], "sensor_data")
            for port in self.core.inputs
        }
        self.writers = {
            port: p.writer(self.topics[port], PORT_TYPES[port], "default")
            for port in OUTPUTS
            if port in self.topics
        }
        self.recorders: list[Any] = []
        paths = bag_paths(own.get("bag"))
        if paths:
            from .bags import BagRecorder, session_record

            storage = str(own.get("bag_storage", "mcap"))
            session = session_record(names.fully_qualified, rest, self.topics)
            self.recorders = [BagRecorder(path, session, storage=storage) for path in paths]
        self.warm_up_time = warm_up(self.config, part)
        self.pacer = Pacer(s.rate)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="teleop-loop", daemon=True)
        self.error: BaseException | None = None

    def _record(self, port: str, t_ns: int, msg: Any) -> None:
        for r in self.recorders:
            r.write(self.topics[port], PORT_TYPES[port], t_ns, msg)

    def _sink(self, port: str, t_ns: int, value: Any) -> None:
        for out, msg in output_messages(port, t_ns, value, self.settings):
            self._send(out, t_ns, msg)

    def _send(self, port: str, t_ns: int, msg: Any) -> None:
        writer = self.writers.get(port)
        if writer is None:
            return
        writer.write(msg)
        self._record(port, t_ns, msg)

    def tick(self) -> None:
        """Take what arrived, tick at the wall clock's time."""
        taken = []
        for port, reader in self.readers.items():
            msg_type = PORT_TYPES[port]
            for sample in reader.take(N=64):
                if isinstance(sample, msg_type):  # not a writer's dispose notice
                    taken.append((port, sample))
        t_ns = time.time_ns()
        for port, sample in taken:
            self.core.put(port, sample, t_ns)
            self._record(port, t_ns, sample)
        self.core.skipped = self.pacer.skipped
        self.core.tick(t_ns)

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                self.pacer.wait()
                with self._lock:
                    if self._stop.is_set():
                        return
                    self.tick()
        except Exception as err:  # a bug, not a device: stop safely, loudly
            self.error = err
            log(f"teleop loop failed: {err!r}")
            self._stop.set()
            raise

    def shutdown(self) -> None:
        """Stop the loop, command zero force and zero velocity, close the bags."""
        self._stop.set()
        with self._lock:
            self.core.close()  # the zero goes into the bags too, at the last tick's time
        time.sleep(0.1)  # let the reliable writers deliver the zero
        for r in self.recorders:
            try:
                r.close()
            except Exception as err:  # the zero is out; a bag's failure is reported
                self.error = self.error or err
                log(f"bag {r.path}: {err!r}")

    def spin(self, stop: threading.Event) -> None:
        """Run until ``stop`` is set."""
        self._thread.start()
        t = self.topics
        log(
            f"teleosand controller {self.names.fully_qualified} at {self.settings.rate:g} Hz "
            f"on DDS domain {self.participant.domain}: {t['joy']} -> {t['force_setpoint']} "
            f"(warm-up {self.warm_up_time * 1e3:.0f} ms)"
        )
        log("started")
        while not stop.wait(0.05) and not self._stop.is_set():
            pass
        self.shutdown()
        self._thread.join(timeout=1.0)


class PlantNode:
    """The simulated robot and force unit as a DDS participant; call :meth:`spin`."""

    def __init__(
        self,
        names: NodeNames,
        params: Mapping[str, Any],
        participant: Participant | None = None,
    ) -> None:
        self.settings = s = PlantNodeSettings.from_params(params)
        self.names = names
        t = s.topics
        topic = names.resolve
        self.participant = p = participant or Participant()
        self.clock = SimClock()
        devices = s.plant.devices(
            self.clock, start=s.start, max_speed=s.max_speed, max_acceleration=s.max_acceleration
        )
        self.robot = devices.robot
        self.force_unit = devices.force_unit
        self.twist_command = p.reader(topic(t.twist_command), msgs.TwistStamped, "default")
        self.force_command = p.reader(topic(t.force_setpoint_scalar), msgs.Float32, "default")
        self.twist = p.writer(topic(t.twist), msgs.TwistStamped, "sensor_data")
        self.pose = p.writer(topic(t.pose), msgs.PoseStamped, "sensor_data")
        self.force = p.writer(topic(t.force_measured), msgs.WrenchStamped, "sensor_data")
        self.pacer = Pacer(s.rate)
        self._t0 = time.time_ns()
        self._last_velocity = self._last_force = -1.0
        self._velocity_live = self._force_live = False
        self.refused = 0

    def _apply(self, t: float) -> None:
        for sample in self.twist_command.take(N=64):
            if isinstance(sample, msgs.TwistStamped):
                self._last_velocity, self._velocity_live = t, True
                v = sample.twist.linear
                try:
                    self.robot.command_velocity((float(v.x), float(v.y)), t)
                except DeviceError as err:  # NaN, say: refused, and the robot stops
                    self._refuse(err)
                    self.robot.command_velocity((0.0, 0.0), t)
        for sample in self.force_command.take(N=64):
            if isinstance(sample, msgs.Float32):
                self._last_force, self._force_live = t, True
                try:
                    self.force_unit.command(float(sample.data), t)
                except DeviceError as err:  # NaN or negative: refused, and the pad lifts
                    self._refuse(err)
                    self.force_unit.command(0.0, t)
        timeout = self.settings.command_timeout
        if self._velocity_live and t - self._last_velocity > timeout:
            self._velocity_live = False
            log(f"no velocity command for {timeout:g} s: stopping the robot")
            self.robot.command_velocity((0.0, 0.0), t)
        if self._force_live and t - self._last_force > timeout:
            self._force_live = False
            log(f"no force command for {timeout:g} s: lifting the pad")
            self.force_unit.command(0.0, t)

    def _refuse(self, err: DeviceError) -> None:
        self.refused += 1
        log(f"command refused: {err}")

    def tick(self) -> None:
        """Advance the simulation to now, apply the commands, publish the measurements."""
        t_ns = time.time_ns()
        t = seconds(t_ns - self._t0)
        self.clock.set(t)
        self._apply(t)
        state = self.robot.state()
        s = self.settings
        twist = msgs.TwistStamped(_header(t_ns, s.frame_id))
        twist.twist.linear.x, twist.twist.linear.y = state.velocity
        pose = msgs.PoseStamped(_header(t_ns, s.frame_id))
        pose.pose.position.x, pose.pose.position.y = state.position
        force = msgs.WrenchStamped(_header(t_ns, s.tool_frame))
        force.wrench.force.z = self.force_unit.measured().force
        self.twist.write(twist)
        self.pose.write(pose)
        self.force.write(force)

    def spin(self, stop: threading.Event) -> None:
        """Run until ``stop`` is set."""
        p = self.settings.plant
        log(
            f"teleosand plant {self.names.fully_qualified} at {self.settings.rate:g} Hz on DDS "
            f"domain {self.participant.domain}: {p.name or 'custom'}"
        )
        log("started")
        while not stop.is_set():
            self.pacer.wait()
            self.tick()


def _run(build: Callable[[], ControllerNode | PlantNode]) -> int:
    stop = threading.Event()

    def on_signal(signum: int, _: Any) -> None:
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    node = build()
    node.spin(stop)
    if isinstance(node, ControllerNode) and node.error is not None:
        raise node.error
    return 0


def run_controller_node(argv: Sequence[str], defaults: Mapping[str, Any]) -> int:
    """Start the controller node and spin until SIGINT or SIGTERM; 0 on a clean exit.

    Parameters
    ----------
    argv : sequence of str
        ``--ros-args`` items: ``-r from:=to``, ``-r __ns:=/ns``, ``-r __node:=name``,
        ``-p name:=value``.
    defaults : mapping
        Parameters used where the command line has none (the CLI's options).
    """
    args = RosArgs.parse(argv)
    return _run(
        lambda: ControllerNode(args.names(CONTROLLER_NAME), merged_params(defaults, args.params))
    )


def run_plant_node(argv: Sequence[str], defaults: Mapping[str, Any]) -> int:
    """Start the simulated plant node; see :func:`run_controller_node`."""
    args = RosArgs.parse(argv)
    return _run(lambda: PlantNode(args.names(PLANT_NAME), merged_params(defaults, args.params)))
