"""The nodes' ROS parameters, read into frozen settings at this edge (SI inside).

Both nodes read their private namespace (``~``) once at start-up, with the one reader of
:mod:`teleosand.files.reader`, so that a parameter follows the rules of the project's TOML
files: a dimensional quantity is a string with its unit (``"500Hz"``, ``"100ms"``,
``"18.5N"``; ``_rate:=500Hz`` on a command line, ``value="500Hz"`` in a launch file), and a bare
number is refused with a message naming the unit to write; a unitless value (an axis index,
``~joy/trigger_rest``, ``~seed``) is a plain number. Unknown keys raise
:class:`~teleosand.errors.FieldError` naming the parameter (``~watchdog/max_imput_age``) and
suggesting the known key it is close to, so that a misspelling does not silently leave the
default in place.

The controller node's parameters are the keys of the controller configuration file
(:mod:`teleosand.files.controller`) under the same names — ``~preset``, ``~targets``,
``~width``, ``~limits/...``, ``~watchdog/...``, ``~stationary/...`` — over an optional file
``~config``, plus the node's own (see :class:`ControllerNodeSettings`). ``~part`` names a
built-in scenario or a TOML file with a part table (:mod:`teleosand.files.part`), read as a
scenario's ``[part]`` is.

Examples
--------
>>> s = ControllerNodeSettings.from_params({"rate": "500Hz", "topics": {"joy": "/gamepad"}})
>>> s.rate, s.topics.joy, s.topics.force_setpoint
(500.0, '/gamepad', 'force_setpoint')
>>> cfg = controller_config_from_params({"limits": {"max_force": "40N"}, "rate": "100Hz"})
>>> cfg.max_force, cfg.max_input_age
(40.0, 0.1)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..control import PROFILES, ControllerConfig, Mode
from ..devices import SimRobot
from ..errors import FieldError
from ..files.controller import controller_config_from_mapping
from ..files.reader import Fields, read_toml
from ..files.scenario import builtin_names, load_builtin, load_part_file
from ..parts import Part
from ..teleop.plants import PLANTS, Plant
from .frames import PartPose
from .joy import JoyMapping

__all__ = [
    "FORCE_AXES",
    "ROS_SOURCE",
    "TELEOP_KEYS",
    "ControllerNodeSettings",
    "ControllerTopics",
    "PlantNodeSettings",
    "PlantTopics",
    "controller_config_from_params",
    "load_part",
]

#: Top-level keys of the controller configuration file, read by :mod:`teleosand.files.controller`.
TELEOP_KEYS = (
    "preset",
    "targets",
    "width",
    "limits",
    "watchdog",
    "stationary",
    "tool",
    "pad_orientation",
    "moments",
    "tilt",
    "wear",
)

#: What errors about the nodes' parameters name as their source.
ROS_SOURCE = "ROS parameters"

#: ``~force_axis``: the wrench component that carries the force setpoint.
FORCE_AXES = ("x", "y", "z")
#: ``~tool_pose_source``: the tool's measured pose and twist from topics, or from TF.
POSE_SOURCES = ("topic", "tf")
#: ``~twist_type``: ``geometry_msgs/TwistStamped`` or the unstamped ``geometry_msgs/Twist``.
TWIST_TYPES = ("stamped", "unstamped")
#: ``~twist_frame``: the frame of the twist command, the part's or the robot's base frame.
TWIST_FRAMES = ("part", "base")

# The simulated plant of a ROS loop without hardware: the thesis's lag and delay (App. A).
_DEFAULT_PLANT = "lag+delay"


@dataclass(frozen=True, slots=True)
class ControllerTopics:
    """Topic names of the controller node (``~topics/<field>``); relative to its namespace.

    Relative names resolve in the node's namespace (``/cell1/joy`` for a node in ``/cell1``),
    so that the controller and plant of one cell meet without remapping and two cells do
    not collide; the status is the node's own (``~status``); ``/diagnostics`` is shared by
    convention.

    An empty name for ``pose``, ``orbital_speed`` or ``force_measured`` leaves that input out.

    Attributes
    ----------
    joy : str
        In, ``sensor_msgs/Joy``: the operator's gamepad.
    twist : str
        In, ``geometry_msgs/TwistStamped``: the measured tool velocity in the part frame
        (not read with ``~tool_pose_source: tf``).
    pose : str
        In, ``geometry_msgs/PoseStamped``: the measured tool position in the part frame;
        without it the curvature is the part's at the origin (right for constant curvature;
        not read with ``~tool_pose_source: tf``).
    orbital_speed : str
        In, ``std_msgs/Float64``: the measured orbital speed, rad/s; off by default. Once
        configured it is a required input, stamped on arrival (it has no header).
    force_measured : str
        In, ``geometry_msgs/WrenchStamped``: the force unit's measurement (its ``force.z``
        logged); with ``~moments: measured`` also the moments on the pad (its torque, moved to
        the pad face by ``~sensor_to_pad``), a required input then, stamped by its header.
    force_setpoint : str
        Out, ``geometry_msgs/WrenchStamped``: the setpoint, N, on ``~force_axis`` with
        ``~force_sign`` (``wrench.force.z``, positive, by default).
    force_setpoint_scalar : str
        Out, ``std_msgs/Float32``: the same setpoint, N, as scalar force-unit drivers take it.
    twist_command : str
        Out, ``geometry_msgs/TwistStamped`` (or ``Twist``, ``~twist_type``): the commanded
        tool velocity, in the part frame (or the base frame, ``~twist_frame``).
    status : str
        Out, ``std_msgs/String``: JSON, see :mod:`teleosand.ros.status`. Private by default
        (``~status``), so that two controllers never share it.
    status_values : str
        Out, ``std_msgs/Float32MultiArray``: the status's numbers for ``rqt_plot``, in the
        order of :data:`teleosand.ros.status.STATUS_VALUES` (``~status_values``).
    diagnostics : str
        Out, ``diagnostic_msgs/DiagnosticArray``: the standard ``/diagnostics``, about 1 Hz
        and at every change of level.
    """

    joy: str = "joy"
    twist: str = "tool_twist"
    pose: str = "tool_pose"
    orbital_speed: str = ""
    force_measured: str = "force_measured"
    force_setpoint: str = "force_setpoint"
    force_setpoint_scalar: str = "force_setpoint_scalar"
    twist_command: str = "tool_twist_cmd"
    status: str = "~status"
    status_values: str = "~status_values"
    diagnostics: str = "/diagnostics"


_CONTROLLER_TOPICS = ControllerTopics()


@dataclass(frozen=True, slots=True)
class ControllerNodeSettings:
    """The controller node's own parameters (besides the controller configuration).

    Attributes
    ----------
    rate : float
        Loop rate, Hz (``~rate``, default 100 Hz).
    config : str
        A controller configuration file (``~config``); the ``~limits/...`` etc. parameters
        override its keys.
    part : str
        The part model (``~part``): a built-in scenario's name, or a TOML file that is a
        scenario or holds a scenario-style ``[part]`` table (see :func:`load_part`).
    mode : Mode
        What the trigger sets at start-up (``~mode``: depth or force).
    profile : str
        Operator stick profile (``~operator/profile``: ch5, ch6, ch7).
    axis : tuple of float
        Unit vector of the travel axis in the part frame (``~operator/axis``).
    travel : float or None
        Half the stroke along the axis, m (``~operator/travel``); by default the part's
        half-length less the pad radius and 10 mm.
    velocity_feed : "measured" or float
        See :class:`~teleosand.teleop.TeleopLoop` (``~velocity_feed``).
    frame_id : str
        The part frame: stamped on the twist command, required of the measured twist and
        pose unless they leave it empty, and the frame TF is asked for the tool in
        (``~frame_id``, default ``part``).
    tool_frame : str
        The tool (pad centre) frame: the frame TF is asked for, and by default the wrench's
        (``~tool_frame``, default ``tool``).
    tool_pose_source : {"topic", "tf"}
        Where the tool's measured pose and twist come from (``~tool_pose_source``): the
        ``twist`` and ``pose`` topics, or TF (``frame_id <- tool_frame``; the twist from two
        lookups ``tf_window`` apart, see :class:`~teleosand.ros.adapters.TfToolState`).
    base_frame : str
        The robot's base frame (``~base_frame``, default ``base``): the parent of the part's
        static transform, and the frame of a twist command with ``twist_frame="base"``.
    part_pose : PartPose or None
        The part in the base frame (``~part_pose/xyz``, m, and ``~part_pose/rpy``, rad, with
        their units); the node publishes it on ``/tf_static`` as ``base_frame -> frame_id``.
        None: the transform is someone else's (a calibration's static publisher).
    tf_window : float
        Time between the two TF lookups the tool's velocity is taken from, s
        (``~tf_window``, 20 ms).
    twist_type : {"stamped", "unstamped"}
        ``geometry_msgs/TwistStamped`` or ``geometry_msgs/Twist`` on the twist command
        (``~twist_type``; a UR ``twist_controller`` takes ``Twist``).
    twist_frame : {"part", "base"}
        The frame of the twist command (``~twist_frame``): the part's, or the base frame
        (the command rotated by the part's orientation in it).
    force_axis : {"x", "y", "z"}
        The wrench component that carries the force setpoint (``~force_axis``, z).
    force_sign : int
        +1 or -1: the setpoint's sign on that axis (``~force_sign``, +1).
    force_frame : str
        ``frame_id`` of the wrench setpoint (``~force_frame``, default ``tool_frame``).
    sensor_to_pad : tuple of float
        Position of the pad face centre relative to the measured wrench's origin, m, in the
        wrench's frame (``~sensor_to_pad``, ``["0mm", "0mm", "-80mm"]`` for a sensor 80 mm
        above the face in a frame whose z points out of the part; zero by default): the
        measured torque is moved there (:func:`~teleosand.removal.tilt.pad_load_from_wrench`).
        Read with ``~moments: measured``.
    wrench_z_into_part : bool
        Whether the measured wrench's frame has z pointing from the tool into the part
        (``~wrench_z_into_part``, false): it is turned by pi about x into the controller's
        frame (z out of the part). Its x and y axes are taken as the part frame's.
    topics : ControllerTopics
    joy : JoyMapping
        ``~joy/stick_axis``, ``~joy/invert_stick``, ``~joy/trigger_axis``,
        ``~joy/trigger_rest``, ``~joy/trigger_full``, ``~joy/mode_button`` (-1: none).
    status_rate : float
        Status messages per second besides one at every change, Hz (``~status_rate``, 10).
    record : str
        If not empty, a JSON-lines file of every tick's inputs and command (``~record``).
    master_check_period : float
        How often the node checks that the ROS master still knows it, s
        (``~master_check_period``, 0.5 s).
    """

    rate: float = 100.0
    config: str = ""
    part: str = "table41-unconstrained-depth"
    mode: Mode = Mode.DEPTH
    profile: str = "ch5"
    axis: tuple[float, float] = (1.0, 0.0)
    travel: float | None = None
    velocity_feed: str | float = "measured"
    frame_id: str = "part"
    tool_frame: str = "tool"
    tool_pose_source: str = "topic"
    base_frame: str = "base"
    part_pose: PartPose | None = None
    tf_window: float = 0.02
    twist_type: str = "stamped"
    twist_frame: str = "part"
    force_axis: str = "z"
    force_sign: int = 1
    force_frame: str = "tool"
    sensor_to_pad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wrench_z_into_part: bool = False
    topics: ControllerTopics = field(default_factory=ControllerTopics)
    joy: JoyMapping = field(default_factory=JoyMapping)
    status_rate: float = 10.0
    record: str = ""
    master_check_period: float = 0.5

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> ControllerNodeSettings:
        """Read the node's parameters; the controller configuration's keys are skipped."""
        p = Fields(params, source=ROS_SOURCE, style="ros")
        d = cls()
        topics = p.sub("topics", {})
        t = ControllerTopics(
            **{name: topics.text(name, getattr(d.topics, name)) for name in _fields(d.topics)}
        )
        topics.finish()
        j = p.sub("joy", {})
        button = j.integer("mode_button", -1 if d.joy.mode_button is None else d.joy.mode_button)
        joy = JoyMapping(
            stick_axis=j.integer("stick_axis", d.joy.stick_axis),
            invert_stick=j.flag("invert_stick", d.joy.invert_stick),
            trigger_axis=j.integer("trigger_axis", d.joy.trigger_axis),
            trigger_rest=j.number("trigger_rest", d.joy.trigger_rest),
            trigger_full=j.number("trigger_full", d.joy.trigger_full),
            mode_button=None if button == -1 else button,
        )
        j.finish()
        op = p.sub("operator", {})
        profile = op.text("profile", d.profile, choices=tuple(sorted(PROFILES)))
        ax, ay = op.point("axis", None, d.axis)
        norm = math.hypot(ax, ay)
        if not norm > 0.0:
            raise op.error("axis", [ax, ay], "a non-zero vector")
        travel = None
        if op.has("travel"):
            travel = op.quantity("travel", "m", low=0.0, strict=True)
        op.finish()
        feed: str | float = "measured"
        if p.raw("velocity_feed", "measured") != "measured":
            feed = p.quantity("velocity_feed", "s", low=0.0)
        frame_id = p.text("frame_id", d.frame_id)
        tool_frame = p.text("tool_frame", d.tool_frame)
        base_frame, part_pose = _part_in_base(p, frame_id)
        source = p.text("tool_pose_source", d.tool_pose_source, choices=POSE_SOURCES)
        if source == "tf" and (not tool_frame or tool_frame == frame_id):
            allowed = f"a TF frame other than the part frame ~frame_id = {frame_id!r}"
            raise p.error("tool_frame", tool_frame, allowed)
        twist_type, twist_frame = _twist_options(p, d.twist_type, d.twist_frame)
        sign = p.integer("force_sign", d.force_sign)
        if sign not in (1, -1):
            raise p.error("force_sign", sign, "+1 or -1")
        offset = d.sensor_to_pad
        if p.has("sensor_to_pad"):
            x, y, z = p.vector("sensor_to_pad", "m")
            offset = (x, y, z)
        settings = cls(
            rate=_positive(p, "rate", "Hz", d.rate),
            config=p.text("config", d.config),
            part=p.text("part", d.part),
            # To-surface mode needs an excess map, which the node does not read (yet): the
            # two modes that need none.
            mode=Mode(p.text("mode", d.mode.value, choices=(Mode.DEPTH.value, Mode.FORCE.value))),
            profile=profile,
            axis=(ax / norm, ay / norm),
            travel=travel,
            velocity_feed=feed,
            frame_id=frame_id,
            tool_frame=tool_frame,
            tool_pose_source=source,
            base_frame=base_frame,
            part_pose=part_pose,
            tf_window=_positive(p, "tf_window", "s", d.tf_window),
            twist_type=twist_type,
            twist_frame=twist_frame,
            force_axis=p.text("force_axis", d.force_axis, choices=FORCE_AXES),
            force_sign=sign,
            force_frame=p.text("force_frame", tool_frame),
            sensor_to_pad=offset,
            wrench_z_into_part=p.flag("wrench_z_into_part", d.wrench_z_into_part),
            topics=t,
            joy=joy,
            status_rate=_positive(p, "status_rate", "Hz", d.status_rate),
            record=p.text("record", d.record),
            master_check_period=_positive(p, "master_check_period", "s", d.master_check_period),
        )
        p.finish(ignore=TELEOP_KEYS)
        return settings


@dataclass(frozen=True, slots=True)
class PlantTopics:
    """Topic names of the plant node (``~topics/<field>``); the controller's counterparts.

    Attributes
    ----------
    twist_command : str
        In, ``geometry_msgs/TwistStamped``: commanded tool velocity, part frame.
    force_setpoint_scalar : str
        In, ``std_msgs/Float32``: force setpoint, N.
    twist : str
        Out, ``geometry_msgs/TwistStamped``: measured tool velocity, part frame.
    pose : str
        Out, ``geometry_msgs/PoseStamped``: measured tool position, part frame.
    force_measured : str
        Out, ``geometry_msgs/WrenchStamped``: the force on the part as ``wrench.force.z``, N.
    """

    # The controller's counterparts by default, so that the two nodes meet without remapping.
    twist_command: str = _CONTROLLER_TOPICS.twist_command
    force_setpoint_scalar: str = _CONTROLLER_TOPICS.force_setpoint_scalar
    twist: str = _CONTROLLER_TOPICS.twist
    pose: str = _CONTROLLER_TOPICS.pose
    force_measured: str = _CONTROLLER_TOPICS.force_measured


@dataclass(frozen=True, slots=True)
class PlantNodeSettings:
    """The simulated plant's parameters.

    Attributes
    ----------
    rate : float
        Publishing rate of the measurements, Hz (``~rate``, 200 Hz).
    plant : Plant
        The non-idealities: the preset ``~plant`` of
        :data:`teleosand.teleop.plants.PLANTS` (ideal, lag, delay, lag+delay, full;
        default lag+delay) with ``~force_bandwidth`` (Hz, or ``"none"`` for an ideal unit),
        ``~delay`` (s), ``~min_force`` (N), ``~force_noise`` (N), ``~velocity_noise`` (m/s)
        and ``~seed`` replacing its values.
    start : tuple of float
        Initial tool position, m (``~start``).
    max_speed, max_acceleration : float
        Robot limits, m/s and m/s^2 (``~max_speed``, ``~max_acceleration``).
    command_timeout : float
        Commands older than this (s) give way to zero velocity and zero force, as a robot or
        force-unit driver does when its client goes quiet (``~command_timeout``, 0.25 s).
    frame_id, tool_frame : str
        Frames stamped on the measurements (``part``, ``tool``).
    publish_tf : bool
        Also publish the tool on ``/tf`` as ``base_frame -> tool_frame`` at every tick, as an
        arm driver's robot_state_publisher does (``~publish_tf``, false). Set
        ``~topics/twist`` and ``~topics/pose`` to "" for an arm that publishes TF only.
    base_frame : str
        The simulated arm's base frame (``~base_frame``, ``base``).
    part_pose : PartPose
        Where the simulated part lies in the base frame (``~part_pose/xyz``,
        ``~part_pose/rpy``; default: on the base frame).
    twist_type, twist_frame : str
        What the velocity command is, as the controller's ``~twist_type`` and
        ``~twist_frame``: a ``TwistStamped`` in the part frame by default, or e.g. an
        unstamped ``Twist`` in the base frame, as a UR ``twist_controller`` takes it.
    topics : PlantTopics
    master_check_period : float
        s, as for the controller node.
    """

    rate: float = 200.0
    plant: Plant = PLANTS[_DEFAULT_PLANT]
    start: tuple[float, float] = (0.0, 0.0)
    max_speed: float = SimRobot.MAX_SPEED
    max_acceleration: float = SimRobot.MAX_ACCELERATION
    command_timeout: float = 0.25
    frame_id: str = "part"
    tool_frame: str = "tool"
    publish_tf: bool = False
    base_frame: str = "base"
    part_pose: PartPose = field(default_factory=PartPose)
    twist_type: str = "stamped"
    twist_frame: str = "part"
    topics: PlantTopics = field(default_factory=PlantTopics)
    master_check_period: float = 0.5

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> PlantNodeSettings:
        """Read the plant node's parameters."""
        p = Fields(params, source=ROS_SOURCE, style="ros")
        d = cls()
        topics = p.sub("topics", {})
        t = PlantTopics(
            **{name: topics.text(name, getattr(d.topics, name)) for name in _fields(d.topics)}
        )
        topics.finish()
        plant = PLANTS[p.text("plant", _DEFAULT_PLANT, choices=tuple(PLANTS))]
        changes: dict[str, Any] = {}
        if p.has("force_bandwidth"):
            none = p.raw("force_bandwidth") == "none"
            changes["force_bandwidth"] = None if none else _positive(p, "force_bandwidth", "Hz")
        for key, unit in (
            ("delay", "s"),
            ("min_force", "N"),
            ("force_noise", "N"),
            ("velocity_noise", "m/s"),
        ):
            if p.has(key):
                changes[key] = p.quantity(key, unit, low=0.0)
        if p.has("seed"):
            changes["seed"] = p.integer("seed")
        frame_id = p.text("frame_id", d.frame_id)
        base_frame, part_pose = _part_in_base(p, frame_id)
        twist_type, twist_frame = _twist_options(p, d.twist_type, d.twist_frame)
        settings = cls(
            rate=_positive(p, "rate", "Hz", d.rate),
            plant=replace(plant, **changes) if changes else plant,
            start=p.point("start", "m", d.start),
            max_speed=_positive(p, "max_speed", "m/s", d.max_speed),
            max_acceleration=_positive(p, "max_acceleration", "m/s^2", d.max_acceleration),
            command_timeout=_positive(p, "command_timeout", "s", d.command_timeout),
            frame_id=frame_id,
            tool_frame=p.text("tool_frame", d.tool_frame),
            publish_tf=p.flag("publish_tf", d.publish_tf),
            base_frame=base_frame,
            part_pose=part_pose or PartPose(),
            twist_type=twist_type,
            twist_frame=twist_frame,
            topics=t,
            master_check_period=_positive(p, "master_check_period", "s", d.master_check_period),
        )
        p.finish()
        return settings


def _part_in_base(p: Fields, frame_id: str) -> tuple[str, PartPose | None]:
    """``~base_frame`` and ``~part_pose/xyz``, ``~part_pose/rpy`` (None if neither is set)."""
    base_frame = p.text("base_frame", "base")
    if not p.has("part_pose"):
        return base_frame, None
    q = p.sub("part_pose")
    x, y, z = q.vector("xyz", "m") if q.has("xyz") else (0.0, 0.0, 0.0)
    roll, pitch, yaw = q.vector("rpy", "rad") if q.has("rpy") else (0.0, 0.0, 0.0)
    q.finish()
    if not base_frame or base_frame == frame_id:
        allowed = f"a frame other than the part frame ~frame_id = {frame_id!r}"
        raise p.error("base_frame", base_frame, allowed)
    if not frame_id:
        raise p.error("frame_id", frame_id, "a frame name: the child of ~part_pose")
    return base_frame, PartPose((x, y, z), (roll, pitch, yaw))


def _twist_options(p: Fields, twist_type: str, twist_frame: str) -> tuple[str, str]:
    """``~twist_type`` and ``~twist_frame``."""
    return (
        p.text("twist_type", twist_type, choices=TWIST_TYPES),
        p.text("twist_frame", twist_frame, choices=TWIST_FRAMES),
    )


def _fields(obj: Any) -> tuple[str, ...]:
    return tuple(obj.__dataclass_fields__)


def _positive(p: Fields, key: str, unit: str, default: float | None = None) -> float:
    return p.quantity(key, unit, default, low=0.0, strict=True)


def controller_config_from_params(
    params: Mapping[str, Any], config_file: str | Path | None = None
) -> ControllerConfig:
    """The :class:`~teleosand.control.ControllerConfig` from ROS parameters over a file.

    Parameters
    ----------
    params : mapping
        The node's private parameters; only the configuration file's keys
        (:data:`TELEOP_KEYS`) are read here.
    config_file : str or Path, optional
        A controller configuration file (:mod:`teleosand.files.controller`); a parameter
        replaces the file's value of the same key, a namespace (``~limits``) merges key by key.

    Returns
    -------
    ControllerConfig

    Notes
    -----
    The file's table and the parameters are read as one mapping by
    :func:`teleosand.files.controller.controller_config_from_mapping`, the one reader of
    these keys, so that a parameter means exactly what the same key means in a file (units,
    defaults, validation; relative detector paths are resolved against the file). An error
    names the parameter (``~limits/max_force``) and, when the value came from the file, the
    file.

    Examples
    --------
    >>> controller_config_from_params({"limits": {"max_force": 40}})
    Traceback (most recent call last):
    ...
    teleosand.errors.FieldError: ROS parameters: ~limits/max_force = 40 is not allowed: \
~limits/max_force must be a force with its unit; the unit is missing: write 40 with one, \
e.g. '40N'
    """
    under: dict[str, Any] | None = None
    under_source = None
    base = Path.cwd()
    if config_file:
        path = Path(config_file)
        under = read_toml(path, "~config", source=ROS_SOURCE)
        under_source = f"{path} (~config)"
        base = path.parent
    return controller_config_from_mapping(
        {key: params[key] for key in TELEOP_KEYS if key in params},
        source=ROS_SOURCE,
        base=base,
        style="ros",
        under=under,
        under_source=under_source,
    )


def load_part(spec: str) -> Part:
    """The part model named by ``spec``.

    Parameters
    ----------
    spec : str
        The name of a built-in scenario (``table41-partial-depth``, ...; see
        :func:`teleosand.files.scenario.builtin_names`), or the path of a TOML file: a scenario
        file, or a file holding just a scenario-style ``[part]`` table (of any kind, ``scan``
        included: its scan file relative to the TOML file).

    Returns
    -------
    Part

    Examples
    --------
    >>> load_part("table41-unconstrained-depth").label
    'curved 250 x 60 mm, k = (2, 1.33) 1/m'
    """
    if spec in builtin_names():
        return load_builtin(spec).part
    path = Path(spec)
    if not path.is_file():
        allowed = f"a built-in scenario ({', '.join(builtin_names())}) or a TOML file"
        raise FieldError("~part", spec, allowed, source=ROS_SOURCE)
    return load_part_file(path, "~part", source=ROS_SOURCE)[0]
