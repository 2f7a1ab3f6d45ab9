"""Parameter sets: the built-in ones of ``presets.toml`` beside this module, and preset files.

A preset is a tool and a Preston coefficient. The thesis's round orbital sanders are written
as the :class:`~teleosand.removal.Sander` fields (SI numbers); the other tools as a ``tool``
table of :mod:`teleosand.files.tool` (units written out).

**A preset file** is a TOML file holding the fields of one ``presets.toml`` entry at its top
level (``description``, ``preston`` and the sander fields or a ``[tool]`` table); its name is
the file's stem. :func:`load_preset` takes a built-in name or the path of such a file (a name
ending in ``.toml``, or one with a folder in it), so every option and field that names a
preset accepts a file, such as the one ``teleosand calibrate --out`` writes
(:func:`write_preset`)::

    # Preston coefficient fitted by teleosand calibrate
    description = "k_p fitted to 4 coupons: 95 % interval [1.31e-09, 1.42e-09] m s^2/kg"
    preston = 1.362e-09

    [tool]
    shape = "round"
    diameter = "0.057m"
    kind = "orbital"
    eccentricity = "0.0047m"
    orbital_speed = "350.0rad/s"
    pad_modulus = "672000.0Pa"
    pad_thickness = "0.009m"
"""

from __future__ import annotations

import difflib
import json
import math
import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import FieldError, InvalidParameterError
from ..removal import (
    BeltMotion,
    OrbitalMotion,
    Preston,
    RectangularPad,
    RotaryMotion,
    RoundPad,
    Sander,
    Tool,
)
from .reader import Fields, read_toml
from .tool import describe_tool, read_tool

__all__ = [
    "DEFAULT_PRESET",
    "Preset",
    "is_preset_file",
    "load_preset",
    "preset_names",
    "preset_text",
    "read_preset",
    "round_orbital_preset_names",
    "tool_table",
    "write_preset",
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


def is_preset_file(name: str) -> bool:
    """Whether ``name`` names a preset file rather than a built-in preset: it ends in
    ``.toml`` or has a folder in it (built-in names have neither).

    Examples
    --------
    >>> is_preset_file("thesis-flat"), is_preset_file("out/fitted.toml")
    (False, True)
    """
    return name.endswith(".toml") or "/" in name or "\\" in name


def load_preset(name: str | Path = DEFAULT_PRESET, *, base: Path | None = None) -> Preset:
    """The built-in preset called ``name``, or the preset file at the path ``name``.

    Parameters
    ----------
    name : str or Path
        A built-in name (:func:`preset_names`), or the path of a preset file (see the
        module's description): a :class:`~pathlib.Path`, or a string ending in ``.toml`` or
        with a folder in it.
    base : Path, optional
        The folder a relative path starts from (a scenario's folder); the working
        directory if None.

    Raises
    ------
    InvalidParameterError
        For a name that is neither a built-in preset nor a preset file's path.
    FieldError
        For a preset file that is missing, unreadable or not TOML, or whose fields are
        missing, unknown or ill-formed (naming the field and the file).

    Examples
    --------
    >>> p = load_preset("thesis-flat")
    >>> p.sander.pad_radius, p.preston.coefficient
    (0.044, 1.362e-09)
    >>> load_preset("palm-quarter-sheet").tool.shape
    RectangularPad(length=0.114, width=0.102, angle=0.0)

    A preset file, such as one :func:`write_preset` wrote:

    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> fitted = Preset("fitted", "k_p from 4 coupons", load_preset("thesis-curved").tool,
    ...                 Preston(1.4e-9))
    >>> write_preset(folder / "fitted.toml", fitted)
    >>> p = load_preset("fitted.toml", base=folder)
    >>> p.name, p.preston.coefficient, p.sander.pad_modulus
    ('fitted', 1.4e-09, 672000.0)
    """
    if isinstance(name, Path) or (name not in _table() and is_preset_file(name)):
        path = Path(name)
        if base is not None and not path.is_absolute():
            path = base / path
        return _preset_from_file(path)
    table = _table()
    if name not in table:
        raise InvalidParameterError(
            "preset",
            name,
            f"one of {', '.join(preset_names())}, or the path of a preset file (.toml)",
        )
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


def read_preset(
    fields: Fields,
    key: str = "preset",
    default: str | None = DEFAULT_PRESET,
    *,
    base: Path | None = None,
    round_orbital: bool = False,
) -> Preset:
    """The preset that field ``key`` of ``fields`` names: a built-in name or a preset file's
    path relative to ``base`` (the folder of the file that names it), read by
    :func:`load_preset`, so that every file naming a preset takes the same values.

    Parameters
    ----------
    fields : Fields
        The table holding the field.
    key : str
        The field's key.
    default : str or None
        The preset when the field is absent; None makes the field required.
    base : Path, optional
        The folder a relative path starts from; the working directory if None.
    round_orbital : bool
        Whether only a round orbital sander's preset is allowed (the virtual pad is round).

    Raises
    ------
    FieldError
        Naming the field and its file for a name that is neither a built-in preset (the near
        one suggested) nor a preset file's path, a file that cannot be read (its own error
        prefixed by where it was named), or, with ``round_orbital``, another tool.

    Examples
    --------
    >>> read_preset(Fields({"preset": "thesis-flat"})).sander.pad_radius
    0.044
    >>> read_preset(Fields({"preset": "thesis-flt"}, source="c.toml"))
    Traceback (most recent call last):
    ...
    teleosand.errors.FieldError: c.toml: preset = 'thesis-flt' is not allowed: preset must be \
one of 'belt-75', 'palm-quarter-sheet', 'rotary-polisher-125', 'thesis-curved', 'thesis-flat', \
or a preset file (.toml) (did you mean 'thesis-flat'?)
    """
    names = round_orbital_preset_names() if round_orbital else preset_names()
    choice = fields.text(key) if default is None else fields.text(key, default)
    if choice not in _table() and not is_preset_file(choice):
        near = difflib.get_close_matches(choice, names, n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        allowed = f"one of {', '.join(map(repr, names))}, or a preset file (.toml)"
        raise fields.error(key, choice, allowed + hint)
    try:
        preset = load_preset(choice, base=base)
    except FieldError as err:  # the file's own error, and where it was named
        source = fields.source_of(key)
        if err.source is None:  # the file itself: missing or unreadable
            raise FieldError(fields.name(key), err.value, err.allowed, source=source) from None
        where = f"{source}: {fields.name(key)}: " if source else f"{fields.name(key)}: "
        raise FieldError(err.name, err.value, err.allowed, source=f"{where}{err.source}") from None
    if round_orbital and not preset.tool.is_round_orbital:
        raise fields.error(
            key, choice, f"a round orbital sander's preset (this one is a "
            f"{describe_tool(preset.tool)}): one of {', '.join(names)}, or such a preset file",
        )  # fmt: skip
    return preset


def _preset_from_file(path: Path) -> Preset:
    """The preset of the file ``path``: one ``presets.toml`` entry's fields at the top level."""
    top = Fields(read_toml(path, "preset"), source=str(path))
    try:
        description = top.text("description", "")
        preston = Preston(top.number("preston", low=0.0, strict=True))
        sander_keys = [k for k in _SANDER_FIELDS if top.has(k)]
        if top.has("tool"):
            if sander_keys:
                raise top.error(
                    sander_keys[0], top.raw(sander_keys[0]),
                    "absent with a [tool] table (give the sander fields or a [tool] table)",
                )  # fmt: skip
            tool = read_tool(top.sub("tool"))
        elif sander_keys:
            numbers = {k: top.number(k, low=0.0, strict=True) for k in _SANDER_FIELDS}
            tool = Tool.from_sander(Sander(**numbers))
        else:
            raise top.error(
                "tool", None, "given: a [tool] table, or the round orbital sander's fields "
                f"({', '.join(_SANDER_FIELDS)}, SI numbers)",
            )  # fmt: skip
        top.finish()
    except FieldError:
        raise
    except InvalidParameterError as err:  # from the parameter objects: name the field
        raise FieldError(err.name, err.value, err.allowed, source=str(path)) from None
    return Preset(path.stem, description, tool, preston)


def _si(value: float, unit: str) -> str:
    """A quantity written in SI with every digit of ``value``, so that it reads back exactly."""
    return f"{float(value)!r}{unit}"


def tool_table(tool: Tool) -> dict[str, Any]:
    """The ``[tool]`` table of ``tool`` (:mod:`teleosand.files.tool`), SI units written out
    with every digit, so that :func:`~teleosand.files.tool.read_tool` gives ``tool`` back.

    Examples
    --------
    >>> from teleosand.removal import BeltMotion, RectangularPad, Tool
    >>> tool_table(Tool(RectangularPad(0.15, 0.075), BeltMotion(5.0), 672e3, 0.009))["belt_speed"]
    '5.0m/s'
    """
    shape, kind = tool.shape, tool.kind
    table: dict[str, Any]
    if isinstance(shape, RoundPad):
        table = {"shape": "round", "diameter": _si(2.0 * shape.radius, "m")}
    else:
        assert isinstance(shape, RectangularPad)
        table = {
            "shape": "rectangle",
            "length": _si(shape.length, "m"),
            "width": _si(shape.width, "m"),
            "angle": _si(shape.angle, "rad"),
        }
    if isinstance(kind, OrbitalMotion):
        table.update(
            kind="orbital",
            eccentricity=_si(kind.eccentricity, "m"),
            orbital_speed=_si(kind.orbital_speed, "rad/s"),
        )
        if kind.pad_speed > 0.0:
            table["pad_speed"] = _si(kind.pad_speed, "rad/s")
        if kind.travel:
            table["travel"] = True
    elif isinstance(kind, RotaryMotion):
        table.update(kind="rotary", spindle_speed=_si(kind.spindle_speed, "rad/s"))
    else:
        assert isinstance(kind, BeltMotion)
        table.update(kind="belt", belt_speed=_si(kind.belt_speed, "m/s"))
    table["pad_modulus"] = _si(tool.pad_modulus, "Pa")
    table["pad_thickness"] = _si(tool.pad_thickness, "m")
    if tool.max_compression_fraction != 0.5:
        table["max_compression_fraction"] = float(tool.max_compression_fraction)
    return table


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if not math.isfinite(value):
            raise InvalidParameterError("preset value", value, "a finite number")
        return repr(value)
    return json.dumps(str(value), ensure_ascii=False)  # JSON's escapes are TOML's


def preset_text(preset: Preset, comment: str = "") -> str:
    """The preset file of ``preset`` (see the module's description), with ``comment`` as
    ``#`` lines at its top; :func:`load_preset` reads it back exactly.

    Examples
    --------
    >>> print(preset_text(load_preset("rotary-polisher-125"), "a copy").splitlines()[:3])
    ['# a copy', 'description = "125 mm rotary polisher (disc sander), spindle at 2000 rpm"', \
'preston = 1.362e-09']
    """
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    lines.append(f"description = {_toml_value(preset.description)}")
    lines.append(f"preston = {_toml_value(preset.preston.coefficient)}")
    lines += ["", "[tool]"]
    lines += [f"{key} = {_toml_value(v)}" for key, v in tool_table(preset.tool).items()]
    return "\n".join(lines) + "\n"


def write_preset(path: str | Path, preset: Preset, comment: str = "") -> None:
    """Write ``preset`` as a preset file (:func:`preset_text`) at ``path``; its name on
    reading is the file's stem."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(preset_text(preset, comment), encoding="utf-8")
