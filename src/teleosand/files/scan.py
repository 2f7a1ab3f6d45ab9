"""Part tables of kind ``scan``: a part model from a scan file, registered into the part frame.

::

    [part]
    kind = "scan"
    file = "scan.ply"       # PLY/PCD cloud or PLY/STL/OBJ mesh; relative to this file
    unit = "mm"             # the file's length unit: m (default), mm, cm, in
    length = "250mm"        # the part, centred in the part frame
    width = "60mm"
    radius = "60mm"         # curvature fit's neighbourhood (default 60mm)
    grid = "5mm"            # spacing of the cached curvature grid (default 5mm)
    margin = "60mm"         # scan kept around the part (default: the radius)
    fixture = true          # remove the plane the part lies on (default true)
    fixture_threshold = "3mm"
    drop_invalid = false    # drop non-finite returns instead of refusing the file
    reference = "part.stl"  # optional CAD model (part frame, in reference_unit): ICP refines
    reference_unit = "mm"   # default: unit

    [part.transform]        # scanner frame -> part frame, or [[part.fiducials]] instead
    rotation = ["170deg", "10deg", "30deg"]   # Euler angles about `axes`; or `matrix`
    axes = "xyz"                              # scipy's convention (lowercase: extrinsic)
    translation = ["120mm", "-50mm", "550mm"]

    [[part.fiducials]]      # three or more
    scan = ["-12.1mm", "40.3mm", "512.7mm"]   # where the scan shows it
    part = ["-180mm", "-60mm", "-45mm"]       # where it is on the part

With neither a transform nor fiducials, the scan is taken as already in the part frame.
Every key is checked as every part table's are; a file that cannot be read, a transform that
is not rigid or fiducials on a line are a :class:`~teleosand.errors.FieldError` naming the key.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import FieldError, FileFormatError, InvalidParameterError
from ..geometry import ScannedPart
from ..geometry.io import read_mesh, read_points
from ..geometry.registration import RegisteredScan, RigidTransform, register_scan
from .reader import Fields
from .units import parse_quantity

__all__ = [
    "SCAN_UNITS",
    "ScanPart",
    "read_registered_scan",
    "read_scan_part",
    "registration_keys",
]

#: The length units a scan file may be written in.
SCAN_UNITS = ("m", "mm", "cm", "in")


class ScanPart(ScannedPart):
    """A :class:`~teleosand.geometry.ScannedPart` read from a part table of kind ``scan``.

    Attributes
    ----------
    scan : RegisteredScan
        The registered, cropped scan and what was done to it.
    table : dict
        The part table with SI values, the file's resolved path and its SHA-256 (what
        :func:`~teleosand.files.part.part_table` reports, for records).
    """

    scan: RegisteredScan
    table: dict[str, Any]

    def __init__(
        self, scan: RegisteredScan, table: dict[str, Any], length: float, width: float,
        **options: Any,
    ) -> None:  # fmt: skip
        super().__init__(scan.points, length, width, **options)
        self.scan = scan
        self.table = table


def _path(t: Fields, key: str, base: Path | None) -> Path:
    name = t.text(key)
    p = Path(name)
    return p if base is None or p.is_absolute() else base / p


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _transform(t: Fields) -> RigidTransform:
    translation = t.vector("translation", "m") if t.has("translation") else (0.0, 0.0, 0.0)
    if t.has("matrix"):
        if t.has("rotation"):
            raise t.error("rotation", t.raw("rotation"), "absent when matrix is given")
        rows = t.raw("matrix")
        ok = isinstance(rows, list) and len(rows) == 3
        ok = ok and all(isinstance(r, list) and len(r) == 3 for r in rows)
        if not ok or not all(isinstance(v, int | float) for r in rows for v in r):
            raise t.error("matrix", rows, "a 3 x 3 rotation matrix of plain numbers")
        try:
            return RigidTransform(np.array(rows, dtype=np.float64), np.asarray(translation))
        except InvalidParameterError as err:
            raise t.error("matrix", rows, err.allowed) from None
    axes = t.text("axes", "xyz")
    angles = t.vector("rotation", "rad", len(axes)) if t.has("rotation") else (0.0,) * len(axes)
    try:
        return RigidTransform.from_euler(axes, angles, translation)
    except InvalidParameterError as err:
        raise t.error("axes", axes, err.allowed) from None


def registration_keys(
    t: Fields,
) -> tuple[RigidTransform | None, tuple[NDArray[np.float64], NDArray[np.float64]] | None]:
    """The table's ``[transform]`` or ``[[fiducials]]`` (see the module): (transform, None),
    (None, (scan points, part points)) in m, or (None, None) for a scan in the part frame."""
    if t.has("transform") and t.has("fiducials"):
        raise t.error("fiducials", "given with a transform", "absent when transform is given")
    if t.has("transform"):
        sub = t.sub("transform")
        transform = _transform(sub)
        sub.finish()
        return transform, None
    if t.has("fiducials"):
        entries = t.tables("fiducials")
        scan_pts, part_pts = [], []
        for e in entries:
            scan_pts.append(e.vector("scan", "m"))
            part_pts.append(e.vector("part", "m"))
            e.finish()
        return None, (np.array(scan_pts).reshape(-1, 3), np.array(part_pts).reshape(-1, 3))
    return None, None


def read_scan_part(t: Fields, length: float, width: float, base: Path | None) -> ScanPart:
    """The part of a ``kind = "scan"`` table (see the module), its ``kind``, ``length`` and
    ``width`` already read; ``base`` is the folder relative paths start from."""
    scan, table = read_registered_scan(t, length, width, base)
    try:
        return ScanPart(scan, table, length, width, radius=table["radius"], spacing=table["grid"])
    except InvalidParameterError as err:
        raise FieldError(t.name("file"), t.raw("file"), f"{err.allowed}", source=t.source) from None


def read_registered_scan(
    t: Fields, length: float, width: float, base: Path | None
) -> tuple[RegisteredScan, dict[str, Any]]:
    """The registered scan of a ``kind = "scan"`` table and its record, as
    :func:`read_scan_part` reads them but without the part's curvature fit (the scan alone,
    for what compares it with a nominal part: an excess map)."""
    path = _path(t, "file", base)
    unit = t.text("unit", "m", choices=SCAN_UNITS)
    scale = parse_quantity(f"1{unit}", "m")
    radius = t.quantity("radius", "m", "60mm", low=0.0, strict=True)
    spacing = t.quantity("grid", "m", "5mm", low=0.0, strict=True)
    margin = t.quantity("margin", "m", radius, low=0.0)
    fixture = t.flag("fixture", True)
    threshold = t.quantity("fixture_threshold", "m", "3mm", low=0.0, strict=True)
    drop_invalid = t.flag("drop_invalid", False)
    transform, fiducials = registration_keys(t)
    reference = None
    ref_path = None
    if t.has("reference"):
        ref_path = _path(t, "reference", base)
        ref_unit = t.text("reference_unit", unit, choices=SCAN_UNITS)
        try:
            reference = read_mesh(ref_path, scale=parse_quantity(f"1{ref_unit}", "m"))
        except FileFormatError as err:
            raise t.error("reference", t.raw("reference"), f"a mesh of the part ({err})") from None
    elif t.has("reference_unit"):
        raise t.error("reference_unit", t.raw("reference_unit"), "absent without reference")
    try:
        points = read_points(path, scale=scale, drop_invalid=drop_invalid)
    except FileFormatError as err:
        raise t.error("file", t.raw("file"), f"a point cloud or mesh file ({err})") from None
    except InvalidParameterError as err:  # non-finite points
        raise t.error("file", t.raw("file"), f"{err.allowed} ({err.value})") from None
    try:
        scan = register_scan(
            points, length, width, transform=transform, fiducials=fiducials,
            reference=reference, margin=margin, remove_fixture=fixture,
            fixture_threshold=threshold,
        )  # fmt: skip
    except InvalidParameterError as err:
        key = "fiducials" if err.name.startswith("fiducials") else "file"
        if err.name == "initial":
            key = "reference"
        raise t.error(key, t.raw(key), f"{err.allowed} ({err.name}: {err.value})") from None
    table: dict[str, Any] = {
        "kind": "scan",
        "length": length,
        "width": width,
        "file": str(path.resolve()),
        "sha256": _sha256(path),
        "unit": unit,
        "radius": radius,
        "grid": spacing,
        "margin": margin,
        "fixture": fixture,
        "registration": scan.registration.summary(),
        "transform": scan.registration.transform.matrix().tolist(),
    }
    if ref_path is not None:
        table["reference"] = str(ref_path.resolve())
    return scan, table
