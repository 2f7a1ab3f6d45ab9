"""Readers for the files scanners write: PLY and PCD point clouds, PLY/STL/OBJ meshes.

PLY, STL and OBJ go through trimesh; PCD (the Point Cloud Library's format, binary, binary
compressed and ASCII) through pypcd4. Every reader returns float64 arrays in metres;
``scale`` converts files written in another unit (0.001 for millimetres).

A file that does not exist, is empty, has an unsupported suffix, does not parse, or holds no
points raises :class:`~teleosand.geometry.ScanFormatError` naming the file. Non-finite
points (the NaN returns of organised depth clouds) raise
:class:`~teleosand.geometry.ScanError` unless ``drop_invalid`` is set.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ScanError, ScanFormatError
from ..extras import optional_imports

__all__ = ["MESH_FORMATS", "POINT_FORMATS", "Mesh", "read_mesh", "read_points"]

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


def read_mesh(path: str | Path, *, scale: float = 1.0) -> Mesh:
    """A triangle mesh from PLY, STL or OBJ, vertices in m (``scale`` as for
    :func:`read_points`)."""
    p = Path(path)
    _suffix(p, MESH_FORMATS)
    loaded = _load_trimesh(p, "mesh")
    faces = getattr(loaded, "faces", None)
    if faces is None or len(faces) == 0:
        raise ScanFormatError(f"{p}: holds no triangles (use read_points for a point cloud)")
    vertices = np.asarray(loaded.vertices, dtype=np.float64)
    if not np.isfinite(vertices).all():
        raise ScanError("mesh.vertices", f"{p} with non-finite vertices", "finite coordinates")
    return Mesh(vertices * scale, np.asarray(faces, dtype=np.int64))
