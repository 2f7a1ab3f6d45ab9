"""Built-in parameter sets, read from ``presets.toml`` beside this module."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

from ..errors import InvalidParameterError
from ..removal import Preston, Sander

__all__ = ["DEFAULT_PRESET", "Preset", "load_preset", "preset_names"]

DEFAULT_PRESET = "thesis-curved"
_SANDER_FIELDS = ("pad_radius", "eccentricity", "orbital_speed", "pad_modulus", "pad_thickness")


@dataclass(frozen=True, slots=True)
class Preset:
    """A named sander and Preston coefficient."""

    name: str
    description: str
    sander: Sander
    preston: Preston


@cache
def _table() -> dict[str, Any]:
    text = resources.files(__package__).joinpath("presets.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def preset_names() -> list[str]:
    """Names of the built-in presets."""
    return sorted(_table())


def load_preset(name: str = DEFAULT_PRESET) -> Preset:
    """The built-in preset called ``name``.

    Examples
    --------
    >>> p = load_preset("thesis-flat")
    >>> p.sander.pad_radius, p.preston.coefficient
    (0.044, 1.362e-09)
    """
    table = _table()
    if name not in table:
        raise InvalidParameterError("preset", name, f"one of {', '.join(preset_names())}")
    entry = table[name]
    return Preset(
        name=name,
        description=str(entry.get("description", "")),
        sander=Sander(**{k: entry[k] for k in _SANDER_FIELDS}),
        preston=Preston(entry["preston"]),
    )
