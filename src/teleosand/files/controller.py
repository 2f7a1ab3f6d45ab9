"""Controller configuration files: TOML with units written out, parsed at this edge.

Every key is optional; what is left out keeps the default of
:class:`~teleosand.control.ControllerConfig` (the thesis's values). Quantities are strings
with units, parsed by :func:`teleosand.files.units.parse_quantity`::

    preset = "thesis-curved"          # sander and Preston coefficient
    targets = "ch6-constant"          # or a table: [targets] max_depth = "10um" ...

    [limits]
    min_force = "2N"
    max_force = "60N"
    slew_rate = "500N/s"
    trigger_release = 0.05

    [watchdog]
    max_input_age = "100ms"
    max_future = "5ms"
    max_speed = "1m/s"
    max_curvature = "100/m"
    max_orbital_speed = "12000rpm"

    [stationary]
    enabled = true
    tau = "50ms"
    threshold = 0.5
    detector = "my-detector.json"     # relative to the file; the package's default if absent

Unknown keys and malformed values raise :class:`~teleosand.removal.InvalidParameterError`
naming the key.

Examples
--------
>>> cfg = parse_controller_config('[limits]\\nslew_rate = "0.2kN/s"')
>>> cfg.slew_rate, cfg.targets.max_force
(200.0, 18.5)
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from ..control import TRIGGER_SCALES, ControllerConfig, StationaryDetector, TriggerScale
from ..errors import InvalidParameterError
from .presets import DEFAULT_PRESET, load_preset
from .units import parse_quantity

__all__ = ["load_controller_config", "parse_controller_config"]

_SECTIONS: dict[str, dict[str, str | None]] = {
    "limits": {
        "min_force": "N",
        "max_force": "N",
        "slew_rate": "N/s",
        "trigger_release": None,
    },
    "watchdog": {
        "max_input_age": "s",
        "max_future": "s",
        "max_speed": "m/s",
        "max_curvature": "1/m",
        "max_orbital_speed": "rad/s",
    },
    "stationary": {"enabled": None, "tau": "s", "threshold": None, "detector": None},
}
_TOP = {"preset", "targets", "width", *_SECTIONS}


def _unknown(where: str, keys: Any, allowed: Any) -> None:
    extra = sorted(set(keys) - set(allowed))
    if extra:
        raise InvalidParameterError(
            f"{where}{extra[0]}", "(unknown key)", f"one of {', '.join(sorted(allowed))}"
        )


def _number(name: str, value: Any, unit: str | None) -> float:
    if isinstance(value, bool):
        raise InvalidParameterError(name, value, "a number")
    if unit is None:
        if not isinstance(value, int | float):
            raise InvalidParameterError(name, value, "a plain number")
        return float(value)
    if not isinstance(value, str | int | float):
        raise InvalidParameterError(name, value, f"a quantity in {unit}, e.g. '1{unit}'")
    return parse_quantity(value, unit, name=name)


def parse_controller_config(text: str, *, base: Path | None = None) -> ControllerConfig:
    """A :class:`ControllerConfig` from TOML ``text``; ``base`` resolves relative paths."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InvalidParameterError("config", "(TOML)", f"valid TOML ({err})") from None
    _unknown("", data, _TOP)
    preset = load_preset(str(data.get("preset", DEFAULT_PRESET)))
    kwargs: dict[str, Any] = {}

    targets = data.get("targets")
    if isinstance(targets, str):
        if targets not in TRIGGER_SCALES:
            raise InvalidParameterError("targets", targets, f"one of {', '.join(TRIGGER_SCALES)}")
        kwargs["targets"] = TRIGGER_SCALES[targets]
    elif isinstance(targets, dict):
        _unknown("targets.", targets, ("max_depth", "max_force"))
        default = TRIGGER_SCALES["ch6-constant"]
        kwargs["targets"] = TriggerScale(
            _number("targets.max_depth", targets.get("max_depth", default.max_depth), "m"),
            _number("targets.max_force", targets.get("max_force", default.max_force), "N"),
        )
    elif targets is not None:
        raise InvalidParameterError("targets", targets, "a preset name or a table")

    if "width" in data:
        kwargs["width"] = data["width"]
    for section, keys in _SECTIONS.items():
        table = data.get(section, {})
        if not isinstance(table, dict):
            raise InvalidParameterError(section, table, "a table")
        _unknown(f"{section}.", table, keys)
        for key, unit in keys.items():
            if key not in table or (section == "stationary" and key in ("enabled", "detector")):
                continue
            field = {"tau": "stationary_tau", "threshold": "stationary_threshold"}.get(key, key)
            kwargs[field] = _number(f"{section}.{key}", table[key], unit)
    stationary = data.get("stationary", {})
    enabled = stationary.get("enabled", True)
    if not isinstance(enabled, bool):
        raise InvalidParameterError("stationary.enabled", enabled, "true or false")
    if not enabled:
        kwargs["detector"] = None
    elif "detector" in stationary:
        path = Path(str(stationary["detector"]))
        if not path.is_absolute() and base is not None:
            path = base / path
        kwargs["detector"] = load_detector(path)
    return ControllerConfig(preset.sander, preset.preston, **kwargs)


def load_controller_config(path: str | Path) -> ControllerConfig:
    """Read a controller configuration file (see the module's docstring)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise InvalidParameterError("config", str(p), f"a readable file ({err.strerror})") from None
    return parse_controller_config(text, base=p.parent)


def load_detector(path: str | Path) -> StationaryDetector:
    """Read a detector JSON written by ``teleosand fit-stationary``."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise InvalidParameterError(
            "detector", str(p), f"a readable file ({err.strerror})"
        ) from None
    return StationaryDetector.from_json(text)
