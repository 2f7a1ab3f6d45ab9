"""Controller configuration: TOML with units written out, or the same keys as ROS parameters.

Every key is optional; what is left out keeps the default of
:class:`~teleosand.control.ControllerConfig` (the thesis's values). Dimensional values are
strings with their unit, unitless ones (``trigger_release``, ``max_overhang``,
``law_orbital_floor``, ``threshold``)
plain numbers, read by the one reader of :mod:`teleosand.files.reader`::

    preset = "thesis-curved"          # tool and Preston coefficient (any preset's tool), or a
                                      # preset file such as "fitted.toml", relative to the file
    targets = "ch6-constant"          # or a table: [targets] max_depth = "10um" ...
    width = "exact"                   # or "thesis": the law's removal-width model (round pad)
    pad_orientation = "30deg"         # a rectangular pad's length axis held on the part
    moments = "none"                  # or "measured", or "tilt" (with tilt = [...] fixed)
    tilt = ["0.5deg", "0deg"]         # a fixed tilt (about x, about y), with moments = "tilt"

    [wear]                            # the sheet dulls: depth control compensates
    floor = 0.4                       # (the table of :mod:`teleosand.files.wear`)
    volume_scale = "10cm^3"
    used = "0cm^3"

    [tool]                            # a tool of its own, in place of the preset's
    shape = "rectangle"               # (the table of :mod:`teleosand.files.tool`)
    ...

    [limits]
    min_force = "2N"
    max_force = "60N"
    slew_rate = "500N/s"
    max_slew_gap = "20ms"             # the longest tick gap the slew limit counts
    force_response = "26.5ms"         # the force unit's time constant (6 Hz), for [surface]
    trigger_release = 0.05
    max_overhang = 0.3                # share of the pad diameter allowed over the part's end
    law_orbital_floor = 0.8           # share of the nominal orbital speed the law compensates

    [watchdog]
    max_input_age = "100ms"
    max_future = "5ms"                # how far ahead any input's stamp may lie
    max_speed = "1m/s"
    max_curvature = "100/m"
    min_orbital_speed = "100rad/s"    # slower: the sander is stalling, the safe state
    max_orbital_speed = "12000rpm"

    [surface]                         # sand to the surface (Mode.SURFACE): the excess map
    excess = "map.npz"                # of `teleosand excess`, relative to the file; how far
    tolerance = "4um"                 # below the nominal surface the part may go; optional
    max_age = "30min"                 # max_age (see teleosand.files.excess)

    [stationary]
    enabled = true
    method = "cues"                   # or "thesis": the mixture on the measured speed alone
    command_lead = "250ms"            # the robot's delay behind the operator's commands
    look_ahead = "150ms"              # how long the commanded rest must last
    command_timeout = "100ms"         # an older command no longer counts (or two tick gaps)
    rest_command = "0.01mm/s"         # commanded speeds up to this are rest
    moving_speed = "10mm/s"           # a measured speed above this is motion
    velocity_tau = "20ms"             # the measured velocity's vector average
    tau = "50ms"                      # the mixture's filter (method "thesis", and fallback)
    threshold = 0.5
    detector = "my-detector.json"     # relative to the file; the package's default if absent

:func:`controller_config_from_mapping` reads these keys from any mapping: a parsed file
(:func:`parse_controller_config`, :func:`load_controller_config`) or the controller node's
ROS parameters over its ``~config`` file (:func:`teleosand.ros.controller_config_from_params`).
Unknown keys, bare numbers for quantities, malformed and inconsistent values raise
:class:`~teleosand.errors.FieldError` naming the key (``limits.max_force``, or
``~limits/max_force`` for a parameter) and where it came from.

Examples
--------
>>> cfg = parse_controller_config('[limits]\\nslew_rate = "0.2kN/s"')
>>> cfg.slew_rate, cfg.targets.max_force
(200.0, 18.5)
>>> parse_controller_config('[limits]\\nslew_rate = 200', source="c.toml")
Traceback (most recent call last):
...
teleosand.errors.FieldError: c.toml: limits.slew_rate = 200 is not allowed: limits.slew_rate \
must be a force rate with its unit; the unit is missing: write 200 with one, e.g. '200N/s'
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..control import (
    STATIONARY_METHODS,
    TRIGGER_SCALES,
    ControllerConfig,
    MotionCueDetector,
    StationaryDetector,
    TriggerScale,
)
from ..control.config import MOMENT_SOURCES
from ..errors import InvalidParameterError
from .excess import read_surface
from .presets import read_preset
from .reader import Fields, Style, parse_toml, read_text
from .tool import read_tool
from .wear import read_wear

__all__ = [
    "controller_config_from_mapping",
    "load_controller_config",
    "load_detector",
    "parse_controller_config",
]

# section -> key -> (SI unit, or None for a plain number; the ControllerConfig field)
_SECTIONS: dict[str, dict[str, tuple[str | None, str]]] = {
    "limits": {
        "min_force": ("N", "min_force"),
        "max_force": ("N", "max_force"),
        "slew_rate": ("N/s", "slew_rate"),
        "max_slew_gap": ("s", "max_slew_gap"),
        "force_response": ("s", "force_response"),
        "trigger_release": (None, "trigger_release"),
        "max_overhang": (None, "max_overhang"),
        "law_orbital_floor": (None, "law_orbital_floor"),
    },
    "watchdog": {
        "max_input_age": ("s", "max_input_age"),
        "max_future": ("s", "max_future"),
        "max_speed": ("m/s", "max_speed"),
        "max_curvature": ("1/m", "max_curvature"),
        "min_orbital_speed": ("rad/s", "min_orbital_speed"),
        "max_orbital_speed": ("rad/s", "max_orbital_speed"),
    },
    "stationary": {
        "tau": ("s", "stationary_tau"),
        "threshold": (None, "stationary_threshold"),
    },
}
# ControllerConfig's names in its own errors -> (section or "", key) in the file.
_FIELDS: dict[str, tuple[str, str]] = {
    **{f: (section, key) for section, keys in _SECTIONS.items() for key, (_, f) in keys.items()},
    "targets.max_depth": ("targets", "max_depth"),
    "targets.max_force": ("targets", "max_force"),
    "width": ("", "width"),
    "tool": ("", "preset"),
    "pad_orientation": ("", "pad_orientation"),
    "moments": ("", "moments"),
    "tilt": ("", "tilt"),
    "tilt.tilt_x": ("", "tilt"),
    "tilt.tilt_y": ("", "tilt"),
    "wear": ("wear", "model"),
    "paper_used": ("wear", "used"),
    "detector": ("stationary", "detector"),
    "surface": ("surface", "excess"),
    "stationary_method": ("stationary", "method"),
    "cues.command_lead": ("stationary", "command_lead"),
    "cues.look_ahead": ("stationary", "look_ahead"),
    "cues.command_timeout": ("stationary", "command_timeout"),
    "cues.rest_command": ("stationary", "rest_command"),
    "cues.moving_speed": ("stationary", "moving_speed"),
    "cues.velocity_tau": ("stationary", "velocity_tau"),
}
# [stationary] keys of the MotionCueDetector -> (SI unit, its field)
_CUES: dict[str, tuple[str, str]] = {
    "command_lead": ("s", "command_lead"),
    "look_ahead": ("s", "look_ahead"),
    "command_timeout": ("s", "command_timeout"),
    "rest_command": ("m/s", "rest_command"),
    "moving_speed": ("m/s", "moving_speed"),
    "velocity_tau": ("s", "velocity_tau"),
}


def controller_config_from_mapping(
    data: Mapping[str, Any],
    *,
    source: str | None = None,
    base: Path | None = None,
    style: Style = "toml",
    under: Mapping[str, Any] | None = None,
    under_source: str | None = None,
) -> ControllerConfig:
    """A :class:`ControllerConfig` from the configuration's keys in a mapping.

    Parameters
    ----------
    data : mapping
        The keys of the module's docstring: a parsed TOML file, or ROS parameters.
    source : str, optional
        Where ``data`` came from (a file name, ``"ROS parameters"``), named in errors.
    base : Path, optional
        The folder that a relative ``stationary.detector`` path starts from.
    style : {"toml", "ros"}
        How errors name a key: ``limits.max_force`` or ``~limits/max_force``.
    under : mapping, optional
        Keys that ``data`` overrides (a ROS node's ``~config`` file): a value of ``data``
        replaces the same key's here, a table merges key by key.
    under_source : str, optional
        Where ``under`` came from, named in errors about its values.

    Returns
    -------
    ControllerConfig

    Examples
    --------
    >>> cfg = controller_config_from_mapping(
    ...     {"limits": {"max_force": "40N"}}, under={"limits": {"min_force": "2N"}})
    >>> cfg.min_force, cfg.max_force
    (2.0, 40.0)
    """
    layers = [(data, source)] + ([] if under is None else [(under, under_source)])
    return _read(Fields.layered(layers, style=style), base)


def _read(top: Fields, base: Path | None) -> ControllerConfig:
    preset = read_preset(top, base=base)
    kwargs: dict[str, Any] = {}
    tables: dict[str, Fields] = {"": top}
    targets = top.raw("targets", None)
    if isinstance(targets, str):
        kwargs["targets"] = TRIGGER_SCALES[top.text("targets", choices=tuple(TRIGGER_SCALES))]
    elif isinstance(targets, Mapping):
        t = tables["targets"] = top.sub("targets")
        default = TRIGGER_SCALES["ch6-constant"]
        kwargs["targets"] = TriggerScale(
            t.quantity("max_depth", "m", default.max_depth, low=0.0, strict=True),
            t.quantity("max_force", "N", default.max_force, low=0.0, strict=True),
        )
    elif targets is not None:
        allowed = f"a name (one of {', '.join(map(repr, TRIGGER_SCALES))}) or a table"
        raise top.error("targets", targets, allowed)
    if top.has("width"):
        kwargs["width"] = top.text("width", choices=("exact", "thesis"))
    tool = preset.tool
    if top.has("tool"):
        tool = read_tool(top.sub("tool"))
    if top.has("pad_orientation"):
        kwargs["pad_orientation"] = top.quantity("pad_orientation", "rad")
    if top.has("moments"):
        kwargs["moments"] = top.text("moments", choices=MOMENT_SOURCES)
    if top.has("tilt"):
        kwargs["tilt"] = top.point("tilt", "rad")
    if top.has("wear"):
        tables["wear"] = top.sub("wear")
        kwargs["wear"], kwargs["paper_used"] = read_wear(tables["wear"])
    if top.has("surface"):
        tables["surface"] = top.sub("surface")
        kwargs["surface"] = read_surface(tables["surface"], base)
    for section, keys in _SECTIONS.items():
        t = tables[section] = top.sub(section, {})
        for key, (unit, name) in keys.items():
            if t.has(key):
                kwargs[name] = t.number(key) if unit is None else t.quantity(key, unit)
    stationary = tables["stationary"]
    if not stationary.flag("enabled", True):
        stationary.raw("detector", None)  # allowed, and unused
        kwargs["detector"] = None
    elif stationary.has("detector"):
        path = Path(stationary.text("detector"))
        if not path.is_absolute() and base is not None:
            path = base / path
        try:
            kwargs["detector"] = load_detector(path)
        except InvalidParameterError as err:
            raise stationary.error("detector", str(path), err.allowed) from None
    if stationary.has("method"):
        kwargs["stationary_method"] = stationary.text("method", choices=STATIONARY_METHODS)
    cues = {f: stationary.quantity(k, unit) for k, (unit, f) in _CUES.items() if stationary.has(k)}
    for t in tables.values():
        t.finish()
    try:
        if cues:
            kwargs["cues"] = MotionCueDetector(**cues)
        return ControllerConfig(tool, preset.preston, **kwargs)
    except InvalidParameterError as err:  # a value the configuration refuses: name its key
        section, key = _FIELDS.get(err.name, ("", err.name))
        t = tables.get(section, top)
        if section == "targets" and "targets" not in tables:
            t, key = top, "targets"  # a named trigger scale
        raise t.error(key, t.raw(key, err.value), err.allowed) from None


def parse_controller_config(
    text: str, *, base: Path | None = None, source: str | None = None
) -> ControllerConfig:
    """A :class:`ControllerConfig` from TOML ``text``.

    ``base`` resolves a relative detector path; ``source`` names the file in errors.
    """
    data = parse_toml(text, "config", source=source)
    return controller_config_from_mapping(data, source=source, base=base)


def load_controller_config(path: str | Path) -> ControllerConfig:
    """Read a controller configuration file (see the module's docstring)."""
    p = Path(path)
    return parse_controller_config(read_text(p, "config"), base=p.parent, source=str(p))


def load_detector(path: str | Path) -> StationaryDetector:
    """Read a detector JSON written by ``teleosand fit-stationary``."""
    return StationaryDetector.from_json(read_text(path, "detector"))
