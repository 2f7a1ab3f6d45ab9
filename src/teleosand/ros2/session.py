"""A simulated session recorded as a bag, without ROS: the controller node's loop on the
simulated plant, in simulated time.

:func:`record_sim_session` runs what a controller node runs — :class:`~.ports.ControllerCore`
built from the node's parameters, on its message ports — against the simulated robot and
force unit of a :class:`~teleosand.teleop.plants.Plant`, with a scripted operator turned into
``sensor_msgs/Joy`` messages as joy_node sends them. Every tick's inputs (Joy, the measured
twist, pose and force) and outputs (wrench and scalar setpoint, twist command, status) go
into a :class:`~.bags.BagRecorder` under the controller node's default topics, with the node's
message types, at the tick's time; so :func:`~.bags.replay` reads it as a session a node
recorded, and replays it without a difference.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..control import Mode
from ..devices import SimClock
from ..ros.joy import JoyMapping
from ..ros.settings import ControllerNodeSettings, controller_config_from_params, load_part
from ..teleop.plants import Plant
from . import msgs
from .bags import BagRecorder, session_record
from .names import NodeNames
from .node import CONTROLLER_NAME, PORT_TYPES, _header, output_messages
from .ports import INPUTS, OUTPUTS, ControllerCore

__all__ = ["SimSession", "joy_message", "record_sim_session"]

#: Operator script: time since the start (s) -> (stick -1..1, trigger 0..1, mode).
Script = Callable[[float], tuple[float, float, Mode]]

# Tick times start here (s of ROS time): a zero stamp would read as unstamped.
_START_NS = 1_000_000_000 * 1_000_000_000


@dataclass
class SimSession:
    """What :func:`record_sim_session` wrote.

    Attributes
    ----------
    path : Path
    ticks : int
    messages : dict of int
        Messages written per topic (the session's description not counted).
    reasons : dict of int
        Ticks per command reason.
    """

    path: Path
    ticks: int = 0
    messages: dict[str, int] = field(default_factory=dict)
    reasons: dict[str, int] = field(default_factory=dict)


def joy_message(t_ns: int, stick: float, trigger: float, mapping: JoyMapping) -> msgs.Joy:
    """The ``sensor_msgs/Joy`` that ``mapping`` reads as ``stick`` and ``trigger``.

    Parameters
    ----------
    t_ns : int
        Header stamp, ns.
    stick : float
        -1..1, + along the travel axis.
    trigger : float
        0 released .. 1 fully pulled.
    mapping : JoyMapping

    Examples
    --------
    >>> from teleosand.ros.joy import JoyReader
    >>> m = JoyMapping()
    >>> msg = joy_message(1, 0.5, 0.25, m)
    >>> JoyReader(m).read(msg.axes, msg.buttons)[:2]
    (0.5, 0.25)
    """
    axes = [0.0] * (max(mapping.stick_axis, mapping.trigger_axis) + 1)
    axes[mapping.stick_axis] = -stick if mapping.invert_stick else stick
    rest, full = mapping.trigger_rest, mapping.trigger_full
    axes[mapping.trigger_axis] = rest + trigger * (full - rest)
    buttons = [0] * (0 if mapping.mode_button is None else mapping.mode_button + 1)
    # float32 on the wire: the loop must see what the bag will hold.
    return msgs.Joy(_header(t_ns, ""), [float(np.float32(a)) for a in axes], buttons)


def record_sim_session(
    path: str | Path,
    params: Mapping[str, Any],
    script: Script,
    *,
    plant: Plant,
    duration: float,
    start: tuple[float, float] = (0.0, 0.0),
    storage: str = "mcap",
) -> SimSession:
    """Run the controller node's loop on the simulated plant and write the session as a bag.

    Parameters
    ----------
    path : str or Path
        ``*.bag``: a ROS 1 bag; otherwise a ROS 2 bag folder (which must not exist yet).
    params : mapping
        The controller node's private parameters (``rate``, ``part``, ``mode``, ``config``,
        ``limits``, ...), as :class:`~teleosand.ros.settings.ControllerNodeSettings` and
        :func:`~teleosand.ros.settings.controller_config_from_params` read them; recorded in
        the bag for the replay.
    script : callable
        The operator: ``script(t)`` -> (stick, trigger, mode) at ``t`` s from the start. The
        mode is the node's ``~mode``; the script's is not sent (no mode button press).
    plant : Plant
        The simulated hardware.
    duration : float
        s of simulated time.
    start : tuple of float
        The tool's initial position, m.
    storage : str
        ``mcap`` or ``sqlite3``, for a ROS 2 bag.

    Returns
    -------
    SimSession
    """
    settings = ControllerNodeSettings.from_params(params)
    config = controller_config_from_params(params, settings.config or None)
    part = load_part(settings.part)
    names = NodeNames(CONTROLLER_NAME)
    topics = {
        port: names.resolve(getattr(settings.topics, port))
        for port in (*INPUTS, *OUTPUTS)
        if getattr(settings.topics, port)
    }
    clock = SimClock()
    devices = plant.devices(clock, start=start)
    robot, force_unit = devices.robot, devices.force_unit
    bag = BagRecorder(path, session_record(names.fully_qualified, params, topics), storage=storage)
    result = SimSession(Path(path))
    written: Counter[str] = Counter()
    reasons: Counter[str] = Counter()

    def write(port: str, t_ns: int, msg: Any) -> None:
        if port in topics:
            bag.write(topics[port], PORT_TYPES[port], t_ns, msg)
            written[topics[port]] += 1

    def t_of(t_ns: int) -> float:
        return (t_ns - _START_NS) * 1e-9

    def sink(port: str, t_ns: int, value: Any) -> None:
        if port == "force_setpoint":
            force_unit.command(float(value), t_of(t_ns))
        elif port == "twist_command":
            robot.command_velocity(value, t_of(t_ns))
        for out, msg in output_messages(port, t_ns, value, settings):
            write(out, t_ns, msg)

    core = ControllerCore(settings, config, part, topics, sink)
    period_ns = round(1e9 / settings.rate)
    n = int(duration * settings.rate) + 1
    t_ns = _START_NS
    try:
        for k in range(n):
            t_ns = _START_NS + k * period_ns
            t = t_of(t_ns)
            clock.set(t)
            stick, trigger, _ = script(t)
            state = robot.state()
            twist = msgs.TwistStamped(_header(t_ns, settings.frame_id))
            twist.twist.linear.x, twist.twist.linear.y = state.velocity
            pose = msgs.PoseStamped(_header(t_ns, settings.frame_id))
            pose.pose.position.x, pose.pose.position.y = state.position
            pose.pose.orientation.w = 1.0
            force = msgs.WrenchStamped(_header(t_ns, settings.tool_frame))
            force.wrench.force.z = force_unit.measured().force
            inputs = {
                "joy": joy_message(t_ns, stick, trigger, settings.joy),
                "twist": twist,
                "pose": pose,
                "force_measured": force,
            }
            for port, msg in inputs.items():
                if port in core.inputs:
                    core.put(port, msg, t_ns)
                    write(port, t_ns, msg)
            reasons[core.tick(t_ns).reason.value] += 1
            result.ticks += 1
        core.close()  # zero force, zero velocity: into the bag at the last tick, as the node
    finally:
        bag.close()
    result.messages = dict(written)
    result.reasons = dict(reasons)
    return result
