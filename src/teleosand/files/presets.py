"""Built-in parameter sets, read from ``presets.toml`` beside this module.

A preset is a tool and a Preston coefficient. The thesis's round orbital sanders are written
as the :class:`~teleosand.removal.Sander` fields (SI numbers); the other tools as a ``tool``
table of :mod:`teleosand.files.tool` (units written out).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

from ..errors import InvalidParameterError
from ..removal import Preston, Sander, Tool
from .reader import Fields
from .tool import describe_tool, read_tool

__all__ = [
    "DEFAULT_PRESET",
    "Preset",
    "load_preset",
    "preset_names",
    "round_orbital_preset_names",
]

DEFAULT_PRESET = "thesis-curved"
_SANDER_FIELDS = ("pad_radius", "eccentricity", "orbital_speed", "pad_modulus", "pad_thickness")


@dataclass(frozen=True, slots=True)
class Preset:
    """A named tool and Preston coefficient."""

    name: str
    description: str
    tool: Tool
    preston: Preston

    @property
    def sander(self) -> Sander:
        """The round orbital sander of this preset, for what works with a round orbital pad
        only (the round-pad law's options, the virtual environment, the experiments).

        Raises
        ------
        InvalidParameterError
            If the preset is another tool.
        """
        if not self.tool.is_round_orbital:
            raise InvalidParameterError(
                "preset",
                self.name,
                f"a round orbital sander's preset here (this one is a {describe_tool(self.tool)}"
                f"); round orbital presets: {', '.join(round_orbital_preset_names())}",
            )
        return self.tool.as_sander()


@cache
def _table() -> dict[str, Any]:
    text = resources.files(__package__).joinpath("presets.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def preset_names() -> list[str]:
    """Names of the built-in presets."""
    return sorted(_table())


def round_orbital_preset_names() -> list[str]:
    """Names of the built-in presets whose tool is a round orbital sander."""
    return [name for name in preset_names() if "tool" not in _table()[name]]


def load_preset(name: str = DEFAULT_PRESET) -> Preset:
    """The built-in preset called ``name``.

    Examples
    --------
    >>> p = load_preset("thesis-flat")
    >>> p.sander.pad_radius, p.preston.coefficient
    (0.044, 1.362e-09)
    >>> load_preset("palm-quarter-sheet").tool.shape
    RectangularPad(length=0.114, width=0.102, angle=0.0)
    """
    table = _table()
    if name not in table:
        raise InvalidParameterError("preset", name, f"one of {', '.join(preset_names())}")
    entry = table[name]
    if "tool" in entry:
        tool = read_tool(Fields(entry["tool"], source="presets.toml", path=f"{name}.tool"))
    else:
        tool = Tool.from_sander(Sander(**{k: entry[k] for k in _SANDER_FIELDS}))
    return Preset(
        name=name,
        description=str(entry.get("description", "")),
        tool=tool,
        preston=Preston(entry["preston"]),
    )
