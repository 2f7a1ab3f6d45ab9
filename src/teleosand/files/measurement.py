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
  ``µm``, the micro sign or the Greek mu, ``cm``, ``in``, ``mil``). A column without its
  unit is refused.
- **Cells** may be quoted (``"x (mm)"``, as a spreadsheet quotes text); empty cells at the
  end of a line are ignored, and a line of empty cells (``,``) is a blank line.
- **Comments** start with ``#``, on their own line; blank lines are skipped. Two comments are
  read as metadata: ``# resolution: 0.0001in`` (the instrument's resolution, with its unit)
  and ``# source: ...`` (what the file is; the file's name otherwise).
- **Readings** are finite numbers, in any order of position, each position once, at least two.

Every bad input is a :class:`~teleosand.errors.FileFormatError` (an empty file, no header,
too few readings) or a :class:`~teleosand.errors.FieldError` (a bad header, unit or cell)
naming the file, the line and the column. :func:`write_profile` writes the same format.

**Two scans** of a coupon, before and after sanding, give the removal too:
:func:`scan_difference` takes the heights of the surface before minus those after, along the
surface's normal, by local quadric fits about the centreline on a common grid (the scans may
sample the surface differently), and :func:`scan_difference_map` the same over the surface
both cover; :func:`read_scan_difference` reads the two scans a coupon
file names and registers each into the part frame with the keys of a part table of kind
``scan`` (a transform or fiducials).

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

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import FieldError, FileFormatError, InvalidParameterError, ScanError
from ..geometry.io import read_points
from ..geometry.registration import fit_fiducials
from ..sim.measured import MeasuredProfile
from .reader import Fields, read_text, read_toml
from .scan import SCAN_UNITS, registration_keys
from .units import parse_quantity

__all__ = [
    "DEPTH_NAMES",
    "LENGTH_UNITS",
    "POSITION_NAMES",
    "RemovalMap",
    "read_profile",
    "read_scan_difference",
    "read_scan_pair",
    "scan_difference",
    "scan_difference_map",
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


def _cells(line: str) -> list[str]:
    """The cells of a CSV ``line``, stripped, quotes taken off (a spreadsheet quotes text
    cells), the empty cells after the second dropped (a spreadsheet writes one for every
    column used elsewhere in the sheet)."""
    cells = [c.strip() for c in next(csv.reader([line]), [])]
    while len(cells) > 2 and not cells[-1]:
        cells.pop()
    return cells


def _header(text: str, where: str) -> tuple[int, str, int, str]:
    """(position column, its unit, removal column, its unit) of the header line ``text``."""
    cells = _cells(text)
    allowed = (
        f"a header naming two comma-separated columns with their units, e.g. "
        f"'x [mm],depth [um]': the "
        f"position ({' or '.join(POSITION_NAMES)}) and the removal ({' or '.join(DEPTH_NAMES)})"
    )
    if len(cells) == 1 and ";" in text:
        raise FieldError(
            "header", text.strip(),
            allowed + "; not columns separated by ';', as a spreadsheet writes them where the "
            "decimal sign is a comma: save as CSV with ',' between the columns and '.' as the "
            "decimal sign",
            source=where,
        )  # fmt: skip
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
        # the Greek mu (U+03BC) looks like, and is typed for, the micro sign (U+00B5)
        found[kind] = (i, _unit_scale(unit.replace("\u03bc", "\u00b5"), cell, where))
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
    try:
        return parse_quantity(f"{text.strip()}{unit}", "m")
    except InvalidParameterError:  # a form float() takes and people do not write: 1_000
        raise FieldError(
            f"column {column!r}", text, "a decimal number such as 12.5 or 1.2e-3", source=where
        ) from None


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
    text = read_text(p, "measurement file").removeprefix("\ufeff")  # a spreadsheet's BOM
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
        if not any(_cells(line)):  # blank, or a spreadsheet's empty row: ',,'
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
            names = _cells(line)
            continue
        cells = _cells(line)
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
    return _cells(text.splitlines()[line - 1])[column]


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


# ---------------------------------------------------------------- two scans


def scan_difference(
    before: ArrayLike,
    after: ArrayLike,
    *,
    spacing: float = 2e-3,
    band: float = 3e-3,
    window: float | None = None,
    min_points: int = 12,
    source: str = "",
) -> MeasuredProfile:
    """The removal along the centreline between two scans of a coupon, in the part frame.

    At each position of a grid along x, both surfaces are fitted by a local quadric
    ``z = a + b dx + c y + d dx^2 + e dx y + f y^2`` (least squares) to the points within
    ``window / 2`` of it along x and within ``band`` of the centreline ``y = 0``; the removal
    there is the difference of the fitted heights, ``a_before - a_after``, times the cosine of
    the before surface's slope ``1 / sqrt(1 + b^2 + c^2)``: the depth along the surface's
    normal, as the simulator's depth is.

    Parameters
    ----------
    before, after : array_like, shape (N, 3) and (M, 3)
        The surface before and after sanding, part frame (x along the part, y across it, z
        out of the surface), m. The samplings may differ.
    spacing : float
        Spacing of the profile's positions, m; the grid runs over the x-range both scans
        cover, centred on ``x = 0``.
    band : float
        Half-width about ``y = 0`` of the points fitted, m (the thesis's indicator has a
        ball tip of about 3 mm, App. A.4).
    window : float, optional
        Length along x of the points fitted at each position, m; ``2 * spacing`` by default.
    min_points : int
        Fewest points of each scan a fit takes (>= 6); positions with fewer are left out.
    source : str
        The profile's ``source``.

    Returns
    -------
    MeasuredProfile
        Depth (m, positive where material was removed) at the positions where both scans
        have enough points.

    Raises
    ------
    ScanError
        A scan is not (N, 3) finite points, or fewer than two positions can be fitted.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> x, y = rng.uniform(-0.05, 0.05, (2, 4000)), rng.uniform(-0.005, 0.005, (2, 4000))
    >>> z = 0.5 * (x**2) - 10e-6 * np.cos(20 * x) * np.array([[0.0], [1.0]])
    >>> p = scan_difference(np.column_stack([x[0], y[0], z[0]]),
    ...                     np.column_stack([x[1], y[1], z[1]]), spacing=0.01)
    >>> bool(np.allclose(p.depth, 10e-6 * np.cos(20 * p.x), atol=0.05e-6))
    True
    """
    half = _fit_half_window(spacing, window, min_points)
    if not (np.isfinite(band) and band > 0.0):
        raise InvalidParameterError("band", band, "> 0 m")
    pts = [_scan_points(name, v) for name, v in (("before", before), ("after", after))]
    pts = [p[np.abs(p[:, 1]) <= band] for p in pts]
    low = max((float(p[:, 0].min()) if p.size else np.inf) for p in pts)
    high = min((float(p[:, 0].max()) if p.size else -np.inf) for p in pts)
    grid = np.arange(math.ceil(low / spacing), math.floor(high / spacing) + 1) * spacing
    xs, depths = [], []
    for x0 in grid:
        d = _normal_depth(*(_local_fit(p, float(x0), 0.0, half, band, min_points) for p in pts))
        if math.isfinite(d):
            xs.append(float(x0))
            depths.append(d)
    if len(xs) < 2:
        raise ScanError(
            "scans",
            f"{len(xs)} position(s) with {min_points} points of each scan within {band * 1e3:.3g}"
            f" mm of y = 0",
            "scans that overlap along the centreline over at least two positions: check the "
            "registration, the unit, band and spacing",
        )
    return MeasuredProfile(np.array(xs), np.array(depths), source=source)


def _fit_half_window(spacing: float, window: float | None, min_points: int) -> float:
    """The half-width (m) of the local fits' window, once the grid spacing, the window (two
    spacings by default) and the fewest points a fit takes are checked."""
    if not (np.isfinite(spacing) and spacing > 0.0):
        raise InvalidParameterError("spacing", spacing, "> 0 m")
    half = 0.5 * (2.0 * spacing if window is None else window)
    if not (np.isfinite(half) and half > 0.0):
        raise InvalidParameterError("window", window, "> 0 m")
    if min_points < 6:
        raise InvalidParameterError("min_points", min_points, "at least 6 (a quadric's terms)")
    return half


def _scan_points(name: str, value: ArrayLike) -> NDArray[np.float64]:
    pts = np.asarray(value, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] == 0:
        raise ScanError(name, f"an array of shape {pts.shape}", "points of shape (N, 3), m")
    if not np.isfinite(pts).all():
        raise ScanError(name, "non-finite points", "finite coordinates, m")
    return pts


def _local_fit(
    pts: NDArray[np.float64],
    x0: float,
    y0: float,
    half_x: float,
    half_y: float,
    min_points: int,
) -> tuple[float, float, float] | None:
    """(height, slope along x, slope across) at ``(x0, y0)`` of the quadric through the
    points within ``half_x`` and ``half_y`` of it; None with fewer than ``min_points``."""
    near = pts[(np.abs(pts[:, 0] - x0) <= half_x) & (np.abs(pts[:, 1] - y0) <= half_y)]
    if near.shape[0] < min_points:
        return None
    dx, dy = (near[:, 0] - x0) / half_x, near[:, 1] - y0
    scale = max(float(np.abs(dy).max()), 1e-12)
    yn = dy / scale
    design = np.column_stack([np.ones_like(dx), dx, yn, dx * dx, dx * yn, yn * yn])
    coef, *_ = np.linalg.lstsq(design, near[:, 2], rcond=None)
    return float(coef[0]), float(coef[1]) / half_x, float(coef[2]) / scale


def _normal_depth(
    before: tuple[float, float, float] | None, after: tuple[float, float, float] | None
) -> float:
    """The removal between two local fits along the before surface's normal, m; NaN if
    either fit is missing."""
    if before is None or after is None:
        return math.nan
    (a0, bx, cy), (a1, _, _) = before, after
    return (a0 - a1) / math.sqrt(1.0 + bx * bx + cy * cy)


@dataclass(frozen=True, slots=True)
class RemovalMap:
    """The removal over a coupon's surface between two scans, on a grid.

    Attributes
    ----------
    x, y : ndarray
        Grid coordinates in the part frame, m.
    depth : ndarray
        Removal at ``(x[j], y[i])`` in ``depth[i, j]``, m, along the surface's normal; NaN
        where a scan has too few points to fit.
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    depth: NDArray[np.float64]


def scan_difference_map(
    before: ArrayLike,
    after: ArrayLike,
    *,
    spacing: float = 2e-3,
    window: float | None = None,
    min_points: int = 12,
) -> RemovalMap:
    """The removal between two scans over the surface both cover, on a grid of ``spacing``.

    The fits of :func:`scan_difference`, about every grid point over a square ``window``
    (``2 * spacing`` by default) instead of the centreline's band.

    Parameters
    ----------
    before, after : array_like, shape (N, 3) and (M, 3)
        The surface before and after sanding, part frame, m.
    spacing : float
        Grid spacing, m; the grid is centred on the part frame's origin.
    window : float, optional
        Side of the square of points fitted about each grid point, m.
    min_points : int
        Fewest points of each scan a fit takes (>= 6).

    Returns
    -------
    RemovalMap

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> x, y = rng.uniform(-0.03, 0.03, (2, 6000)), rng.uniform(-0.02, 0.02, (2, 6000))
    >>> z = 0.4 * x**2 - 5e-6 * (1 + 100 * y) * np.array([[0.0], [1.0]])
    >>> m = scan_difference_map(np.column_stack([x[0], y[0], z[0]]),
    ...                         np.column_stack([x[1], y[1], z[1]]), spacing=0.01)
    >>> m.depth.shape, bool(np.allclose(m.depth, 5e-6 * (1 + 100 * m.y)[:, None], atol=2e-9))
    ((3, 5), True)
    """
    half = _fit_half_window(spacing, window, min_points)
    pts = [_scan_points(name, v) for name, v in (("before", before), ("after", after))]
    axes = []
    for k in (0, 1):
        low = max(float(p[:, k].min()) for p in pts)
        high = min(float(p[:, k].max()) for p in pts)
        steps = np.arange(math.ceil(low / spacing), math.floor(high / spacing) + 1)
        axes.append(np.asarray(steps * spacing, dtype=np.float64))
    gx, gy = axes
    if gx.size < 2 or gy.size < 1:
        raise ScanError(
            "scans", "scans that overlap over less than two grid points",
            "scans of the same surface: check the registration and the unit",
        )  # fmt: skip
    depth = np.full((gy.size, gx.size), np.nan)
    for j, x0 in enumerate(gx):
        columns = [p[np.abs(p[:, 0] - x0) <= half] for p in pts]
        for i, y0 in enumerate(gy):
            fits = [_local_fit(c, float(x0), float(y0), half, half, min_points) for c in columns]
            depth[i, j] = _normal_depth(*fits)
    return RemovalMap(gx, gy, depth)


def read_scan_difference(path: str | Path) -> MeasuredProfile:
    """The removal between the two scans a coupon file names (TOML), in the part frame.

    ::

        spacing = "2mm"          # the profile's positions (default 2mm)
        band = "3mm"             # half-width about y = 0 fitted (default 3mm)
        window = "4mm"           # length along x fitted at each position (default 2 spacing)

        [before]
        file = "before.ply"      # any scan geometry.io reads; relative to this file
        unit = "mm"              # the file's length unit: m (default), mm, cm, in
        drop_invalid = false     # drop non-finite returns instead of refusing the file
        [before.transform]       # scanner -> part frame, or [[before.fiducials]], or neither
        rotation = ["180deg", "0deg", "0deg"]
        translation = ["0mm", "0mm", "500mm"]

        [after]
        file = "after.ply"
        [[after.fiducials]]      # as in a part table of kind "scan"
        scan = ["-12.1mm", "40.3mm", "512.7mm"]
        part = ["-180mm", "-60mm", "-45mm"]

    Each scan is registered with the keys a part table of kind ``scan`` takes
    (:mod:`teleosand.files.scan`), then :func:`scan_difference` takes the removal.

    Raises
    ------
    FieldError
        A missing, misspelt or bad key, an unreadable scan, a bad registration.
    """
    p = Path(path)
    table = Fields(read_toml(p, "coupon file"), source=str(p))
    spacing = table.quantity("spacing", "m", "2mm", low=0.0, strict=True)
    band = table.quantity("band", "m", "3mm", low=0.0, strict=True)
    window = table.quantity("window", "m", 2.0 * spacing, low=0.0, strict=True)
    scans = [_registered(table.sub(side), p.parent) for side in ("before", "after")]
    table.finish()
    try:
        return scan_difference(*scans, spacing=spacing, band=band, window=window, source=str(p))
    except ScanError as err:
        raise FieldError("before/after", err.value, err.allowed, source=str(p)) from None


def read_scan_pair(
    before: str | Path,
    after: str | Path,
    *,
    unit: str = "m",
    spacing: float = 2e-3,
    band: float = 3e-3,
    window: float | None = None,
) -> MeasuredProfile:
    """:func:`scan_difference` of two scan files already in the part frame, in ``unit``
    (m, mm, cm or in); a scan in another frame needs a coupon file
    (:func:`read_scan_difference`)."""
    if unit not in SCAN_UNITS:
        raise InvalidParameterError("unit", unit, f"one of {', '.join(SCAN_UNITS)}")
    scale = parse_quantity(f"1{unit}", "m")
    scans = [read_points(p, scale=scale) for p in (before, after)]
    return scan_difference(
        *scans, spacing=spacing, band=band, window=window, source=f"{before} - {after}"
    )


def _registered(t: Fields, base: Path) -> NDArray[np.float64]:
    """The points of one side's scan, in the part frame."""
    name = t.text("file")
    path = Path(name) if Path(name).is_absolute() else base / name
    unit = t.text("unit", "m", choices=SCAN_UNITS)
    drop_invalid = t.flag("drop_invalid", False)
    transform, fiducials = registration_keys(t)
    t.finish()
    try:
        points = read_points(path, scale=parse_quantity(f"1{unit}", "m"), drop_invalid=drop_invalid)
    except FileFormatError as err:
        raise t.error("file", name, f"a point cloud or mesh file ({err})") from None
    except InvalidParameterError as err:
        raise t.error("file", name, f"{err.allowed} ({err.value})") from None
    if fiducials is not None:
        try:
            transform = fit_fiducials(*fiducials).transform
        except InvalidParameterError as err:
            raise t.error("fiducials", "as given", f"{err.allowed} ({err.value})") from None
    return points if transform is None else transform.apply(points)


def _decimal(value: float) -> str:
    """The shortest text of ``value`` (``5``, ``0.25``, ``1e-07``)."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text
