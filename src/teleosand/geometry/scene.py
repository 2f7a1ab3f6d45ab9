"""A synthetic scan as a scanner delivers it: a workpiece on a fixture, in the scanner's frame.

The workpiece is a block whose top is a :class:`~teleosand.geometry.synthetic.Surface` (the
part frame's height field) over ``length x width``, standing ``thickness`` above the lowest
point of its top on a flat fixture that the scan sees around it. A
:class:`~teleosand.geometry.synthetic.DepthCamera` above the part samples the scene (the
fixture where the top is absent) with its range noise; the points are then expressed in the
scanner's own frame by an arbitrary rigid ``pose`` (part frame to scanner frame), and a few
fiducials on the fixture are given in both frames with the scan's noise. :func:`workpiece_mesh`
is the block's closed triangle mesh in the part frame: its CAD model, for ICP.

This is what ``scripts/make_example_scan.py`` writes, and what the registration tests and
``scripts/registration_study.py`` measure against the known pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .io import Mesh
from .registration import RigidTransform
from .synthetic import DepthCamera, Surface

__all__ = ["FixtureScan", "fixture_scan", "random_pose", "workpiece_mesh"]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class FixtureScan:
    """A synthetic scan and the truth behind it.

    Attributes
    ----------
    points : ndarray
        The scan, scanner frame, m.
    pose : RigidTransform
        Part frame to scanner frame (so ``pose.inverse()`` registers the scan).
    fiducials_scan, fiducials_part : ndarray
        The fiducials as found in the scan (with noise) and in the part frame, (n, 3), m.
    fixture_height : float
        Height of the fixture plane in the part frame, m.
    """

    points: Array
    pose: RigidTransform
    fiducials_scan: Array
    fiducials_part: Array
    fixture_height: float


def random_pose(rng: np.random.Generator) -> RigidTransform:
    """An arbitrary pose of the part in the scanner's frame (part frame to scanner frame):
    any rotation, the part's origin 0.3-0.7 m from the scanner in any direction."""
    from scipy.spatial.transform import Rotation

    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    rotation = Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()
    return RigidTransform(rotation, rng.uniform(0.3, 0.7) * direction)


def _fixture_height(surface: Surface, length: float, width: float, thickness: float) -> float:
    x, y = np.meshgrid(
        np.linspace(-length / 2, length / 2, 81), np.linspace(-width / 2, width / 2, 41)
    )
    return float(np.nanmin(surface.height(x, y))) - thickness


def fixture_scan(
    surface: Surface,
    length: float,
    width: float,
    pose: RigidTransform,
    *,
    camera: DepthCamera,
    rng: np.random.Generator,
    thickness: float = 0.02,
    fixture_margin: float = 0.04,
    fiducial_sigma: float | None = None,
) -> FixtureScan:
    """A scan of the block ``length x width`` (m) topped by ``surface``, on its fixture.

    Parameters
    ----------
    surface : Surface
        The top, in the part frame.
    length, width : float
        The block's size, m, centred on the origin.
    pose : RigidTransform
        Part frame to scanner frame.
    camera : DepthCamera
        Spacing and range noise of the scan (it looks down the part frame's z).
    rng : numpy.random.Generator
    thickness : float
        The block's height above the fixture under its lowest top point, m.
    fixture_margin : float
        How much fixture the scan sees around the block, m.
    fiducial_sigma : float, optional
        Standard deviation of each fiducial coordinate as found in the scan, m (default the
        camera's ``sigma``).

    Examples
    --------
    >>> from teleosand.geometry.synthetic import Quadric
    >>> pose = RigidTransform.from_euler("xyz", [170, 10, 30], [0.1, 0, 0.5], degrees=True)
    >>> s = fixture_scan(Quadric(2.0, 1.0), 0.2, 0.1, pose, rng=np.random.default_rng(0),
    ...                  camera=DepthCamera(sigma=0.0, spacing=4e-3))
    >>> part = s.pose.inverse().apply(s.points)
    >>> bool(abs(part[:, 2].min() - s.fixture_height) < 1e-12), s.fiducials_scan.shape
    (True, (4, 3))
    """
    base = _fixture_height(surface, length, width, thickness)

    class _Scene(Surface):
        @property
        def label(self) -> str:
            return "workpiece on a fixture"

        def derivatives(self, x, y):  # type: ignore[no-untyped-def]
            d = surface.derivatives(x, y)
            on = (np.abs(x) <= 0.5 * length) & (np.abs(y) <= 0.5 * width)
            z = np.where(on, d[0], base)
            return (z, *(np.where(on, v, 0.0) for v in d[1:]))

    half_x, half_y = 0.5 * length + fixture_margin, 0.5 * width + fixture_margin
    pts = camera.scan(_Scene(), half_x, half_y, rng=rng)
    # Fiducials: four markers on the fixture, at its corners.
    cx, cy = half_x - 0.01, half_y - 0.01
    fid = np.array([[cx, cy, base], [-cx, cy, base], [-cx, -cy, base], [cx, -cy, base]])
    sigma = camera.sigma if fiducial_sigma is None else fiducial_sigma
    seen = pose.apply(fid) + sigma * rng.standard_normal(fid.shape)
    return FixtureScan(pose.apply(pts), pose, seen, fid, base)


def workpiece_mesh(
    surface: Surface, length: float, width: float, *, thickness: float = 0.02, step: float = 2e-3
) -> Mesh:
    """The closed mesh (part frame, m, outward normals) of the block of :func:`fixture_scan`:
    its CAD model."""
    nx = max(2, round(length / step) + 1)
    ny = max(2, round(width / step) + 1)
    x, y = np.meshgrid(
        np.linspace(-length / 2, length / 2, nx), np.linspace(-width / 2, width / 2, ny)
    )
    base = _fixture_height(surface, length, width, thickness)
    top = np.column_stack([x.ravel(), y.ravel(), surface.height(x, y).ravel()])
    bottom = top.copy()
    bottom[:, 2] = base
    v = np.vstack([top, bottom])
    off = nx * ny

    def idx(i: int, j: int) -> int:
        return i * nx + j

    faces = []
    for i in range(ny - 1):
        for j in range(nx - 1):
            a, b, c, d = idx(i, j), idx(i, j + 1), idx(i + 1, j + 1), idx(i + 1, j)
            faces += [(a, b, c), (a, c, d)]  # top, counter-clockwise seen from +z
            faces += [(a + off, c + off, b + off), (a + off, d + off, c + off)]
    rim = (
        [idx(0, j) for j in range(nx - 1)]
        + [idx(i, nx - 1) for i in range(ny - 1)]
        + [idx(ny - 1, j) for j in range(nx - 1, 0, -1)]
        + [idx(i, 0) for i in range(ny - 1, 0, -1)]
    )
    for k, a in enumerate(rim):
        b = rim[(k + 1) % len(rim)]
        faces += [(a, a + off, b + off), (a, b + off, b)]
    return Mesh(v, np.asarray(faces, dtype=np.int64))
