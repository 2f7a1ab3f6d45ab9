"""The ``[tool]`` table: an abrasive tool's pad shape, kind of motion and pad, units written out.

One reader for every file that names a tool: the built-in presets
(:mod:`teleosand.files.presets`), scenarios and controller configurations. The table::

    [tool]
    shape = "rectangle"          # "round" (diameter), "rectangle" (length, width), "square" (side)
    length = "114mm"             # along the pad's length axis (a belt's direction)
    width = "102mm"
    angle = "0deg"               # from the direction of travel to the length axis
    kind = "orbital"             # "orbital", "rotary" or "belt"
    eccentricity = "0.8mm"       # orbital: orbit radius E
    orbital_speed = "14000rpm"   # orbital: omega_m
    pad_modulus = "672kPa"
    pad_thickness = "9mm"

An orbital tool may also give ``pad_speed`` (a round random-orbital pad's free rotation,
rad/s) or ``travel = true`` (the travel speed in the mean abrasive speed, eqs. 3.12-3.13); a
rotary tool gives ``spindle_speed`` (rad/s), a belt ``belt_speed`` (m/s, negative for a belt
run the other way); ``max_compression_fraction`` (a plain number, 0.5 by default) bounds the
linear-elastic pad. See :class:`~teleosand.removal.Tool`.

Examples
--------
>>> from teleosand.files.reader import Fields
>>> tool = read_tool(Fields({"shape": "round", "diameter": "125mm", "kind": "rotary",
...                          "spindle_speed": "2000rpm", "pad_modulus": "672kPa",
...                          "pad_thickness": "9mm"}, path="tool"))
>>> tool.shape, round(tool.kind.spindle_speed, 2)
(RoundPad(radius=0.0625), 209.44)
"""

from __future__ import annotations

from ..removal import (
    BeltMotion,
    OrbitalMotion,
    PadShape,
    RectangularPad,
    RotaryMotion,
    RoundPad,
    Tool,
    ToolKind,
)
from .reader import Fields

__all__ = ["KINDS", "SHAPES", "describe_tool", "read_tool"]

SHAPES = ("round", "rectangle", "square")
KINDS = ("orbital", "rotary", "belt")


def read_tool(t: Fields) -> Tool:
    """The :class:`~teleosand.removal.Tool` of a ``[tool]`` table; every key is checked.

    Raises
    ------
    FieldError
        Naming the field (``tool.length``) for a missing, unknown or ill-formed key, a key of
        another shape or kind (``side`` on a rectangle, ``spindle_speed`` on a belt), and a
        combination the model does not have (a belt on a round pad).
    """
    shape = _shape(t)
    kind = _kind(t)
    modulus = t.quantity("pad_modulus", "Pa", low=0.0, strict=True)
    thickness = t.quantity("pad_thickness", "m", low=0.0, strict=True)
    fraction = t.number("max_compression_fraction", 0.5, low=0.0, strict=True)
    if fraction > 1.0:
        raise t.error("max_compression_fraction", fraction, "> 0 and <= 1 (a share of the pad)")
    if isinstance(kind, BeltMotion) and not isinstance(shape, RectangularPad):
        raise t.error("kind", "belt", "'orbital' or 'rotary' on a round pad (a belt runs over a "
                      "rectangular platen: shape = 'rectangle' or 'square')")  # fmt: skip
    if (
        isinstance(kind, OrbitalMotion)
        and kind.pad_speed > 0.0
        and isinstance(shape, RectangularPad)
    ):
        raise t.error("pad_speed", t.raw("pad_speed"), "absent on a rectangular pad (a palm "
                      "sander's pad does not turn)")  # fmt: skip
    t.finish()
    return Tool(shape, kind, modulus, thickness, fraction)


def _shape(t: Fields) -> PadShape:
    shape = t.text("shape", choices=SHAPES)
    if shape == "round":
        return RoundPad(0.5 * t.quantity("diameter", "m", low=0.0, strict=True))
    angle = t.quantity("angle", "rad", 0.0)
    if shape == "square":
        return RectangularPad.square(t.quantity("side", "m", low=0.0, strict=True), angle)
    length = t.quantity("length", "m", low=0.0, strict=True)
    return RectangularPad(length, t.quantity("width", "m", low=0.0, strict=True), angle)


def _kind(t: Fields) -> ToolKind:
    kind = t.text("kind", choices=KINDS)
    if kind == "rotary":
        return RotaryMotion(t.quantity("spindle_speed", "rad/s", low=0.0, strict=True))
    if kind == "belt":
        speed = t.quantity("belt_speed", "m/s")
        if speed == 0.0:
            raise t.error("belt_speed", t.raw("belt_speed"), "a non-zero speed, e.g. '5m/s'")
        return BeltMotion(speed)
    return OrbitalMotion(
        t.quantity("eccentricity", "m", low=0.0, strict=True),
        t.quantity("orbital_speed", "rad/s", low=0.0, strict=True),
        t.quantity("pad_speed", "rad/s", 0.0, low=0.0),
        t.flag("travel", False),
    )


def describe_tool(tool: Tool) -> str:
    """A one-line description of ``tool`` for labels and logs (sizes in mm, speeds as given).

    Examples
    --------
    >>> from teleosand.removal import BeltMotion, RectangularPad, Tool
    >>> describe_tool(Tool(RectangularPad(0.15, 0.075), BeltMotion(5.0), 672e3, 0.009))
    '150 x 75 mm belt at 5 m/s'
    """
    shape, kind = tool.shape, tool.kind
    if isinstance(shape, RoundPad):
        size = f"{2e3 * shape.radius:g} mm round"
    elif shape.length == shape.width:
        size = f"{1e3 * shape.length:g} mm square"
    else:
        size = f"{1e3 * shape.length:g} x {1e3 * shape.width:g} mm"
    if isinstance(kind, RotaryMotion):
        return f"{size} rotary at {kind.spindle_speed * 60.0 / (2.0 * 3.141592653589793):.0f} rpm"
    if isinstance(kind, BeltMotion):
        return f"{size} belt at {kind.belt_speed:g} m/s"
    orbit = f"{2e3 * kind.eccentricity:g} mm orbit"
    return f"{size} orbital, {orbit}"
