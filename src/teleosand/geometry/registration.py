"""Registration: a scan in the scanner's frame brought into the part frame.

A :class:`~teleosand.geometry.ScannedPart` needs its points in the part frame: x along the
part, y across it, z towards the tool, the part centred on the origin of x and y. A scanner
sees the part in its own frame, and around the part the fixture it lies on. Three ways lead
from one frame to the other, each a :class:`RigidTransform` ``T`` with ``p_part = T(p_scan)``:

- **given**: a transform known from elsewhere (the robot's calibration, a CAD placement);
- **fiducials**: three or more points whose positions are known in both frames (marker
  spheres on the fixture, say), fitted in the least-squares sense (Kabsch's method, by
  :meth:`scipy.spatial.transform.Rotation.align_vectors`), with the residual reported;
- **reference mesh**: iterative closest points against the part's CAD model, from a first
  guess given by either of the above.

Then :func:`crop_to_part` keeps the part and one fit radius around it, and
:func:`remove_fixture_plane` drops the plane the part lies on. :func:`register_scan` does it
all in that order and reports what each step did (:class:`RegisteredScan`).

**Why point-to-plane ICP.** trimesh's ``registration.icp`` matches points to points: on the
smooth, gently curved parts sanded here each scan point then pulls towards the reference's
nearest *sample*, and the fit slides slowly along the surface. Minimising the distances to the
reference's tangent planes (Chen and Medioni's form, linearised in the small rotation of each
step) converges in a few iterations and is not biased by how finely the reference is sampled.
The reference is sampled (area-weighted, 1 sample per 0.5 mm² by default) once; nearest
samples come from a :class:`scipy.spatial.cKDTree`; pairs further than ``max_distance`` are
left out, so the fixture and anything not on the CAD model do not pull.

**What the surface alone fixes.** A part's top surface fixes its height and tilt well; its
position along the surface only through the difference of its curvatures (a sphere could
slide on itself; the thesis's parts have k1 != k2) and its rim, so those errors are larger
(``scripts/registration_study.py``). Sliding a part of constant curvature along itself does
not change the curvature the controller reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..checks import at_least
from ..errors import ScanError
from .curvature import _check_points
from .io import Mesh

__all__ = [
    "FixturePlane",
    "RegisteredScan",
    "Registration",
    "RigidTransform",
    "crop_to_part",
    "fit_fiducials",
    "refine_icp",
    "register_scan",
    "remove_fixture_plane",
]

Array = NDArray[np.float64]

#: Largest deviation of ``R^T R`` from the identity accepted as a rotation.
_ORTHONORMAL_TOL = 1e-6
#: Fiducials whose second spread (m) is below this are taken as collinear.
_MIN_SPREAD = 1e-3


def _matrix(name: str, value: Any, shape: tuple[int, ...], what: str) -> Array:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ScanError(name, value, what) from None
    if a.shape != shape or not np.all(np.isfinite(a)):
        shown = a.tolist() if a.size <= 16 else f"an array of shape {a.shape}"
        raise ScanError(name, shown, what)
    return a


@dataclass(frozen=True, slots=True)
class RigidTransform:
    """A rotation followed by a translation: ``p -> rotation @ p + translation``.

    Parameters
    ----------
    rotation : array_like, shape (3, 3)
        A proper rotation: orthonormal, determinant +1 (no reflection, no scale).
    translation : array_like, shape (3,)
        m.

    Raises
    ------
    ScanError
        The matrix is not a rotation (it scales, shears or mirrors), or a value is not finite.

    Examples
    --------
    >>> t = RigidTransform.from_euler("z", [90.0], [0.1, 0.0, 0.0], degrees=True)
    >>> (t.apply([[1.0, 0.0, 0.0]]).round(12) + 0.0).tolist()
    [[0.1, 1.0, 0.0]]
    >>> (t.inverse().apply(t.apply([[0.3, 0.2, 0.1]])).round(12) + 0.0).tolist()
    [[0.3, 0.2, 0.1]]
    >>> RigidTransform(np.diag([1.0, 1.0, 2.0]), np.zeros(3))
    Traceback (most recent call last):
    ...
    teleosand.errors.ScanError: rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]] \
is not allowed: rotation must be a proper rotation matrix (orthonormal, determinant +1): a \
rigid transform does not scale, shear or mirror (R^T R - I is off by 3)
    """

    rotation: Array
    translation: Array

    def __post_init__(self) -> None:
        r = _matrix("rotation", self.rotation, (3, 3), "a 3 x 3 rotation matrix, finite")
        t = _matrix("translation", self.translation, (3,), "three finite coordinates in m")
        off = float(np.max(np.abs(r.T @ r - np.eye(3))))
        if off > _ORTHONORMAL_TOL or np.linalg.det(r) <= 0.0:
            why = f"R^T R - I is off by {off:.3g}" if off > _ORTHONORMAL_TOL else "det R = -1"
            raise ScanError(
                "rotation",
                r.tolist(),
                "a proper rotation matrix (orthonormal, determinant +1): a rigid transform "
                f"does not scale, shear or mirror ({why})",
            )
        object.__setattr__(self, "rotation", r)
        object.__setattr__(self, "translation", t)

    @classmethod
    def identity(cls) -> RigidTransform:
        """The transform that changes nothing."""
        return cls(np.eye(3), np.zeros(3))

    @classmethod
    def from_matrix(cls, matrix: Any) -> RigidTransform:
        """From a 4 x 4 homogeneous matrix (translation in m, last row ``0 0 0 1``)."""
        m = _matrix("matrix", matrix, (4, 4), "a 4 x 4 homogeneous matrix, finite")
        if not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0], atol=1e-12):
            raise ScanError("matrix", m.tolist(), "a homogeneous matrix with last row 0 0 0 1")
        return cls(m[:3, :3], m[:3, 3])

    @classmethod
    def from_euler(
        cls, axes: str, angles: Any, translation: Any, *, degrees: bool = False
    ) -> RigidTransform:
        """Rotation by Euler ``angles`` about ``axes`` (scipy's convention: ``"xyz"``
        extrinsic, ``"XYZ"`` intrinsic), then ``translation`` (m)."""
        from scipy.spatial.transform import Rotation

        try:
            rot = Rotation.from_euler(axes, angles, degrees=degrees)
        except ValueError as err:
            raise ScanError("axes", axes, f"an Euler sequence such as 'xyz' ({err})") from None
        return cls(rot.as_matrix(), translation)

    def matrix(self) -> Array:
        """The 4 x 4 homogeneous matrix."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.translation
        return m

    def apply(self, points: Any) -> Array:
        """The points (N, 3), m, moved by the transform."""
        p = np.asarray(points, dtype=np.float64)
        return np.asarray(p @ self.rotation.T + self.translation)

    def inverse(self) -> RigidTransform:
        """The transform that undoes this one."""
        return RigidTransform(self.rotation.T, -self.rotation.T @ self.translation)

    def then(self, other: RigidTransform) -> RigidTransform:
        """This transform followed by ``other``."""
        return RigidTransform(
            other.rotation @ self.rotation, other.rotation @ self.translation + other.translation
        )

    def error_to(self, other: RigidTransform) -> tuple[float, float]:
        """How far this transform is from ``other``: (translation m, rotation rad) of
        ``other^-1`` then this, i.e. where the origin of ``other``'s target frame lands and
        the angle of the rotation left over.

        Examples
        --------
        >>> a = RigidTransform.from_euler("x", [2.0], [0.0, 0.0, 0.001], degrees=True)
        >>> d, angle = a.error_to(RigidTransform.identity())
        >>> round(d * 1e3, 6), round(math.degrees(angle), 6)
        (1.0, 2.0)
        """
        e = other.inverse().then(self)
        c = 0.5 * (float(np.trace(e.rotation)) - 1.0)
        return float(np.linalg.norm(e.translation)), math.acos(min(1.0, max(-1.0, c)))


@dataclass(frozen=True, slots=True)
class Registration:
    """How a scan was brought into the part frame.

    Attributes
    ----------
    transform : RigidTransform
        Scanner frame to part frame: ``p_part = transform.apply(p_scan)``.
    method : str
        ``"given"``, ``"fiducials"`` or ``"icp"`` (the last step taken).
    residual : float
        RMS distance, m: of the fiducials after the fit (``fiducials``), of the scan's
        paired points from the reference surface (``icp``); 0 for ``given``.
    max_residual : float
        The largest of those distances, m.
    pairs : int
        Fiducial pairs, or the scan points paired with the reference in the last iteration.
    iterations : int
        ICP iterations (0 otherwise).
    initial : Registration or None
        The registration ICP started from.
    """

    transform: RigidTransform
    method: str
    residual: float = 0.0
    max_residual: float = 0.0
    pairs: int = 0
    iterations: int = 0
    initial: Registration | None = None

    def summary(self) -> str:
        """One line for a report."""
        if self.method == "given":
            return "given transform"
        if self.method == "fiducials":
            return (
                f"{self.pairs} fiducials, residual {self.residual * 1e3:.3g} mm RMS "
                f"(max {self.max_residual * 1e3:.3g} mm)"
            )
        start = f" from {self.initial.summary()}" if self.initial is not None else ""
        return (
            f"ICP against the reference, {self.iterations} iterations, {self.pairs} pairs, "
            f"residual {self.residual * 1e3:.3g} mm RMS{start}"
        )


def fit_fiducials(scan: Any, part: Any) -> Registration:
    """The rigid transform that best maps fiducials seen in the scan onto their part
    positions, in the least-squares sense (Kabsch).

    Parameters
    ----------
    scan : array_like, shape (n, 3)
        The fiducials in the scanner's frame, m.
    part : array_like, shape (n, 3)
        The same fiducials, in the same order, in the part frame, m.

    Returns
    -------
    Registration
        ``method = "fiducials"``, with the RMS and largest distance of the mapped fiducials
        from their part positions.

    Raises
    ------
    ScanError
        Fewer than three pairs, the lists of different lengths, non-finite values, or the
        fiducials on one line (or one point): then a rotation about that line is free.

    Examples
    --------
    >>> part = np.array([[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1], [0.1, 0.1, 0.0]])
    >>> pose = RigidTransform.from_euler("zyx", [30, 20, 10], [0.2, -0.1, 0.5], degrees=True)
    >>> fit = fit_fiducials(pose.inverse().apply(part), part)
    >>> fit.pairs, fit.residual < 1e-12, fit.transform.error_to(pose)[1] < 1e-6
    (4, True, True)
    >>> fit_fiducials(part[:2], part[:2])
    Traceback (most recent call last):
    ...
    teleosand.errors.ScanError: fiducials = '2 pairs' is not allowed: fiducials must be at \
least three pairs of points (scanner frame, part frame), not all on one line
    """
    from scipy.spatial.transform import Rotation

    allowed = "at least three pairs of points (scanner frame, part frame), not all on one line"
    try:
        a = np.asarray(scan, dtype=np.float64)
        b = np.asarray(part, dtype=np.float64)
    except (TypeError, ValueError):
        raise ScanError("fiducials", "unreadable", allowed) from None
    if a.ndim != 2 or a.shape[1:] != (3,) or b.shape != a.shape:
        raise ScanError("fiducials", f"arrays of shapes {a.shape} and {b.shape}", allowed)
    if a.shape[0] < 3:
        raise ScanError("fiducials", f"{a.shape[0]} pairs", allowed)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ScanError("fiducials", "non-finite coordinates", allowed)
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    for name, c, pts in (("scan", ca, a), ("part", cb, b)):
        s = np.linalg.svd(pts - c, compute_uv=False)
        if s[1] < _MIN_SPREAD:
            raise ScanError(
                f"fiducials.{name}",
                f"points within {s[1] * 1e3:.3g} mm of one line",
                f"{allowed} (spread >= {_MIN_SPREAD * 1e3:g} mm across the line)",
            )
    rot, _ = Rotation.align_vectors(b - cb, a - ca)
    r = rot.as_matrix()
    transform = RigidTransform(r, cb - r @ ca)
    d = np.linalg.norm(transform.apply(a) - b, axis=1)
    return Registration(
        transform,
        "fiducials",
        residual=float(np.sqrt(np.mean(d * d))),
        max_residual=float(d.max()),
        pairs=int(a.shape[0]),
    )


def _sample_surface(
    mesh: Mesh, density: float, rng: np.random.Generator
) -> tuple[Array, NDArray[np.int64]]:
    """Area-weighted random points on the mesh and their faces."""
    v, f = mesh.vertices, mesh.faces
    e1, e2 = v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
    cross = np.cross(e1, e2)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    total = float(area.sum())
    if not total > 0.0:
        raise ScanError("reference", "a mesh of zero area", "a triangle mesh of the part")
    n = int(min(max(total * density, 1000), 2_000_000))
    face = rng.choice(f.shape[0], size=n, p=area / total)
    u, w = rng.random(n), rng.random(n)
    flip = u + w > 1.0
    u, w = np.where(flip, 1.0 - u, u), np.where(flip, 1.0 - w, w)
    pts = v[f[face, 0]] + u[:, None] * e1[face] + w[:, None] * e2[face]
    return pts, np.asarray(face, dtype=np.int64)


def refine_icp(
    points: Any,
    reference: Mesh,
    initial: Registration | RigidTransform,
    *,
    max_distance: float = 5e-3,
    iterations: int = 50,
    tolerance: float = 1e-7,
    max_points: int = 30_000,
    density: float = 2e6,
    seed: int = 0,
    fiducials: tuple[Any, Any] | None = None,
) -> Registration:
    """Refine a registration by point-to-plane iterative closest points against a mesh.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        The scan in the scanner's frame, m.
    reference : Mesh
        The part's model (a CAD STL read with :func:`~teleosand.geometry.read_mesh`) in the
        part frame, m.
    initial : Registration or RigidTransform
        The first guess, scanner to part frame: ICP finds the nearest fit, so this must be
        within about ``max_distance`` of the truth.
    max_distance : float
        Pairs further apart than this, m, are left out (the fixture, clutter).
    iterations : int
        At most this many iterations.
    tolerance : float
        Stop when a step moves the points by less than this, m (rotation times the scan's
        size, plus translation).
    max_points : int
        At most this many scan points take part (an evenly spread subset).
    density : float
        Reference samples per m² of its surface (default 2 per mm²).
    seed : int
        Seed of the reference's sampling and of the subset.
    fiducials : (array_like, array_like), optional
        Fiducials in the scanner's and the part frame, (n, 3) each, m, kept in the fit: each
        coordinate counts as one more paired distance, so they hold the directions the
        surface barely fixes (along a gently curved part, its turn about the normal).

    Returns
    -------
    Registration
        ``method = "icp"``; ``residual`` the RMS distance of the paired points from the
        reference's tangent planes, ``initial`` the first guess.

    Raises
    ------
    ScanError
        Fewer than six scan points lie within ``max_distance`` of the reference at the first
        guess (the guess is too far off, or the scan is not of this part).
    """
    from scipy.spatial import cKDTree
    from scipy.spatial.transform import Rotation

    pts = _check_points(points)
    max_distance = at_least("max_distance", max_distance, "m", strict=True, error=ScanError)
    start = initial if isinstance(initial, Registration) else Registration(initial, "given")
    rng = np.random.default_rng(seed)
    if pts.shape[0] > max_points:
        pts = pts[rng.choice(pts.shape[0], size=max_points, replace=False)]
    ref, faces = _sample_surface(reference, density, rng)
    triangles = reference.vertices[reference.faces]
    face_normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    face_normals /= np.maximum(np.linalg.norm(face_normals, axis=1), 1e-300)[:, None]
    tree = cKDTree(ref)
    size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    t = start.transform
    fid_scan = fid_part = np.zeros((0, 3))
    if fiducials is not None:
        fid_scan, fid_part = (np.asarray(f, dtype=np.float64).reshape(-1, 3) for f in fiducials)
    limit = max_distance
    residual, worst, pairs, done = math.nan, math.nan, 0, 0
    for done in range(1, iterations + 1):  # noqa: B007 (done is reported)
        p = t.apply(pts)
        dist, j = tree.query(p, distance_upper_bound=limit)
        near = np.isfinite(dist)
        pairs = int(near.sum())
        if pairs < 6:
            raise ScanError(
                "initial",
                f"a guess that leaves {pairs} scan points within {limit * 1e3:g} mm of the "
                "reference",
                "a first guess within about max_distance of the fit (check the transform "
                "or fiducials, the file's unit, and that the reference is this part's model)",
            )
        pn, face = p[near], faces[j[near]]
        diff, n = pn - ref[j[near]], face_normals[face]
        r = np.einsum("ij,ij->i", diff, n)
        A = np.column_stack([np.cross(pn, n), n])
        rhs = -r
        if fid_scan.shape[0]:
            f = t.apply(fid_scan)
            rows = np.zeros((3 * f.shape[0], 6))
            for k, pf in enumerate(f):  # d(R p + t) = omega x p + dt
                rows[3 * k : 3 * k + 3, :3] = -np.array(
                    [[0.0, -pf[2], pf[1]], [pf[2], 0.0, -pf[0]], [-pf[1], pf[0], 0.0]]
                )
                rows[3 * k : 3 * k + 3, 3:] = np.eye(3)
            A = np.vstack([A, rows])
            rhs = np.concatenate([rhs, (fid_part - f).ravel()])
        x, *_ = np.linalg.lstsq(A, rhs, rcond=None)
        step = RigidTransform(Rotation.from_rotvec(x[:3]).as_matrix(), x[3:])
        t = t.then(step)
        residual = float(np.sqrt(np.mean(r * r)))
        worst = float(np.abs(r).max())
        if float(np.linalg.norm(x[:3])) * size + float(np.linalg.norm(x[3:])) < tolerance:
            break
    return Registration(
        t, "icp", residual=residual, max_residual=worst, pairs=pairs, iterations=done,
        initial=start,
    )  # fmt: skip


def crop_to_part(points: Any, length: float, width: float, margin: float) -> Array:
    """The points (part frame, m) over the part and ``margin`` around it: ``|x| <= length/2 +
    margin``, ``|y| <= width/2 + margin``.

    Examples
    --------
    >>> crop_to_part([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0]], 0.25, 0.06, 0.06).tolist()
    [[0.0, 0.0, 0.0]]
    """
    p = _check_points(points)
    keep = (np.abs(p[:, 0]) <= 0.5 * length + margin) & (np.abs(p[:, 1]) <= 0.5 * width + margin)
    return np.ascontiguousarray(p[keep])


@dataclass(frozen=True, slots=True)
class FixturePlane:
    """The plane a part lies on: ``normal . p = offset`` (unit normal towards the tool), and
    how many points were removed with it."""

    normal: Array
    offset: float
    removed: int
    rms: float = field(default=0.0)

    def height(self, points: Any) -> Array:
        """Signed distance of the points above the plane, m."""
        return np.asarray(np.asarray(points, dtype=np.float64) @ self.normal - self.offset)


def _plane_ransac(
    p: Array, threshold: float, rng: np.random.Generator, trials: int
) -> tuple[Array, float, NDArray[np.bool_]] | None:
    """The plane with most points within ``threshold`` (normal within 30 deg of +z), refitted
    to its inliers by least squares."""
    n = p.shape[0]
    if n < 3:
        return None
    i = rng.integers(0, n, size=(trials, 3))
    a, b, c = p[i[:, 0]], p[i[:, 1]], p[i[:, 2]]
    nrm = np.cross(b - a, c - a)
    length = np.linalg.norm(nrm, axis=1)
    good = length > 1e-12
    nrm = nrm[good] / length[good, None]
    nrm *= np.sign(nrm[:, 2:3] + 1e-300)
    a = a[good]
    upright = nrm[:, 2] > math.cos(math.radians(30.0))
    nrm, a = nrm[upright], a[upright]
    if nrm.shape[0] == 0:
        return None
    sub = p[rng.choice(n, size=min(n, 5000), replace=False)]
    counts = (np.abs((sub[None, :, :] - a[:, None, :]) @ nrm[:, :, None])[..., 0] < threshold).sum(
        1
    )
    k = int(np.argmax(counts))
    normal, point = nrm[k], a[k]
    for _ in range(3):  # least-squares refits on the inliers
        inl = np.abs((p - point) @ normal) < threshold
        if inl.sum() < 3:
            return None
        centre = p[inl].mean(axis=0)
        _, _, vt = np.linalg.svd(p[inl] - centre, full_matrices=False)
        normal = vt[2] * (1.0 if vt[2, 2] >= 0 else -1.0)
        point = centre
    inl = np.abs((p - point) @ normal) < threshold
    return normal, float(normal @ point), inl


def remove_fixture_plane(
    points: Any,
    *,
    threshold: float = 3e-3,
    min_fraction: float = 0.02,
    planes: int = 3,
    seed: int = 0,
) -> tuple[Array, FixturePlane | None]:
    """Drop the plane the part lies on, and everything below it.

    Up to ``planes`` planes facing the tool (normal within 30 deg of +z of the part frame)
    are found one after another by RANSAC, each refitted by least squares to its inliers. The
    fixture is the lowest of them that holds at least ``min_fraction`` of the points, has at
    least half as many points above it (by more than ``threshold``) and hardly any (1 %)
    below: a flat part's own top is a plane too, but nothing of the part lies above it; a
    curved part alone holds planes that cut through it, with part of it below. Points within
    ``threshold`` of the fixture plane, or below it, are removed.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        The scan in the part frame, m (z towards the tool).
    threshold : float
        Distance from the plane within which points belong to it, m (about 3 times the scan's
        noise; default 3 mm).
    min_fraction : float
        Smallest share of the points a fixture plane holds.
    planes : int
        How many planes to look for.
    seed : int
        Seed of RANSAC's samples.

    Returns
    -------
    (ndarray, FixturePlane or None)
        The points kept, and the plane removed (None if no plane below the part was found:
        nothing is removed).
    """
    p = _check_points(points)
    threshold = at_least("threshold", threshold, "m", strict=True, error=ScanError)
    rng = np.random.default_rng(seed)
    left = np.ones(p.shape[0], dtype=bool)
    found: list[tuple[Array, float, NDArray[np.bool_]]] = []
    for _ in range(planes):
        idx = np.flatnonzero(left)
        fit = _plane_ransac(p[idx], threshold, rng, 300)
        if fit is None:
            break
        normal, offset, inl = fit
        if inl.sum() < min_fraction * p.shape[0]:
            break
        found.append((normal, offset, np.abs(p @ normal - offset) < threshold))
        left[idx[inl]] = False
        if left.sum() < 3:
            break
    best: tuple[Array, float, NDArray[np.bool_]] | None = None
    for normal, offset, inl in found:
        h = p @ normal - offset
        above, below = int((h > threshold).sum()), int((h < -threshold).sum())
        if above < max(int(inl.sum()), 1) * 0.5 and above < 0.25 * p.shape[0]:
            continue  # nothing much stands on it: the part's own face
        if below > max(0.01 * p.shape[0], 10):
            continue  # the part goes on below it: a plane through a curved part, not under it
        if best is None or offset < best[1]:
            best = (normal, offset, inl)
    if best is None:
        return p, None
    normal, offset, inl = best
    h = p @ normal - offset
    keep = h >= threshold
    rms = float(np.sqrt(np.mean(h[inl] ** 2)))
    return np.ascontiguousarray(p[keep]), FixturePlane(normal, offset, int((~keep).sum()), rms)


@dataclass(frozen=True, slots=True)
class RegisteredScan:
    """A scan in the part frame, and what was done to bring it there.

    Attributes
    ----------
    points : ndarray
        The points kept, part frame, m.
    registration : Registration
        Scanner to part frame.
    read : int
        Points in the scan as read.
    cropped : int
        Points dropped outside the part and its margin.
    fixture : FixturePlane or None
        The fixture plane removed (None if none was found or removal was not asked).
    """

    points: Array
    registration: Registration
    read: int
    cropped: int
    fixture: FixturePlane | None

    def summary(self) -> str:
        """A few lines for a report."""
        lines = [
            f"registration  {self.registration.summary()}",
            f"points        {self.read} read, {self.cropped} outside the part and its margin",
        ]
        if self.fixture is not None:
            lines.append(
                f"fixture       plane removed with {self.fixture.removed} points "
                f"(flatness {self.fixture.rms * 1e3:.2g} mm RMS)"
            )
        lines.append(f"kept          {self.points.shape[0]} points")
        return "\n".join(lines)


def _clean(
    pts: Array,
    transform: RigidTransform,
    length: float,
    width: float,
    margin: float,
    remove_fixture: bool,
    threshold: float,
) -> tuple[Array, int, FixturePlane | None]:
    kept = crop_to_part(transform.apply(pts), length, width, margin)
    cropped = pts.shape[0] - kept.shape[0]
    plane = None
    if remove_fixture and kept.shape[0] >= 3:
        kept, plane = remove_fixture_plane(kept, threshold=threshold)
    if kept.shape[0] == 0:
        raise ScanError(
            "points",
            "a scan with no point left on the part",
            "a scan of the part: check the registration and the file's unit",
        )
    return kept, int(cropped), plane


def register_scan(
    points: Any,
    length: float,
    width: float,
    *,
    transform: RigidTransform | None = None,
    fiducials: tuple[Any, Any] | None = None,
    reference: Mesh | None = None,
    margin: float = 0.06,
    remove_fixture: bool = True,
    fixture_threshold: float = 3e-3,
    icp_distance: float = 5e-3,
) -> RegisteredScan:
    """A scan in the scanner's frame, brought into the part frame, cropped and cleaned.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        The scan, scanner frame, m.
    length, width : float
        The part's size, m (for the crop).
    transform : RigidTransform, optional
        Scanner to part frame, known (``given``).
    fiducials : (array_like, array_like), optional
        Fiducials in the scanner's and in the part frame, (n, 3) each, m (see
        :func:`fit_fiducials`). Exactly one of ``transform`` and ``fiducials`` is the first
        guess; with neither, the scan is taken as already in the part frame.
    reference : Mesh, optional
        The part's model in the part frame: the first guess is refined by :func:`refine_icp`.
    margin : float
        Scan kept around the part, m (default 60 mm, the fit's default radius: the rim's
        estimates need it).
    remove_fixture : bool
        Drop the fixture plane (:func:`remove_fixture_plane`).
    fixture_threshold : float
        Its ``threshold``, m.
    icp_distance : float
        ICP's ``max_distance``, m.

    Returns
    -------
    RegisteredScan
    """
    pts = _check_points(points)
    if transform is not None and fiducials is not None:
        raise ScanError(
            "registration", "a transform and fiducials", "one of transform and fiducials"
        )
    if fiducials is not None:
        reg = fit_fiducials(*fiducials)
    else:
        reg = Registration(transform or RigidTransform.identity(), "given")
    kept, cropped, plane = _clean(pts, reg.transform, length, width, margin, remove_fixture,
                                  fixture_threshold)  # fmt: skip
    if reference is not None:  # refined on the part alone: the fixture is not in the model
        on_part = reg.transform.inverse().apply(kept)
        reg = refine_icp(on_part, reference, reg, max_distance=icp_distance, fiducials=fiducials)
        kept, cropped, plane = _clean(pts, reg.transform, length, width, margin,
                                      remove_fixture, fixture_threshold)  # fmt: skip
    return RegisteredScan(kept, reg, int(pts.shape[0]), int(cropped), plane)
