"""Measured removal, read at this edge: centreline files and the difference of two scans.

A **centreline file** is what a drop indicator or a profilometer gives along a coupon's
centreline (thesis sec. 4.1, Fig. 4.5: positions read off a ruler, depths off an indicator of
0.0001 in resolution). It is a CSV text file, comma separated, with one header line naming
two columns and their units, then one reading a line::

    # coupon 3, depth control, flat part (thesis Fig. 4.8)
    # resolution: 0.0001in
    position (in),depth (in)
    -4.0,0.00031
    -3.5,0.00042
    ...

- **Columns.** The position along the centreline, named ``x`` or ``position`` (the part
  frame's x, the simulator's: 0 at the part's centre); and the removal, named ``depth`` or
  ``removed``: material removed, positive. A column of ``height`` or ``thickness`` is refused:
  one surface's height says nothing about the removal without the surface before sanding
  (subtract the two first, or measure two scans, :func:`scan_difference`). The columns may
  come in either order; no other column is allowed.
- **Units** follow each name in brackets or parentheses, ``x [mm]``, ``depth (um)``: any
  length unit of :func:`~teleosand.files.units.parse_quantity` (``m``, ``mm``, ``um``,
  ``µm``, ``cm``, ``in``, ``mil``). A column without its unit is refused.
- **Comments** start with ``#``, on their own line; blank lines are skipped. Two comments are
  read as metadata: ``# resolution: 0.0001in`` (the instrument's resolution, with its unit)
  and ``# source: ...`` (what the file is; the file's name otherwise).
- **Readings** are finite numbers, in any order of position, each position once, at least two.

Every bad input is a :class:`~teleosand.errors.FileFormatError` (an empty file, no header,
too few readings) or a :class:`~teleosand.errors.FieldError` (a bad header, unit or cell)
naming the file, the line and the column.

Examples
--------
>>> import pathlib, tempfile
>>> path = pathlib.Path(tempfile.mkdtemp()) / "coupon.csv"
>>> _ = path.write_text("# resolution: 0.0001in\\nposition (in),depth (in)\\n"
...                     "-1,0.0004\\n0,0.0003\\n1,0.0004\\n")
>>> p = read_profile(path)
>>> p.x.tolist(), [round(float(d) * 1e6, 3) for d in p.depth], round(p.resolution * 1e6, 3)
([-0.0254, 0.0, 0.0254], [10.16, 7.62, 10.16], 2.54)
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ..errors import FieldError, FileFormatError, InvalidParameterError
from ..sim.measured import MeasuredProfile
from .reader import read_text
from .units import parse_quantity

__all__ = [
    "DEPTH_NAMES",
    "LENGTH_UNITS",
    "POSITION_NAMES",
    "read_profile",
    "write_profile",
]

#: Names of the position column.
POSITION_NAMES = ("x", "position")
#: Names of the removal column (material removed, positive).
DEPTH_NAMES = ("depth", "removed")
#: The length units a column may be written in.
LENGTH_UNITS = ("m", "mm", "um", "µm", "cm", "in", "mil")
_NOT_REMOVAL = ("height", "thickness", "z")
_HEADER = re.compile(r"^\s*([^\[\]()]*?)\s*(?:[\[(]\s*([^\[\]()]*?)\s*[\])])?\s*$")
_METADATA = re.compile(r"^#\s*(resolution|source)\s*:\s*(.*?)\s*$", re.IGNORECASE)


def _unit_scale(unit: str, column: str, where: str) -> str:
    """``unit`` checked as a length unit (the scale is applied per cell, exactly)."""
    try:
        parse_quantity(f"1{unit}", "m")
    except InvalidParameterError:
        raise FieldError(
            f"column {column!r}",
            unit,
            f"a length unit, one of {', '.join(LENGTH_UNITS)}",
            source=where,
        ) from None
    return unit


def _header(text: str, where: str) -> tuple[int, str, int, str]:
    """(position column, its unit, removal column, its unit) of the header line ``text``."""
    cells = [c.strip() for c in text.split(",")]
    allowed = (
        f"a header naming two columns with their units, e.g. 'x [mm],depth [um]': the "
        f"position ({' or '.join(POSITION_NAMES)}) and the removal ({' or '.join(DEPTH_NAMES)})"
    )
    if len(cells) != 2:
        raise FieldError("header", text.strip(), allowed, source=where)
    found: dict[str, tuple[int, str]] = {}
    for i, cell in enumerate(cells):
        match = _HEADER.match(cell)
        name = match.group(1).lower() if match else cell.lower()
        unit = match.group(2) if match else None
        if name in _NOT_REMOVAL:
            raise FieldError(
                f"column {cell!r}",
                cell,
                f"a removal ({' or '.join(DEPTH_NAMES)}, positive where material was "
                f"removed): a {name} is one surface's, and the removal is the surface before "
                "sanding minus the surface after; subtract the two and write depth",
                source=where,
            )
        kind = "x" if name in POSITION_NAMES else "depth" if name in DEPTH_NAMES else None
        if kind is None:
            raise FieldError(f"column {cell!r}", cell, allowed, source=where)
        if kind in found:
            raise FieldError(f"column {cell!r}", cell, allowed + ", each once", source=where)
        if not unit:
            raise FieldError(
                f"column {cell!r}",
                cell,
                f"a name with its unit in brackets, e.g. '{name} [mm]' (the unit is missing)",
                source=where,
            )
        found[kind] = (i, _unit_scale(unit, cell, where))
    return found["x"][0], found["x"][1], found["depth"][0], found["depth"][1]


def _resolution(text: str, where: str) -> float:
    """The ``# resolution:`` metadata ``text``, m: a length > 0 with its unit."""
    try:
        value = parse_quantity(text, "m", name="resolution", require_unit=True, example_unit="in")
    except InvalidParameterError as err:
        raise FieldError("resolution", text, err.allowed, source=where) from None
    if not value > 0.0:
        raise FieldError("resolution", text, "a length > 0", source=where)
    return value


def _cell(text: str, unit: str, column: str, where: str) -> float:
    """The reading ``text`` of ``column`` (in ``unit``) in m."""
    try:
        value = float(text)
    except ValueError:
        raise FieldError(
            f"column {column!r}", text, "a number (the unit is the column's)", source=where
        ) from None
    if not math.isfinite(value):
        raise FieldError(f"column {column!r}", text, "a finite number", source=where)
    return parse_quantity(f"{text.strip()}{unit}", "m")


def read_profile(path: str | Path) -> MeasuredProfile:
    """The centreline measurement in the file ``path`` (see the module for the format).

    Parameters
    ----------
    path : str or Path
        A centreline CSV file.

    Returns
    -------
    MeasuredProfile
        Positions and depths in m, sorted by position; ``resolution`` from the metadata
        comment (None without one); ``source`` from the ``# source:`` comment, or the path.

    Raises
    ------
    FieldError
        A missing or unreadable file, a bad header, unit or cell, a duplicated position.
    FileFormatError
        An empty file, a file without a header, fewer than two readings.
    """
    p = Path(path)
    text = read_text(p, "measurement file")
    header: tuple[int, str, int, str] | None = None
    names: list[str] = []
    resolution: float | None = None
    source = str(p)
    xs: list[float] = []
    depths: list[float] = []
    lines: list[int] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        where = f"{p}: line {number}"
        if not line:
            continue
        if line.startswith("#"):
            meta = _METADATA.match(line)
            if meta and meta.group(1).lower() == "resolution":
                resolution = _resolution(meta.group(2), where)
            elif meta:
                source = meta.group(2)
            continue
        if header is None:
            header = _header(line, where)
            names = [c.strip() for c in line.split(",")]
            continue
        cells = line.split(",")
        if len(cells) != 2:
            raise FieldError(
                "reading", line, f"two cells separated by a comma ({', '.join(names)})",
                source=where,
            )  # fmt: skip
        ix, ux, idepth, udepth = header
        xs.append(_cell(cells[ix], ux, names[ix], where))
        depths.append(_cell(cells[idepth], udepth, names[idepth], where))
        lines.append(number)
    if header is None:
        what = "empty" if not text.strip() else "only comments"
        raise FileFormatError(
            f"{p}: the file is {what}: a centreline file has a header such as "
            "'x [mm],depth [um]' and at least 2 readings"
        )
    if len(xs) < 2:
        raise FileFormatError(
            f"{p}: {len(xs)} reading(s) below the header: a centreline needs at least 2"
        )
    x = np.array(xs)
    order = np.argsort(x, kind="stable")
    same = np.flatnonzero(np.diff(x[order]) == 0.0)
    if same.size:
        first, second = sorted((lines[order[same[0]]], lines[order[same[0] + 1]]))
        raise FieldError(
            f"column {names[header[0]]!r}",
            _cell_text(text, second, header[0]),
            f"a position measured once: line {first} has the same position",
            source=f"{p}: line {second}",
        )
    return MeasuredProfile(x, np.array(depths), resolution=resolution, source=source)


def _cell_text(text: str, line: int, column: int) -> str:
    """The cell ``column`` of line ``line`` (1-based) of ``text``, as written."""
    return text.splitlines()[line - 1].split(",")[column].strip()


def write_profile(path: str | Path, profile: MeasuredProfile) -> None:
    """Write ``profile`` as a centreline file (``x [mm],depth [um]``) that
    :func:`read_profile` reads back.

    Parameters
    ----------
    path : str or Path
        The file to write (replaced if it exists).
    profile : MeasuredProfile
        The measurement; its resolution and source become metadata comments.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "out.csv"
    >>> write_profile(path, MeasuredProfile([0.0, 0.01], [5e-6, 6e-6], resolution=2e-6))
    >>> print(path.read_text(), end="")
    # resolution: 2um
    x [mm],depth [um]
    0,5
    10,6
    >>> read_profile(path).depth.tolist()
    [5e-06, 6e-06]
    """
    out = []
    if profile.source:
        out.append(f"# source: {' '.join(profile.source.split())}")
    if profile.resolution is not None:
        out.append(f"# resolution: {_decimal(profile.resolution * 1e6)}um")
    out.append("x [mm],depth [um]")
    for x, d in zip(profile.x, profile.depth, strict=True):
        out.append(f"{_decimal(x * 1e3)},{_decimal(d * 1e6)}")
    Path(path).write_text("\n".join(out) + "\n", encoding="utf-8")


def _decimal(value: float) -> str:
    """The shortest text of ``value`` (``5``, ``0.25``, ``1e-07``)."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text
