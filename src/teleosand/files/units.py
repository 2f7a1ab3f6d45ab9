"""Parsing of quantities with units, for the edges where people type them (CLI, files).

Inside teleosand everything is SI; ``parse_quantity("10um", "m")`` returns ``1e-05``.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable
from decimal import Decimal

from ..errors import InvalidParameterError

__all__ = ["parse_quantity", "quantity_type"]

# Decimal scale factors (as text) so that "10um" gives exactly the float nearest 1e-5.
_SCALE: dict[str, dict[str, str]] = {
    "m": {
        "m": "1",
        "mm": "1e-3",
        "um": "1e-6",
        "µm": "1e-6",
        "cm": "1e-2",
        "in": "0.0254",
        "mil": "2.54e-5",
    },
    "m/s": {"m/s": "1", "mm/s": "1e-3", "cm/s": "1e-2", "m/min": "/60", "mm/min": "/60000"},
    "m/s^2": {"m/s^2": "1", "mm/s^2": "1e-3", "m/s2": "1", "mm/s2": "1e-3"},
    "1/m": {"1/m": "1", "1/mm": "1e3", "m^-1": "1", "/m": "1", "/mm": "1e3"},
    "rad": {"rad": "1", "deg": "pi/180", "°": "pi/180"},
    "N": {"N": "1", "kN": "1e3"},
    "N/s": {"N/s": "1", "kN/s": "1e3"},
    "Pa": {"Pa": "1", "kPa": "1e3", "MPa": "1e6"},
    "rad/s": {"rad/s": "1", "rpm": "2pi/60", "Hz": "2pi"},
    "s": {"s": "1", "ms": "1e-3", "min": "60"},
    "Hz": {"Hz": "1", "kHz": "1e3"},
    "m^3": {"m^3": "1", "cm^3": "1e-6", "mm^3": "1e-9", "m3": "1", "cm3": "1e-6", "mm3": "1e-9"},
}
# The unit a missing-unit message suggests, where not the SI unit itself: "2/m" reads better
# than "21/m", and angles are written in degrees more often than in radians.
EXAMPLE_SUFFIX = {"1/m": "/m", "rad": "deg", "m^3": "cm^3"}
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def parse_quantity(
    text: str | float,
    unit: str,
    *,
    name: str = "value",
    require_unit: bool = False,
    example_unit: str | None = None,
) -> float:
    """Value of ``text`` in the SI ``unit``; a bare number is taken as already in ``unit``.

    With ``require_unit`` (the command line) a number without its unit is refused instead,
    with an error that shows the unit to add, ``example_unit`` (default: ``unit`` itself).

    Examples
    --------
    >>> parse_quantity("10um", "m")
    1e-05
    >>> round(parse_quantity("90deg", "rad"), 6)
    1.570796
    >>> parse_quantity("2", "1/m")
    2.0
    >>> parse_quantity("10", "m", name="--depth", require_unit=True, example_unit="um")
    Traceback (most recent call last):
    ...
    teleosand.errors.InvalidParameterError: --depth = '10' is not allowed: --depth must be \
a number with its unit; the unit is missing: write 10 with one, e.g. '10um'
    """
    if unit not in _SCALE:
        raise ValueError(f"unknown SI unit {unit!r}")
    allowed = f"a number followed by one of {', '.join(_SCALE[unit])}"
    if isinstance(text, int | float) and not isinstance(text, bool) and not require_unit:
        return float(text)
    match = _NUMBER.match(str(text))
    if match is None:
        raise InvalidParameterError(name, text, allowed)
    number, suffix = match.group(1), match.group(2)
    if suffix == "":
        if require_unit:
            written = f"{number}{example_unit or EXAMPLE_SUFFIX.get(unit, unit)}"
            raise InvalidParameterError(
                name,
                text,
                f"a number with its unit; the unit is missing: write {number} with one, "
                f"e.g. {written!r}",
            )
        return float(number)
    # The Greek mu (U+03BC) looks like the micro sign (U+00B5) the table lists: both are read.
    scale = _SCALE[unit].get(suffix.replace("\u03bc", "\u00b5"))
    if scale is None:
        raise InvalidParameterError(name, text, allowed)
    return _scaled(number, scale)


def _scaled(number: str, scale: str) -> float:
    """``number * scale`` with decimal scales exact and the factors of pi applied once."""
    if "pi" in scale:
        factor = {"pi/180": math.pi / 180.0, "2pi/60": math.pi / 30.0, "2pi": 2.0 * math.pi}
        return float(number) * factor[scale]
    if scale.startswith("/"):
        return float(Decimal(number) / Decimal(scale[1:]))
    return float(Decimal(number) * Decimal(scale))


def quantity_type(
    unit: str, name: str, *, require_unit: bool = False, example_unit: str | None = None
) -> Callable[[str], float]:
    """An argparse ``type=`` that parses a quantity into ``unit``, naming the option on error.

    ``require_unit`` and ``example_unit`` are those of :func:`parse_quantity`.

    Examples
    --------
    >>> quantity_type("m/s", "--speed")("100mm/s")
    0.1
    """

    def parse(text: str) -> float:
        try:
            return parse_quantity(
                text, unit, name=name, require_unit=require_unit, example_unit=example_unit
            )
        except InvalidParameterError as err:
            raise argparse.ArgumentTypeError(str(err)) from None

    parse.__name__ = f"quantity in {unit}"
    return parse
