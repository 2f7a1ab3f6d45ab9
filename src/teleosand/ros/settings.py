"""The nodes' ROS parameters, read into frozen settings at this edge (SI inside).

Both nodes read their private namespace (``~``) once at start-up. Quantities are written as
in the project's TOML files, a string with its unit (``"500Hz"``, ``"100ms"``, ``"18.5N"``), or
as a bare number in SI units. Unknown keys raise
:class:`~teleosand.removal.InvalidParameterError` naming the parameter, so that a misspelt
``~watchdog/max_imput_age`` does not silently leave the default in place.

The controller node's parameters are the keys of the controller configuration file
(:mod:`teleosand.files.controller`) under the same names — ``~preset``, ``~targets``,
``~width``, ``~limits/...``, ``~watchdog/...``, ``~stationary/...`` — over an optional file
``~config``, plus the node's own (see :class:`ControllerNodeSettings`).

Examples
--------
>>> s = ControllerNodeSettings.from_params({"rate": "500Hz", "topics": {"joy": "/gamepad"}})
>>> s.rate, s.topics.joy, s.topics.force_setpoint
(500.0, '/gamepad', 'force_setpoint')
>>> cfg = controller_config_from_params({"limits": {"max_force": "40N"}, "rate": 100})
>>> cfg.max_force, cfg.max_input_age
(40.0, 0.1)
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..control import PROFILES, ControllerConfig, Mode
from ..errors import FieldError, InvalidParameterError
from ..files.controller import parse_controller_config
from ..files.scenario import builtin_names, load_builtin, load_scenario, parse_part
from ..files.units import parse_quantity
from ..parts import Part
from ..teleop.plants import PLANTS, Plant
from .joy import JoyMapping

__all__ = [
    "TELEOP_KEYS",
    "ControllerNodeSettings",
    "ControllerTopics",
    "PlantNodeSettings",
    "PlantTopics",
    "controller_config_from_params",
    "load_part",
]

#: Top-level keys of the controller configuration file, read by :mod:`teleosand.files.controller`.
TELEOP_KEYS = ("preset", "targets", "width", "limits", "watchdog", "stationary")

# The simulated plant of a ROS loop without hardware: the thesis's lag and delay (App. A).
_DEFAULT_PLANT = "lag+delay"


class _Params:
    """A parameter namespace being read: tracks the keys used so that leftovers are errors."""

    def __init__(self, data: Mapping[str, Any], prefix: str = "~") -> None:
        if not isinstance(data, Mapping):
            raise InvalidParameterError(prefix.rstrip("/") or "~", data, "a namespace (dict)")
        self.data = data
        self.prefix = prefix
        self.used: set[str] = set()

    def name(self, key: str) -> str:
        return f"{self.prefix}{key}"

    def raw(self, key: str, default: Any) -> Any:
        self.used.add(key)
        return self.data.get(key, default)

    def quantity(self, key: str, unit: str, default: float) -> float:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, str | int | float):
            raise InvalidParameterError(self.name(key), value, f"a quantity in {unit}")
        x = parse_quantity(value, unit, name=self.name(key))
        if not math.isfinite(x):
            raise InvalidParameterError(self.name(key), value, f"finite, in {unit}")
        return x

    def positive(self, key: str, unit: str, default: float, *, zero: bool = False) -> float:
        x = self.quantity(key, unit, default)
        if x < 0.0 or (x == 0.0 and not zero):
            raise InvalidParameterError(self.name(key), x, f"{'>=' if zero else '>'} 0 {unit}")
        return x

    def text(self, key: str, default: str, choices: tuple[str, ...] = ()) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str) or (choices and value not in choices):
            allowed = f"one of {', '.join(choices)}" if choices else "a string"
            raise InvalidParameterError(self.name(key), value, allowed)
        return value

    def integer(self, key: str, default: int) -> int:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise InvalidParameterError(self.name(key), value, "a whole number")
        return value

    def flag(self, key: str, default: bool) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise InvalidParameterError(self.name(key), value, "true or false")
        return value

    def pair(self, key: str, unit: str | None, default: tuple[float, float]) -> tuple[float, float]:
        """Two quantities in ``unit``, or two plain numbers if ``unit`` is None."""
        value = self.raw(key, list(default))
        if not isinstance(value, list | tuple) or len(value) != 2:
            allowed = "a pair [x, y]" + (f" in {unit}" if unit else " of numbers")
            raise InvalidParameterError(self.name(key), value, allowed)
        sub = _Params({"x": value[0], "y": value[1]}, self.name(key) + "/")
        if unit is None:
            return _plain(sub, "x", 0.0), _plain(sub, "y", 0.0)
        return sub.quantity("x", unit, 0.0), sub.quantity("y", unit, 0.0)

    def table(self, key: str) -> _Params:
        return _Params(self.raw(key, {}), self.name(key) + "/")

    def finish(self, ignore: tuple[str, ...] = ()) -> None:
        unknown = sorted(set(self.data) - self.used - set(ignore))
        if unknown:
            known = ", ".join(sorted(self.used | set(ignore)))
            raise InvalidParameterError(
                self.name(unknown[0]), self.data[unknown[0]], f"absent: known keys are {known}"
            )


@dataclass(frozen=True, slots=True)
class ControllerTopics:
    """Topic names of the controller node (``~topics/<field>``); relative to its namespace.

    An empty name for ``pose``, ``orbital_speed`` or ``force_measured`` leaves that input out.

    Attributes
    ----------
    joy : str
        In, ``sensor_msgs/Joy``: the operator's gamepad.
    twist : str
        In, ``geometry_msgs/TwistStamped``: the measured tool velocity in the part frame.
    pose : str
        In, ``geometry_msgs/PoseStamped``: the measured tool position in the part frame;
        without it the curvature is the part's at the origin (right for constant curvature).
    orbital_speed : str
        In, ``std_msgs/Float64``: the measured orbital speed, rad/s; off by default. Once
        configured it is a required input, stamped on arrival (it has no header).
    force_measured : str
        In, ``geometry_msgs/WrenchStamped``: the force unit's measurement (logged only).
    force_setpoint : str
        Out, ``geometry_msgs/WrenchStamped``: the setpoint as ``wrench.force.z``, N.
    force_setpoint_scalar : str
        Out, ``std_msgs/Float32``: the same setpoint, N, as scalar force-unit drivers take it.
    twist_command : str
        Out, ``geometry_msgs/TwistStamped``: the commanded tool velocity, part frame.
    status : str
        Out, ``std_msgs/String``: JSON, see :mod:`teleosand.ros.status`.
    """

    joy: str = "joy"
    twist: str = "tool_twist"
    pose: str = "tool_pose"
    orbital_speed: str = ""
    force_measured: str = "force_measured"
    force_setpoint: str = "force_setpoint"
    force_setpoint_scalar: str = "force_setpoint_scalar"
    twist_command: str = "tool_twist_cmd"
    status: str = "status"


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
        The part frame: stamped on the twist command, and required of the measured twist and
        pose unless they leave it empty (``~frame_id``, default ``part``).
    tool_frame : str
        Frame of the wrench setpoint (``~tool_frame``, default ``tool``).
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
    topics: ControllerTopics = field(default_factory=ControllerTopics)
    joy: JoyMapping = field(default_factory=JoyMapping)
    status_rate: float = 10.0
    record: str = ""
    master_check_period: float = 0.5

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> ControllerNodeSettings:
        """Read the node's parameters; the controller configuration's keys are skipped."""
        p = _Params(params)
        d = cls()
        topics = p.table("topics")
        t = ControllerTopics(
            **{name: topics.text(name, getattr(d.topics, name)) for name in _fields(d.topics)}
        )
        topics.finish()
        j = p.table("joy")
        button = j.integer("mode_button", -1 if d.joy.mode_button is None else d.joy.mode_button)
        joy = JoyMapping(
            stick_axis=j.integer("stick_axis", d.joy.stick_axis),
            invert_stick=j.flag("invert_stick", d.joy.invert_stick),
            trigger_axis=j.integer("trigger_axis", d.joy.trigger_axis),
            trigger_rest=_plain(j, "trigger_rest", d.joy.trigger_rest),
            trigger_full=_plain(j, "trigger_full", d.joy.trigger_full),
            mode_button=None if button == -1 else button,
        )
        j.finish()
        op = p.table("operator")
        profile = op.text("profile", d.profile, tuple(sorted(PROFILES)))
        ax, ay = op.pair("axis", None, d.axis)
        norm = math.hypot(ax, ay)
        if not norm > 0.0:
            raise InvalidParameterError("~operator/axis", [ax, ay], "a non-zero vector")
        travel = None
        if "travel" in op.data:
            travel = op.positive("travel", "m", 0.0)
        op.finish()
        feed_raw = p.raw("velocity_feed", "measured")
        feed: str | float = "measured"
        if feed_raw != "measured":
            feed = p.positive("velocity_feed", "s", 0.0, zero=True)
        settings = cls(
            rate=p.positive("rate", "Hz", d.rate),
            config=p.text("config", d.config),
            part=p.text("part", d.part),
            mode=Mode(p.text("mode", d.mode.value, tuple(m.value for m in Mode))),
            profile=profile,
            axis=(ax / norm, ay / norm),
            travel=travel,
            velocity_feed=feed,
            frame_id=p.text("frame_id", d.frame_id),
            tool_frame=p.text("tool_frame", d.tool_frame),
            topics=t,
            joy=joy,
            status_rate=p.positive("status_rate", "Hz", d.status_rate),
            record=p.text("record", d.record),
            master_check_period=p.positive("master_check_period", "s", d.master_check_period),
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

    twist_command: str = "tool_twist_cmd"
    force_setpoint_scalar: str = "force_setpoint_scalar"
    twist: str = "tool_twist"
    pose: str = "tool_pose"
    force_measured: str = "force_measured"


@dataclass(frozen=True, slots=True)
class PlantNodeSettings:
    """The simulated plant's parameters.

    Attributes
    ----------
    rate : float
        Publishing rate of the measurements, Hz (``~rate``, 200 Hz).
    plant : Plant
        The non-idealities: the preset ``~plant`` of
        :data:`teleosand.teleop.run.PLANTS` (ideal, lag, delay, lag+delay, full;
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
    topics : PlantTopics
    master_check_period : float
        s, as for the controller node.
    """

    rate: float = 200.0
    plant: Plant = PLANTS[_DEFAULT_PLANT]
    start: tuple[float, float] = (0.0, 0.0)
    max_speed: float = 0.5
    max_acceleration: float = 2.0
    command_timeout: float = 0.25
    frame_id: str = "part"
    tool_frame: str = "tool"
    topics: PlantTopics = field(default_factory=PlantTopics)
    master_check_period: float = 0.5

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> PlantNodeSettings:
        """Read the plant node's parameters."""
        p = _Params(params)
        d = cls()
        topics = p.table("topics")
        t = PlantTopics(
            **{name: topics.text(name, getattr(d.topics, name)) for name in _fields(d.topics)}
        )
        topics.finish()
        plant = PLANTS[p.text("plant", _DEFAULT_PLANT, tuple(PLANTS))]
        changes: dict[str, Any] = {}
        if "force_bandwidth" in p.data:
            none = p.raw("force_bandwidth", None) == "none"
            changes["force_bandwidth"] = None if none else p.positive("force_bandwidth", "Hz", 6)
        for key, unit in (
            ("delay", "s"),
            ("min_force", "N"),
            ("force_noise", "N"),
            ("velocity_noise", "m/s"),
        ):
            if key in p.data:
                changes[key] = p.positive(key, unit, 0.0, zero=True)
        if "seed" in p.data:
            changes["seed"] = p.integer("seed", 0)
        settings = cls(
            rate=p.positive("rate", "Hz", d.rate),
            plant=replace(plant, **changes) if changes else plant,
            start=p.pair("start", "m", d.start),
            max_speed=p.positive("max_speed", "m/s", d.max_speed),
            max_acceleration=p.positive("max_acceleration", "m/s^2", d.max_acceleration),
            command_timeout=p.positive("command_timeout", "s", d.command_timeout),
            frame_id=p.text("frame_id", d.frame_id),
            tool_frame=p.text("tool_frame", d.tool_frame),
            topics=t,
            master_check_period=p.positive("master_check_period", "s", d.master_check_period),
        )
        p.finish()
        return settings


def _fields(obj: Any) -> tuple[str, ...]:
    return tuple(obj.__dataclass_fields__)


def _plain(p: _Params, key: str, default: float) -> float:
    value = p.raw(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InvalidParameterError(p.name(key), value, "a finite number")
    return float(value)


def _toml_value(value: Any, name: str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value) if math.isfinite(value) else ("nan" if value != value else "inf")
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string with ASCII escapes is a TOML basic string
    raise InvalidParameterError(name, value, "a number, a string or true/false")


def _to_toml(data: Mapping[str, Any]) -> str:
    """TOML text of a mapping of scalars and one level of tables (the config's shape)."""
    lines: list[str] = []
    tables: list[tuple[str, Mapping[str, Any]]] = []
    for key, value in data.items():
        if isinstance(value, Mapping):
            tables.append((key, value))
        else:
            lines.append(f"{json.dumps(key)} = {_toml_value(value, f'~{key}')}")
    for key, table in tables:
        lines.append(f"[{json.dumps(key)}]")
        for sub, value in table.items():
            if isinstance(value, Mapping):
                raise InvalidParameterError(f"~{key}/{sub}", value, "a value, not a namespace")
            lines.append(f"{json.dumps(sub)} = {_toml_value(value, f'~{key}/{sub}')}")
    return "\n".join(lines) + "\n"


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
    The merged keys go through :func:`teleosand.files.controller.parse_controller_config`, the
    one parser of these files, so a parameter means exactly what the same key means in a file
    (units, defaults, validation, relative detector paths resolved against the file).
    """
    data: dict[str, Any] = {}
    base = Path.cwd()
    if config_file:
        path = Path(config_file)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except OSError as err:
            raise InvalidParameterError(
                "~config", str(path), f"a readable file ({err.strerror})"
            ) from None
        except tomllib.TOMLDecodeError as err:
            raise InvalidParameterError("~config", str(path), f"valid TOML ({err})") from None
        base = path.parent
    for key in TELEOP_KEYS:
        if key not in params:
            continue
        value = params[key]
        if isinstance(value, Mapping) and isinstance(data.get(key), Mapping):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    try:
        return parse_controller_config(_to_toml(data), base=base)
    except InvalidParameterError as err:
        # Name the key as a ROS parameter; with a file, it may have come from either.
        name = "~" + err.name.replace(".", "/")
        if config_file:
            name = f"{name} (or {err.name} in {config_file})"
        raise InvalidParameterError(name, err.value, err.allowed) from None


def load_part(spec: str) -> Part:
    """The part model named by ``spec``.

    Parameters
    ----------
    spec : str
        The name of a built-in scenario (``table41-partial-depth``, ...; see
        :func:`teleosand.files.scenario.builtin_names`), or the path of a TOML file: a scenario
        file, or a file holding just a scenario-style ``[part]`` table.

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
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise InvalidParameterError(
            "~part",
            spec,
            f"a built-in scenario ({', '.join(builtin_names())}) or a readable TOML file "
            f"({err.strerror})",
        ) from None
    except tomllib.TOMLDecodeError as err:
        raise InvalidParameterError("~part", spec, f"valid TOML ({err})") from None
    if "trajectory" in data:
        return load_scenario(path).part
    extra = sorted(set(data) - {"part"})
    if "part" not in data or extra:
        raise InvalidParameterError(
            "~part", spec, "a scenario file or a file with only a [part] table"
        )
    try:
        return parse_part(data["part"], source=str(path))
    except FieldError:
        raise
    except InvalidParameterError as err:
        raise FieldError(err.name, err.value, err.allowed, source=str(path)) from None
