"""Readers for the files scanners write: PLY and PCD point clouds, PLY/STL/OBJ meshes.

PLY, STL and OBJ go through trimesh; PCD (the Point Cloud Library's format, binary, binary
compressed and ASCII) through pypcd4. Every reader returns float64 arrays in metres;
``scale`` converts files written in another unit (0.001 for millimetres).

A file that does not exist, is empty, has an unsupported suffix, does not parse, or holds no
points raises :class:`~teleosand.geometry.ScanFormatError` naming the file. Non-finite
points (the NaN returns of organised depth clouds) raise
:class:`~teleosand.geometry.ScanError` unless ``drop_invalid`` is set; a mesh then loses its
non-finite vertices and the triangles that use them.

:func:`read_scan` is what the command line and :meth:`ScannedPart.from_file
<teleosand.geometry.ScannedPart.from_file>` read: a mesh where the file holds triangles (their
normals tell the part's sides apart), the points otherwise. :func:`check_scale` refuses a scan
whose size and spacing say it was read in the wrong unit, and names the likely one.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ScanError, ScanFormatError
from ..extras import optional_imports

__all__ = [
    "MESH_FORMATS",
    "POINT_FORMATS",
    "Mesh",
    "check_scale",
    "read_mesh",
    "read_points",
    "read_scan",
]

POINT_FORMATS = (".ply", ".pcd", ".stl", ".obj")
MESH_FORMATS = (".ply", ".stl", ".obj")


@dataclass(frozen=True, slots=True)
class Mesh:
    """A triangle mesh: ``vertices`` (N, 3) in m and ``faces`` (M, 3) vertex indices."""

    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]

    def vertex_normals(self) -> NDArray[np.float64]:
        """Area-weighted unit normals at the vertices, oriented as the faces are wound."""
        v, f = self.vertices, self.faces
        face_n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        normals = np.zeros_like(v)
        for corner in range(3):
            np.add.at(normals, f[:, corner], face_n)
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        unit = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
        return np.asarray(unit, dtype=np.float64)


def _suffix(path: Path, allowed: tuple[str, ...]) -> str:
    if not path.is_file():
        raise ScanFormatError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix not in allowed:
        raise ScanFormatError(
            f"{path}: unsupported format {suffix or '(none)'}; supported: {', '.join(allowed)}"
        )
    if path.stat().st_size == 0:
        raise ScanFormatError(f"{path}: the file is empty")
    return suffix


def _cause(err: Exception) -> str:
    """The first line of a library's error, for a message about the file."""
    lines = str(err).strip().splitlines()
    first = lines[0] if lines else ""
    return f"{type(err).__name__}: {first[:160]}" if first else type(err).__name__


def _load_trimesh(path: Path, force: str | None) -> Any:
    with optional_imports("scan"):  # heavy imports, kept to where they are needed
        # trimesh imports charset_normalizer only for an ASCII STL or OBJ that is not UTF-8,
        # inside load(): imported here, its absence is a missing extra, not a "bad file".
        import charset_normalizer  # noqa: F401
        import trimesh

    try:
        # ``force="mesh"`` merges an OBJ's groups into one mesh instead of a Scene.
        return trimesh.load(path, force=force, process=False)
    except Exception as err:  # trimesh raises many types for malformed files
        raise ScanFormatError(
            f"{path}: not a readable {path.suffix[1:].upper()} file ({_cause(err)})"
        ) from err


def _finite(pts: NDArray[np.float64], path: Path, drop_invalid: bool) -> NDArray[np.float64]:
    bad = ~np.isfinite(pts).all(axis=1)
    if not bad.any():
        return pts
    if not drop_invalid:
        raise ScanError(
            "points",
            f"{path} with {int(bad.sum())} non-finite points of {pts.shape[0]}",
            "finite coordinates (read with drop_invalid=True to drop invalid returns)",
        )
    kept = pts[~bad]
    if kept.shape[0] == 0:
        raise ScanError("points", f"{path} with no finite point", "at least one finite point")
    return kept


def read_points(
    path: str | Path, *, scale: float = 1.0, drop_invalid: bool = False
) -> NDArray[np.float64]:
    """Points (N, 3), m, of a PLY/PCD point cloud or of a PLY/STL/OBJ mesh's vertices.

    Parameters
    ----------
    path : str or Path
        The file; the format is told by its suffix.
    scale : float
        Metres per file unit (0.001 for a file in mm).
    drop_invalid : bool
        Drop non-finite points (no-return pixels) instead of raising.

    Examples
    --------
    >>> import tempfile, trimesh
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = trimesh.PointCloud([[0, 0, 0], [1, 2, 3]]).export(f"{d}/scan.ply")
    ...     read_points(f"{d}/scan.ply", scale=1e-3).tolist()
    [[0.0, 0.0, 0.0], [0.001, 0.002, 0.003]]
    """
    p = Path(path)
    suffix = _suffix(p, POINT_FORMATS)
    if suffix == ".pcd":
        with optional_imports("scan"):
            from pypcd4.pypcd4 import PointCloud  # where it is defined (and typed)

        try:
            cloud = PointCloud.from_path(p)
            pts = np.asarray(cloud.numpy(("x", "y", "z")), dtype=np.float64)
        except Exception as err:  # pypcd4 raises ValueError, KeyError, struct.error ...
            raise ScanFormatError(
                f"{p}: not a readable PCD file with x, y, z fields ({_cause(err)})"
            ) from err
    else:
        loaded = _load_trimesh(p, None if suffix == ".ply" else "mesh")
        vertices = getattr(loaded, "vertices", None)
        if vertices is None:
            raise ScanFormatError(f"{p}: holds no points (trimesh read a {type(loaded).__name__})")
        pts = np.asarray(vertices, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[0] == 0 or pts.shape[1] != 3:
        raise ScanFormatError(f"{p}: holds no points (is it a {suffix[1:].upper()} file?)")
    return _finite(pts, p, drop_invalid) * scale


def read_mesh(path: str | Path, *, scale: float = 1.0, drop_invalid: bool = False) -> Mesh:
    """A triangle mesh from PLY, STL or OBJ, vertices in m (``scale`` as for
    :func:`read_points`); ``drop_invalid`` drops non-finite vertices and their triangles.

    Examples
    --------
    >>> import tempfile, trimesh
    >>> box = trimesh.creation.box(extents=(100.0, 50.0, 10.0))
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = box.export(f"{d}/box.stl")
    ...     mesh = read_mesh(f"{d}/box.stl", scale=1e-3)
    >>> np.ptp(mesh.vertices, axis=0).round(6).tolist(), mesh.faces.shape
    ([0.1, 0.05, 0.01], (12, 3))
    """
    p = Path(path)
    _suffix(p, MESH_FORMATS)
    loaded = _load_trimesh(p, "mesh")
    faces = getattr(loaded, "faces", None)
    if faces is None or len(faces) == 0:
        raise ScanFormatError(f"{p}: holds no triangles (use read_points for a point cloud)")
    vertices = np.asarray(loaded.vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    bad = np.asarray(~np.isfinite(vertices).all(axis=1), dtype=bool)
    if bad.any():
        if not drop_invalid:
            raise ScanError(
                "mesh.vertices",
                f"{p} with {int(bad.sum())} non-finite vertices of {vertices.shape[0]}",
                "finite coordinates (drop_invalid=True drops them and their triangles)",
            )
        f = f[~bad[f].any(axis=1)]
        if f.shape[0] == 0:
            raise ScanError("mesh.vertices", f"{p} with no triangle of finite vertices",
                            "at least one triangle of finite vertices")  # fmt: skip
        new_index = np.cumsum(~bad) - 1
        vertices, f = vertices[~bad], new_index[f]
    return Mesh(vertices * scale, f)


def read_scan(
    path: str | Path, *, scale: float = 1.0, drop_invalid: bool = False
) -> Mesh | NDArray[np.float64]:
    """A scan file as a :class:`Mesh` where it holds triangles (STL, OBJ, a PLY with faces),
    else as its points (N, 3); ``scale`` and ``drop_invalid`` as for :func:`read_points`."""
    p = Path(path)
    suffix = _suffix(p, POINT_FORMATS)
    if suffix in (".stl", ".obj"):
        return read_mesh(p, scale=scale, drop_invalid=drop_invalid)
    if suffix == ".ply":
        try:
            return read_mesh(p, scale=scale, drop_invalid=drop_invalid)
        except ScanFormatError as err:
            if "no triangles" not in str(err):
                raise
    return read_points(p, scale=scale, drop_invalid=drop_invalid)


# Units a scan may be written in, m per unit, and the sizes a part scanned in metres has.
_UNITS = {"mm": 1e-3, "cm": 1e-2, "in": 0.0254, "m": 1.0}
_PART_SIZE = (0.01, 10.0)  # m: across its largest extent


def check_scale(points: NDArray[np.float64], radius: float, *, unit: str = "m") -> None:
    """Refuse points whose size and spacing say they are in another unit than the one they
    were read in (``unit``), with ``radius`` (m) the neighbourhood a fit will use.

    A part measures between 1 cm and 10 m across, and a ``radius`` ball on its scan holds
    dozens of points. A scan in millimetres read as metres is 1000 times too large, with its
    points metres apart, and no fit finds neighbours; this says so, with the likely unit.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> scan_mm = rng.uniform(-150.0, 150.0, (5000, 3)) * [1, 1, 0.1]  # a 300 mm part in mm
    >>> try:
    ...     check_scale(scan_mm, 0.06)
    ... except ScanError as err:
    ...     print(str(err).split("; ")[-1])
    it looks like mm: read it in mm (scale=0.001, --file-unit mm)
    >>> check_scale(scan_mm * 1e-3, 0.06)   # the same scan in m
    """
    from scipy.spatial import cKDTree

    pts = np.asarray(points, dtype=np.float64)
    size = float(np.linalg.norm(np.ptp(pts, axis=0))) if pts.shape[0] else 0.0
    sample = pts[:: max(1, pts.shape[0] // 2000)]
    spacing = 0.0
    if sample.shape[0] >= 2:
        spacing = float(np.median(cKDTree(pts).query(sample, k=2)[0][:, 1]))
    if _PART_SIZE[0] <= size <= _PART_SIZE[1] and spacing <= 0.5 * radius:
        return
    if size == 0.0:
        return  # a single point or a heap of one: the fit says why it cannot use it
    here = _UNITS.get(unit, 1.0)
    likely = [
        name
        for name, factor in _UNITS.items()
        if name != unit
        and _PART_SIZE[0] <= size * factor / here <= _PART_SIZE[1]
        and spacing * factor / here <= 0.5 * radius
    ]
    hint = (
        f"; it looks like {likely[0]}: read it in {likely[0]} "
        f"(scale={_UNITS[likely[0]]:g}, --file-unit {likely[0]})"
        if likely
        else "; check the file's unit and the radius"
    )
    raise ScanError(
        "points",
        f"a scan {size:.3g} m across, its points {spacing:.2g} m apart (read in {unit})",
        f"a part {_PART_SIZE[0]:g}-{_PART_SIZE[1]:g} m across, sampled finer than half the "
        f"{radius * 1e3:g} mm radius{hint}",
    )
