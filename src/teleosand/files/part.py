"""Part tables: one vocabulary of part kinds, read the same in every file that holds a part.

A scenario's ``[part]``, a protocol's ``[parts.NAME]`` and the ROS controller's ``~part`` file
describe a part with the same keys, read here by :func:`read_part`::

    kind = "flat"          # length, width
    kind = "constant"      # length, width, kx, ky; axis_angle (default "0deg")
    kind = "variable"      # length, width; kx_left, ky_left, kx_right, ky_right
    kind = "scan"          # length, width, file, unit, transform or fiducials, radius, grid
                           # (see teleosand.files.scan)

Lengths are ``> 0`` and written with their unit (``"250mm"``); the curvatures are the normal
curvatures along the part's axes (positive convex, ``"2/m"``), see
:class:`~teleosand.parts.ConstantCurvaturePart` and :class:`~teleosand.parts.VariableCurvaturePart`
(whose curvatures each default to the thesis's Fig. 6.1 part).

Examples
--------
>>> parse_part({"kind": "constant", "length": "250mm", "width": "60mm",
...             "kx": "2/m", "ky": "1.33/m"}).label
'curved 250 x 60 mm, k = (2, 1.33) 1/m'
>>> part_table(parse_part({"kind": "flat", "length": "300mm", "width": "90mm"}))
{'kind': 'flat', 'length': 0.3, 'width': 0.09}
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import FieldError, InvalidParameterError
from ..parts import ConstantCurvaturePart, FlatPart, Part, VariableCurvaturePart
from .reader import Fields, Style
from .scan import ScanPart, read_scan_part

__all__ = ["PART_KINDS", "parse_part", "part_kind", "part_table", "read_part"]

#: The kinds of part a part table can describe, and the class each builds.
PART_KINDS: dict[str, type[Part]] = {
    "flat": FlatPart,
    "constant": ConstantCurvaturePart,
    "variable": VariableCurvaturePart,
    "scan": ScanPart,
}
_CURVATURES: dict[str, tuple[str, ...]] = {
    "flat": (),
    "constant": ("kx", "ky", "axis_angle"),
    "variable": ("kx_left", "ky_left", "kx_right", "ky_right"),
}


def read_part(t: Fields, base: Path | None = None) -> Part:
    """The part described by the keys of ``t`` (see the module's docstring).

    Reads ``kind``, the lengths and the kind's curvatures; leaves :meth:`Fields.finish` to the
    caller, whose table may hold more keys (a protocol's trigger scale, say).

    Parameters
    ----------
    t : Fields
        The part table being read.
    base : Path, optional
        The folder that relative paths (a scan's ``file``) start from: the folder of the file
        holding the table.

    Returns
    -------
    Part
    """
    kind = t.text("kind", choices=tuple(PART_KINDS))
    length = t.quantity("length", "m", low=0.0, strict=True)
    width = t.quantity("width", "m", low=0.0, strict=True)
    try:
        if kind == "flat":
            return FlatPart(length, width)
        if kind == "scan":
            return read_scan_part(t, length, width, base)
        if kind == "constant":
            return ConstantCurvaturePart(
                length,
                width,
                t.quantity("kx", "1/m"),
                t.quantity("ky", "1/m"),
                t.quantity("axis_angle", "rad", 0.0),
            )
        defaults = VariableCurvaturePart(length, width)
        return VariableCurvaturePart(
            length,
            width,
            *(t.quantity(k, "1/m", getattr(defaults, k)) for k in _CURVATURES["variable"]),
        )
    except FieldError:  # the reader's own error already names the field as written
        raise
    except InvalidParameterError as err:  # from the part's own checks: name the field
        key = err.name.rpartition(".")[2]
        raise t.error(key, t.raw(key, err.value), err.allowed) from None


def parse_part(
    data: Any,
    *,
    source: str | None = None,
    path: str = "part",
    style: Style = "toml",
    base: Path | None = None,
) -> Part:
    """The part of a part table (already parsed), every key checked.

    Parameters
    ----------
    data : mapping
        The table: ``kind``, ``length``, ``width`` and the kind's curvatures.
    source : str, optional
        The file (or parameter set) named in error messages.
    path, style
        Where the table sits, as for :class:`~teleosand.files.reader.Fields`.
    base : Path, optional
        The folder relative paths start from (see :func:`read_part`).

    Returns
    -------
    Part

    Examples
    --------
    >>> parse_part({"kind": "flat", "length": "300mm", "width": "90mm"}).label
    'flat 300 x 90 mm'
    """
    t = Fields(data, source=source, path=path, style=style)
    part = read_part(t, base)
    t.finish()
    return part


def part_kind(part: Part) -> str:
    """The kind of ``part`` in the part-table vocabulary (``flat``, ``constant``, ``variable``).

    Examples
    --------
    >>> part_kind(VariableCurvaturePart(0.25, 0.06))
    'variable'
    """
    for kind, cls in PART_KINDS.items():
        if type(part) is cls:
            return kind
    raise InvalidParameterError("part", part, f"a part of kind {', '.join(PART_KINDS)}")


def part_table(part: Part) -> dict[str, Any]:
    """The part table of ``part`` with SI values (for records: what :func:`read_part` read).

    Examples
    --------
    >>> part_table(ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33))
    {'kind': 'constant', 'length': 0.25, 'width': 0.06, 'kx': 2.0, 'ky': 1.33, 'axis_angle': 0.0}
    """
    kind = part_kind(part)
    if isinstance(part, ScanPart):
        return dict(part.table)
    keys = ("length", "width", *_CURVATURES[kind])
    return {"kind": kind, **{k: float(getattr(part, k)) for k in keys}}
