"""Compiled kernels of the curvature fit: one pass over the neighbours, then small algebra.

The fit of :mod:`.curvature` needs, at a query ``q``, the neighbours' weighted moments in the
query's tangent frame: of ``u^i v^j`` up to degree 4 and of ``w u^i v^j`` up to degree 3 for
the normal equations of the quadric, of ``w^2`` for the residual, of degree 2 for the PCA
normal. All of them are linear images of the 35 weighted moments of ``s = (p - q) / R`` of
degree <= 4 in the scan's own axes, because the frame is a rotation and the weight depends on
``|s|`` only. So the neighbours are visited once, those 35 sums are accumulated, and the PCA
frame, the first fit, the tangent-plane refit and the shape operator are all computed from
them, with no per-point array ever materialised. That is what makes a grid of estimates
cheap (see ``benchmarks/bench_geometry.py``).

The weight is Epanechnikov's ``1 - |s|^2`` inside the ball ``|s| < 1``: zero at the rim, so
that points entering or leaving the ball as the query moves do not make the estimate jump,
and branch-free, so that the loop vectorises. Measured on a noisy sphere at equal radius, its
curvature noise is 25 % below the biweight's ``(1 - |s|^2)^2`` and 25 % above that of uniform
weights, which jump.

Neighbours come from a uniform grid of square cells on the scan's x-y plane (points sorted by
cell, CSR offsets): a query visits, for each column of cells it overlaps, one contiguous run
of points. The ball test itself is in 3-D, so a cloud that folds over itself in x-y is handled
correctly, only more slowly.

**One sheet, no outliers.** A ball around a point of a thin or closed part also holds the
part's far side, and a scan holds stray returns. Where the points carry normals (a mesh's),
only neighbours that face the way the query's nearest point faces (within 60 deg) enter the
fit. Then the residuals of the neighbours from the fitted quadric are looked at once more: if
those near the query's axis form two sheets, one behind the other (a cloud of a thin part),
the sheet on the tool's side is kept; and points further from the fit than ``outlier_cut``
robust standard deviations (1.4826 times the median absolute residual) and than a floor are
dropped, and the fit repeated until no more go (at most four times). The count of dropped
points is reported with the fit.

Everything is in the scaled coordinates ``s`` (the ball is the unit ball) so that the
algebra is well conditioned for any radius; lengths are scaled back by the callers.
"""

from __future__ import annotations

import math
from itertools import combinations_with_replacement

import numba
import numpy as np
from numba import prange
from numpy.typing import NDArray

# Status codes of a fit; must match the reasons in .curvature.
OK = 0
TOO_FEW = 1
NOT_A_SURFACE = 2
ILL_CONDITIONED = 3
NON_FINITE = 4
RESIDUAL = 5
OFF_CENTRE = 6
UNCERTAIN = 7
SIDE = 8

# Layout of the accumulator: 35 moments of degree 0-4, then sum of w^2, then sum of w*n.
N_MOMENTS = 35
SUM_W2 = 35
SUM_WN = 36
N_ACC = 39

# Layout of a fit result row.
R_K1, R_K2 = 0, 1
R_D1, R_D2, R_NORMAL, R_POINT = 2, 5, 8, 11
R_RESIDUAL, R_K1_STD, R_K2_STD, R_OFFSET, R_STATUS, R_COUNT = 14, 15, 16, 17, 18, 19
R_EXCLUDED = 20
N_RESULT = 21

# Layout of the quality limits (see ``fit`` and ``_fit_query``).
L_COUNT, L_SPREAD, L_CONDITION, L_OFFSET, L_RESIDUAL, L_STD, L_SIDE = 0, 1, 2, 3, 4, 5, 6
L_OUTLIER_CUT, L_OUTLIER_FLOOR = 7, 8
N_LIMITS = 9

#: Neighbours whose normal is further than 60 deg from the query's are on another sheet.
MIN_FACING = 0.5
# Two sheets are looked for among the neighbours within this fraction of the radius of the
# query's axis; each must hold a fifth of them and have its centroid near the axis (a step
# in one sheet splits the axis region too, but side by side).
_AXIS = 0.25
_SHEET_SHARE = 0.2
_SHEET_CENTRE = 0.4
_ROBUST_ITERATIONS = 4
_MEDIAN_SAMPLE = 1024


def _monomial_table() -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Positions of every ordered index tuple of degree 2, 3, 4 among the 35 moments."""
    order: list[tuple[int, ...]] = [()]
    for degree in range(1, 5):
        order.extend(combinations_with_replacement(range(3), degree))
    where = {m: k for k, m in enumerate(order)}
    i2 = np.empty((3, 3), dtype=np.int64)
    i3 = np.empty((3, 3, 3), dtype=np.int64)
    i4 = np.empty((3, 3, 3, 3), dtype=np.int64)
    for idx in np.ndindex(3, 3):
        i2[idx] = where[tuple(sorted(idx))]
    for idx in np.ndindex(3, 3, 3):
        i3[idx] = where[tuple(sorted(idx))]
    for idx in np.ndindex(3, 3, 3, 3):
        i4[idx] = where[tuple(sorted(idx))]
    return i2, i3, i4


_I2, _I3, _I4 = _monomial_table()
_jit = numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})


@_jit
def gather(
    px: NDArray[np.float64],
    py: NDArray[np.float64],
    pz: NDArray[np.float64],
    mass: NDArray[np.float64],
    normals: NDArray[np.float64],
    start: NDArray[np.int64],
    ox: float,
    oy: float,
    cell: float,
    nx: int,
    ny: int,
    q: NDArray[np.float64],
    radius: float,
    ref: NDArray[np.float64],
    pts: NDArray[np.float64],
    weight: NDArray[np.float64],
    normal_sum: NDArray[np.float64],
) -> int:
    """The neighbours of ``q``, scaled (``(p - q) / radius``) into ``pts`` (3, m), their
    weights into ``weight`` (m,); returns ``m``.

    ``px, py, pz, mass`` (and ``normals`` (N, 3), or (0, 3) for none) are sorted by cell;
    the points of cell ``(ix, iy)`` are ``start[ix * ny + iy] : start[ix * ny + iy + 1]``.
    With normals, only points whose normal is within 60 deg of ``ref`` are taken, and their
    weighted normals are summed into ``normal_sum`` (3,). The buffers must hold every point
    of the cells the ball overlaps.
    """
    qx, qy, qz = q[0], q[1], q[2]
    inv = 1.0 / radius
    ix0 = max(math.floor((qx - radius - ox) / cell), 0)
    ix1 = min(math.floor((qx + radius - ox) / cell), nx - 1)
    use_normals = normals.shape[0] > 0
    normal_sum[:] = 0.0
    m = 0
    for ix in range(ix0, ix1 + 1):
        # The disk's extent in y over this column of cells, from its x-closest edge.
        left = ox + ix * cell
        dx_near = max(0.0, max(left - qx, qx - (left + cell)))
        if dx_near >= radius:
            continue
        half = math.sqrt(radius * radius - dx_near * dx_near)
        iy0 = max(math.floor((qy - half - oy) / cell), 0)
        iy1 = min(math.floor((qy + half - oy) / cell), ny - 1)
        if iy1 < iy0:
            continue
        for n in range(start[ix * ny + iy0], start[ix * ny + iy1 + 1]):
            x = (px[n] - qx) * inv
            y = (py[n] - qy) * inv
            z = (pz[n] - qz) * inv
            t = 1.0 - (x * x + y * y + z * z)
            if not t > 0.0:
                continue
            w = t * mass[n]
            if use_normals:
                nn = normals[n]
                if nn[0] * ref[0] + nn[1] * ref[1] + nn[2] * ref[2] < MIN_FACING:
                    continue
                normal_sum[0] += w * nn[0]
                normal_sum[1] += w * nn[1]
                normal_sum[2] += w * nn[2]
            pts[0, m] = x
            pts[1, m] = y
            pts[2, m] = z
            weight[m] = w
            m += 1
    return m


@_jit
def candidates(
    start: NDArray[np.int64],
    ox: float,
    oy: float,
    cell: float,
    nx: int,
    ny: int,
    q: NDArray[np.float64],
    radius: float,
) -> int:
    """How many points the cells overlapped by the ball around ``q`` hold (a buffer size)."""
    ix0 = max(math.floor((q[0] - radius - ox) / cell), 0)
    ix1 = min(math.floor((q[0] + radius - ox) / cell), nx - 1)
    iy0 = max(math.floor((q[1] - radius - oy) / cell), 0)
    iy1 = min(math.floor((q[1] + radius - oy) / cell), ny - 1)
    total = 0
    if iy1 < iy0:
        return 0
    for ix in range(ix0, ix1 + 1):
        total += start[ix * ny + iy1 + 1] - start[ix * ny + iy0]
    return total


@_jit
def accumulate(
    pts: NDArray[np.float64],
    weight: NDArray[np.float64],
    m: int,
    normal_sum: NDArray[np.float64],
    acc: NDArray[np.float64],
) -> int:
    """Weighted moments of the first ``m`` gathered points into ``acc`` (N_ACC,); returns
    how many have a positive weight (a weight of zero leaves a point out)."""
    count = 0
    m0 = m1 = m2 = m3 = m4 = m5 = m6 = m7 = m8 = m9 = 0.0
    m10 = m11 = m12 = m13 = m14 = m15 = m16 = m17 = m18 = m19 = 0.0
    m20 = m21 = m22 = m23 = m24 = m25 = m26 = m27 = m28 = m29 = 0.0
    m30 = m31 = m32 = m33 = m34 = sw2 = 0.0
    for n in range(m):
        x, y, z, w = pts[0, n], pts[1, n], pts[2, n], weight[n]
        count += w > 0.0
        sw2 += w * w
        # Each moment is the one whose index tuple is its prefix, times the last axis.
        ax, ay, az = w * x, w * y, w * z
        axx, axy, axz, ayy, ayz, azz = ax * x, ax * y, ax * z, ay * y, ay * z, az * z
        axxx, axxy, axxz = axx * x, axx * y, axx * z
        axyy, axyz, axzz = axy * y, axy * z, axz * z
        ayyy, ayyz, ayzz, azzz = ayy * y, ayy * z, ayz * z, azz * z
        m0 += w
        m1 += ax
        m2 += ay
        m3 += az
        m4 += axx
        m5 += axy
        m6 += axz
        m7 += ayy
        m8 += ayz
        m9 += azz
        m10 += axxx
        m11 += axxy
        m12 += axxz
        m13 += axyy
        m14 += axyz
        m15 += axzz
        m16 += ayyy
        m17 += ayyz
        m18 += ayzz
        m19 += azzz
        m20 += axxx * x
        m21 += axxx * y
        m22 += axxx * z
        m23 += axxy * y
        m24 += axxy * z
        m25 += axxz * z
        m26 += axyy * y
        m27 += axyy * z
        m28 += axyz * z
        m29 += axzz * z
        m30 += ayyy * y
        m31 += ayyy * z
        m32 += ayyz * z
        m33 += ayzz * z
        m34 += azzz * z
    acc[0], acc[1], acc[2], acc[3], acc[4] = m0, m1, m2, m3, m4
    acc[5], acc[6], acc[7], acc[8], acc[9] = m5, m6, m7, m8, m9
    acc[10], acc[11], acc[12], acc[13], acc[14] = m10, m11, m12, m13, m14
    acc[15], acc[16], acc[17], acc[18], acc[19] = m15, m16, m17, m18, m19
    acc[20], acc[21], acc[22], acc[23], acc[24] = m20, m21, m22, m23, m24
    acc[25], acc[26], acc[27], acc[28], acc[29] = m25, m26, m27, m28, m29
    acc[30], acc[31], acc[32], acc[33], acc[34] = m30, m31, m32, m33, m34
    acc[SUM_W2] = sw2
    acc[SUM_WN], acc[SUM_WN + 1], acc[SUM_WN + 2] = normal_sum[0], normal_sum[1], normal_sum[2]
    return count


@_jit
def residuals(
    pts: NDArray[np.float64],
    m: int,
    Q: NDArray[np.float64],
    coef: NDArray[np.float64],
    res: NDArray[np.float64],
    uv: NDArray[np.float64],
) -> None:
    """Heights (scaled) of the first ``m`` gathered points above the quadric ``coef`` in the
    frame ``Q`` into ``res`` (m,), their tangent coordinates into ``uv`` (m, 2)."""
    for n in range(m):
        x, y, z = pts[0, n], pts[1, n], pts[2, n]
        u = Q[0, 0] * x + Q[0, 1] * y + Q[0, 2] * z
        v = Q[1, 0] * x + Q[1, 1] * y + Q[1, 2] * z
        h = Q[2, 0] * x + Q[2, 1] * y + Q[2, 2] * z
        fitted = coef[0] * u * u + coef[1] * u * v + coef[2] * v * v + coef[3] * u + coef[4] * v
        res[n] = h - fitted - coef[5]
        uv[n, 0] = u
        uv[n, 1] = v


@_jit
def nearest(
    px: NDArray[np.float64],
    py: NDArray[np.float64],
    pz: NDArray[np.float64],
    start: NDArray[np.int64],
    ox: float,
    oy: float,
    cell: float,
    nx: int,
    ny: int,
    q: NDArray[np.float64],
    radius: float,
) -> int:
    """Index of the point nearest to ``q`` within ``radius`` (-1 if none)."""
    best, best_d = -1, radius * radius
    ix0 = max(math.floor((q[0] - radius - ox) / cell), 0)
    ix1 = min(math.floor((q[0] + radius - ox) / cell), nx - 1)
    iy0 = max(math.floor((q[1] - radius - oy) / cell), 0)
    iy1 = min(math.floor((q[1] + radius - oy) / cell), ny - 1)
    if iy1 < iy0:
        return best
    for ix in range(ix0, ix1 + 1):
        for n in range(start[ix * ny + iy0], start[ix * ny + iy1 + 1]):
            d = (px[n] - q[0]) ** 2 + (py[n] - q[1]) ** 2 + (pz[n] - q[2]) ** 2
            if d < best_d:
                best, best_d = n, d
    return best


@_jit
def far_sheet_cut(res: NDArray[np.float64], uv: NDArray[np.float64], floor: float) -> float:
    """The residual that parts two sheets of the neighbours near the query's axis, one
    behind the other, or -inf if they are one sheet.

    Two sheets: the sorted residuals of the points within ``_AXIS`` of the axis split into
    two groups, each a fifth of them or more and centred near the axis, with a gap wider
    than ``floor`` and than either group's spread (its 5-95 % range).
    """
    m = res.shape[0]
    k = 0
    for i in range(m):
        k += uv[i, 0] * uv[i, 0] + uv[i, 1] * uv[i, 1] < _AXIS * _AXIS
    if k < 10:
        return -math.inf
    r = np.empty(k)
    k = 0
    for i in range(m):
        if uv[i, 0] * uv[i, 0] + uv[i, 1] * uv[i, 1] < _AXIS * _AXIS:
            r[k] = res[i]
            k += 1
    r.sort()
    least = max(math.ceil(_SHEET_SHARE * k), 2)
    best, cut = floor, -math.inf
    for i in range(least, k - least + 1):
        gap = r[i] - r[i - 1]
        if gap <= best:
            continue
        back = r[int(0.95 * (i - 1))] - r[int(0.05 * (i - 1))]
        front = r[i + int(0.95 * (k - 1 - i))] - r[i + int(0.05 * (k - 1 - i))]
        if gap > back and gap > front:
            best, cut = gap, 0.5 * (r[i] + r[i - 1])
    if cut == -math.inf:
        return cut
    # Side by side (a step) is not one behind the other: both groups must cover the axis.
    su = np.zeros(2)
    sv = np.zeros(2)
    count = np.zeros(2)
    for i in range(m):
        if uv[i, 0] * uv[i, 0] + uv[i, 1] * uv[i, 1] < _AXIS * _AXIS:
            side = 1 if res[i] > cut else 0
            su[side] += uv[i, 0]
            sv[side] += uv[i, 1]
            count[side] += 1.0
    for side in range(2):
        if math.hypot(su[side] / count[side], sv[side] / count[side]) > _SHEET_CENTRE * _AXIS:
            return -math.inf
    return cut


@_jit
def _tensors(
    acc: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The full symmetric moment tensors of degree 1-4 from the 35 accumulated moments."""
    t1 = np.empty(3)
    t2 = np.empty((3, 3))
    t3 = np.empty((3, 3, 3))
    t4 = np.empty((3, 3, 3, 3))
    for a in range(3):
        t1[a] = acc[1 + a]
        for b in range(3):
            t2[a, b] = acc[_I2[a, b]]
            for c in range(3):
                t3[a, b, c] = acc[_I3[a, b, c]]
                for d in range(3):
                    t4[a, b, c, d] = acc[_I4[a, b, c, d]]
    return t1, t2, t3, t4


@_jit
def _rotate3(t: NDArray[np.float64], Q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``T'_ijk = Q_ia Q_jb Q_kc T_abc``, one index at a time."""
    a1 = np.zeros((3, 3, 3))
    for i in range(3):
        for a in range(3):
            for b in range(3):
                for c in range(3):
                    a1[i, b, c] += Q[i, a] * t[a, b, c]
    a2 = np.zeros((3, 3, 3))
    for i in range(3):
        for j in range(3):
            for b in range(3):
                for c in range(3):
                    a2[i, j, c] += Q[j, b] * a1[i, b, c]
    a3 = np.zeros((3, 3, 3))
    for i in range(3):
        for j in range(3):
            for k in range(3):
                for c in range(3):
                    a3[i, j, k] += Q[k, c] * a2[i, j, c]
    return a3


@_jit
def _rotate4(t: NDArray[np.float64], Q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``T'_ijkl = Q_ia Q_jb Q_kc Q_ld T_abcd``, one index at a time."""
    a1 = np.zeros((3, 3, 3, 3))
    for i in range(3):
        for a in range(3):
            for b in range(3):
                for c in range(3):
                    for d in range(3):
                        a1[i, b, c, d] += Q[i, a] * t[a, b, c, d]
    a2 = np.zeros((3, 3, 3, 3))
    for i in range(3):
        for j in range(3):
            for b in range(3):
                for c in range(3):
                    for d in range(3):
                        a2[i, j, c, d] += Q[j, b] * a1[i, b, c, d]
    a3 = np.zeros((3, 3, 3, 3))
    for i in range(3):
        for j in range(3):
            for k in range(3):
                for c in range(3):
                    for d in range(3):
                        a3[i, j, k, d] += Q[k, c] * a2[i, j, c, d]
    a4 = np.zeros((3, 3, 3, 3))
    for i in range(3):
        for j in range(3):
            for k in range(3):
                for m in range(3):
                    for d in range(3):
                        a4[i, j, k, m] += Q[m, d] * a3[i, j, k, d]
    return a4


# The quadric's monomials u^2, u v, v^2, u, v, 1 as index tuples into the frame (u=0, v=1).
_PHI_DEG = np.array([2, 2, 2, 1, 1, 0], dtype=np.int64)
_PHI_IDX = np.array([[0, 0], [0, 1], [1, 1], [0, 0], [1, 0], [0, 0]], dtype=np.int64)


@_jit
def _pick(
    w: float,
    r1: NDArray[np.float64],
    r2: NDArray[np.float64],
    r3: NDArray[np.float64],
    r4: NDArray[np.float64],
    idx: NDArray[np.int64],
    n: int,
) -> float:
    """The rotated moment of the index tuple ``idx[:n]``."""
    if n == 0:
        return w
    if n == 1:
        return float(r1[idx[0]])
    if n == 2:
        return float(r2[idx[0], idx[1]])
    if n == 3:
        return float(r3[idx[0], idx[1], idx[2]])
    return float(r4[idx[0], idx[1], idx[2], idx[3]])


@_jit
def _quadric(
    acc: NDArray[np.float64], Q: NDArray[np.float64]
) -> tuple[NDArray[np.float64], float, float, NDArray[np.float64]]:
    """Weighted least-squares quadric ``w = a u^2 + b uv + c v^2 + d u + e v + f`` in the
    frame whose rows are ``Q`` (u, v tangent, w normal).

    Returns the coefficients, the condition number of the normal equations, the weighted
    residual sum of squares and the inverse of the normal matrix (6, 6).
    """
    t1, t2, t3, t4 = _tensors(acc)
    w0 = acc[0]
    r1 = Q @ t1
    r2 = Q @ t2 @ Q.T
    r3 = _rotate3(t3, Q)
    r4 = _rotate4(t4, Q)
    normal = np.empty((6, 6))
    rhs = np.empty(6)
    idx = np.zeros(4, dtype=np.int64)
    for i in range(6):
        for j in range(6):
            n = 0
            for m in range(_PHI_DEG[i]):
                idx[n] = _PHI_IDX[i, m]
                n += 1
            for m in range(_PHI_DEG[j]):
                idx[n] = _PHI_IDX[j, m]
                n += 1
            normal[i, j] = _pick(w0, r1, r2, r3, r4, idx, n)
        n = 0
        for m in range(_PHI_DEG[i]):
            idx[n] = _PHI_IDX[i, m]
            n += 1
        idx[n] = 2
        rhs[i] = _pick(w0, r1, r2, r3, r4, idx, n + 1)
    if not np.all(np.isfinite(normal)) or not np.all(np.isfinite(rhs)):
        return np.full(6, np.nan), math.nan, math.nan, np.full((6, 6), np.nan)
    lam, vec = np.linalg.eigh(normal)
    if not lam[0] > 1e-14 * lam[5]:  # singular: some monomial never varies (say v^2 = 1)
        return np.full(6, np.nan), math.inf, math.nan, np.full((6, 6), np.nan)
    inverse = (vec / lam) @ vec.T
    coef = inverse @ rhs
    rss = max(r2[2, 2] - coef @ rhs, 0.0)
    return coef, lam[5] / lam[0], rss, inverse


@_jit
def _frame(normal: NDArray[np.float64], t1: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rows: ``t1`` made tangent and unit, ``normal x t1``, ``normal``."""
    u = t1 - (t1 @ normal) * normal
    u = u / math.sqrt(u @ u)
    Q = np.empty((3, 3))
    Q[0] = u
    Q[1] = np.cross(normal, u)
    Q[2] = normal
    return Q


@_jit
def fit(
    acc: NDArray[np.float64],
    count: int,
    q: NDArray[np.float64],
    radius: float,
    orient: NDArray[np.float64],
    limits: NDArray[np.float64],
    out: NDArray[np.float64],
    Q_out: NDArray[np.float64],
    coef_out: NDArray[np.float64],
) -> bool:
    """Principal curvatures and directions from the moments ``acc`` of the neighbours of ``q``.

    ``orient`` points to the tool's side of the surface; its length is how sure that side is
    (1 for a clear view or agreeing normals), and below ``limits[L_SIDE]`` the fit is
    rejected. Fills ``out`` (N_RESULT,); the status is the first quality check that failed,
    later fields may be NaN. Returns whether a quadric was fitted, and then puts its frame
    (3, 3) and coefficients (6,) in ``Q_out`` and ``coef_out``.
    """
    min_count = int(limits[L_COUNT])
    min_spread, max_condition = limits[L_SPREAD], limits[L_CONDITION]
    max_offset, max_residual, max_std = limits[L_OFFSET], limits[L_RESIDUAL], limits[L_STD]
    limits_side = limits[L_SIDE]
    out[:] = np.nan
    out[R_COUNT] = count
    out[R_STATUS] = OK
    out[R_EXCLUDED] = 0
    w0 = acc[0]
    if count < min_count or not w0 > 0.0:
        out[R_STATUS] = TOO_FEW
        return False
    t1, t2, _t3, _t4 = _tensors(acc)
    mean = t1 / w0
    cov = t2 / w0 - np.outer(mean, mean)
    lam, vec = np.linalg.eigh(cov)
    # A surface patch spreads in two directions; a line of points (or a thin strip) does not,
    # and its quadric would be fitted across a direction it never saw.
    if not lam[2] > 0.0 or lam[1] < min_spread * lam[2]:
        out[R_STATUS] = NOT_A_SURFACE
        return False
    normal = np.ascontiguousarray(vec[:, 0])
    side = normal @ orient
    if abs(side) < limits_side:
        out[R_STATUS] = SIDE
        return False
    if side < 0.0:
        normal = -normal
    Q = _frame(normal, np.ascontiguousarray(vec[:, 2]))
    coef, cond, rss, inverse = _quadric(acc, Q)
    if cond > max_condition:
        out[R_STATUS] = ILL_CONDITIONED
        return False
    if not np.all(np.isfinite(coef)):
        out[R_STATUS] = NON_FINITE
        return False
    # PCA's plane is tilted by the curvature and the sampling, and a height over a tilted
    # plane is not a quadric: refit once over the plane tangent to the first fit.
    tilted = Q[2] - coef[3] * Q[0] - coef[4] * Q[1]
    tilted = tilted / math.sqrt(tilted @ tilted)
    Q = _frame(tilted, np.ascontiguousarray(Q[0]))
    coef, cond, rss, inverse = _quadric(acc, Q)
    if cond > max_condition:
        out[R_STATUS] = ILL_CONDITIONED
        return False
    if not np.all(np.isfinite(coef)):
        out[R_STATUS] = NON_FINITE
        return False
    a, b, c, du, dv, f = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    # Shape operator of the graph w(u, v) at its point above the query, (u, v) = (0, 0).
    E, F, G = 1.0 + du * du, du * dv, 1.0 + dv * dv
    root = math.sqrt(1.0 + du * du + dv * dv)
    L, M, N = 2.0 * a / root, b / root, 2.0 * c / root
    det_first = E * G - F * F
    H = (E * N - 2.0 * F * M + G * L) / (2.0 * det_first)
    K = (L * N - M * M) / det_first
    disc = math.sqrt(max(H * H - K, 0.0))
    kappa_min, kappa_max = H - disc, H + disc  # kappa_min is the largest convex k1
    # Eigenvector of the pencil (II - kappa I) x = 0 for kappa_min, from the better row.
    x0, x1 = M - kappa_min * F, -(L - kappa_min * E)
    y0, y1 = N - kappa_min * G, -(M - kappa_min * F)
    if y0 * y0 + y1 * y1 > x0 * x0 + x1 * x1:
        x0, x1 = y0, y1
    if x0 * x0 + x1 * x1 < 1e-24:  # umbilic: every direction is principal
        x0, x1 = 1.0, 0.0
    Xu = Q[0] + du * Q[2]
    Xv = Q[1] + dv * Q[2]
    d1 = x0 * Xu + x1 * Xv
    d1 = d1 / math.sqrt(d1 @ d1)
    surface_normal = np.cross(Xu, Xv)
    surface_normal = surface_normal / math.sqrt(surface_normal @ surface_normal)
    d2 = np.cross(surface_normal, d1)
    # Standard errors: sandwich covariance of the weighted fit, with A'W^2A taken as
    # (sum w^2 / sum w) A'WA, and the noise variance from the weighted residual.
    n_eff = w0 * w0 / acc[SUM_W2]
    sigma2 = rss / w0 * (n_eff / max(n_eff - 6.0, 1.0))
    scale = sigma2 * acc[SUM_W2] / w0
    # Parameter-space directions of k1 and k2 (unit in the first fundamental form).
    p1 = np.array([x0, x1])
    p1 = p1 / math.sqrt(E * x0 * x0 + 2.0 * F * x0 * x1 + G * x1 * x1)
    # The k2 direction in parameters: I-orthogonal to p1.
    p2 = np.array([-(F * p1[0] + G * p1[1]), E * p1[0] + F * p1[1]])
    p2 = p2 / math.sqrt(E * p2[0] * p2[0] + 2.0 * F * p2[0] * p2[1] + G * p2[1] * p2[1])
    cov_abc = inverse[:3, :3] * scale
    g1 = np.array([2.0 * p1[0] * p1[0], 2.0 * p1[0] * p1[1], 2.0 * p1[1] * p1[1]]) / root
    g2 = np.array([2.0 * p2[0] * p2[0], 2.0 * p2[0] * p2[1], 2.0 * p2[1] * p2[1]]) / root
    inv_r = 1.0 / radius
    out[R_K1] = -kappa_min * inv_r
    out[R_K2] = -kappa_max * inv_r
    out[R_D1 : R_D1 + 3] = d1
    out[R_D2 : R_D2 + 3] = d2
    out[R_NORMAL : R_NORMAL + 3] = surface_normal
    out[R_POINT : R_POINT + 3] = q + (f * radius) * Q[2]
    out[R_RESIDUAL] = math.sqrt(rss / w0) * radius
    out[R_K1_STD] = math.sqrt(max(g1 @ cov_abc @ g1, 0.0)) * inv_r
    out[R_K2_STD] = math.sqrt(max(g2 @ cov_abc @ g2, 0.0)) * inv_r
    tangential = mean - (mean @ Q[2]) * Q[2]
    out[R_OFFSET] = math.sqrt(tangential @ tangential)
    if out[R_OFFSET] > max_offset:
        out[R_STATUS] = OFF_CENTRE
    elif out[R_RESIDUAL] > max_residual:
        out[R_STATUS] = RESIDUAL
    elif max(out[R_K1_STD], out[R_K2_STD]) > max_std:
        out[R_STATUS] = UNCERTAIN
    Q_out[:, :] = Q
    coef_out[:] = coef
    return True


@_jit
def _fit_query(
    px: NDArray[np.float64],
    py: NDArray[np.float64],
    pz: NDArray[np.float64],
    mass: NDArray[np.float64],
    normals: NDArray[np.float64],
    start: NDArray[np.int64],
    grid: NDArray[np.float64],
    shape: NDArray[np.int64],
    q: NDArray[np.float64],
    radius: float,
    viewpoint: NDArray[np.float64],
    limits: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    ox, oy, cell, nx, ny = grid[0], grid[1], grid[2], shape[0], shape[1]
    acc = np.empty(N_ACC)
    Q = np.eye(3)
    coef = np.zeros(6)
    # A mesh's neighbours are those facing as the point nearest to the query faces.
    ref = np.zeros(3)
    if normals.shape[0] > 0:
        j = nearest(px, py, pz, start, ox, oy, cell, nx, ny, q, radius)
        if j >= 0:
            ref[:] = normals[j]
    size = candidates(start, ox, oy, cell, nx, ny, q, radius)
    pts = np.empty((3, size))
    weight = np.empty(size)
    normal_sum = np.zeros(3)
    m = gather(px, py, pz, mass, normals, start, ox, oy, cell, nx, ny, q, radius, ref, pts,
               weight, normal_sum)  # fmt: skip
    count = accumulate(pts, weight, m, normal_sum, acc)
    # A mesh orients the fit by its vertex normals; a cloud by the camera's position.
    if normals.shape[0] > 0:
        orient = acc[SUM_WN : SUM_WN + 3] / max(acc[0], 1e-300)  # mean normal, |.| <= 1
    else:
        orient = viewpoint - q
        orient = orient / max(math.sqrt(orient @ orient), 1e-300)
    if not fit(acc, count, q, radius, orient, limits, out, Q, coef):
        return
    cut = limits[L_OUTLIER_CUT]
    floor = limits[L_OUTLIER_FLOOR] / radius
    res = np.empty(m)
    uv = np.empty((m, 2))
    kept_weight = np.empty(m)
    excluded = 0
    behind = -math.inf  # where the far sheet begins, below the current fit (scaled)
    for iteration in range(_ROBUST_ITERATIONS):
        residuals(pts, m, Q, coef, res, uv)
        if m == 0 or res.max() - res.min() <= floor:
            break  # nothing can stand out
        lo, hi = behind, math.inf
        if iteration == 0:
            # The far side of a thin part: keep the sheet on the tool's side (+w). Once the
            # fit is on that sheet, the far one lies a sheet's distance below it.
            lo = far_sheet_cut(res, uv, floor)
            if lo > -math.inf:
                behind = -0.5 * (np.median(res[res > lo]) - np.median(res[res <= lo]))
        if math.isfinite(cut):
            kept = res[res >= lo]
            step = max(1, kept.size // _MEDIAN_SAMPLE)
            half = max(cut * 1.4826 * np.median(np.abs(kept[::step])), floor)
            lo, hi = max(lo, -half), half
        now = 0
        for n in range(m):
            inside = lo <= res[n] <= hi
            kept_weight[n] = weight[n] if inside else 0.0
            now += not inside
        if now == excluded:
            break
        excluded = now
        # The normals' sum keeps the first orientation: the side does not change.
        count = accumulate(pts, kept_weight, m, normal_sum, acc)
        ok = fit(acc, count, q, radius, orient, limits, out, Q, coef)
        out[R_EXCLUDED] = excluded
        if not ok:
            return


@_jit
def fit_serial(
    px: NDArray[np.float64],
    py: NDArray[np.float64],
    pz: NDArray[np.float64],
    mass: NDArray[np.float64],
    normals: NDArray[np.float64],
    start: NDArray[np.int64],
    grid: NDArray[np.float64],
    shape: NDArray[np.int64],
    queries: NDArray[np.float64],
    radius: float,
    viewpoint: NDArray[np.float64],
    limits: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """Fits at every row of ``queries`` (n, 3), one after the other, into ``out`` (n, N_RESULT).

    ``grid`` is (x origin, y origin, cell size), ``shape`` the cell counts (nx, ny);
    ``limits`` the quality thresholds, laid out as the ``L_*`` constants say (min count, min
    spread, max condition, max offset, max residual in m, max curvature standard error in
    1/m, least side certainty, outlier cut in robust standard deviations, its floor in m).
    """
    for i in range(queries.shape[0]):
        _fit_query(
            px, py, pz, mass, normals, start, grid, shape, queries[i], radius, viewpoint,
            limits, out[i],
        )  # fmt: skip


@numba.njit(cache=True, nogil=True, parallel=True, fastmath={"reassoc", "contract"})
def fit_parallel(
    px: NDArray[np.float64],
    py: NDArray[np.float64],
    pz: NDArray[np.float64],
    mass: NDArray[np.float64],
    normals: NDArray[np.float64],
    start: NDArray[np.int64],
    grid: NDArray[np.float64],
    shape: NDArray[np.int64],
    queries: NDArray[np.float64],
    radius: float,
    viewpoint: NDArray[np.float64],
    limits: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """:func:`fit_serial` with the queries shared among numba's threads."""
    for i in prange(queries.shape[0]):
        _fit_query(
            px, py, pz, mass, normals, start, grid, shape, queries[i], radius, viewpoint,
            limits, out[i],
        )  # fmt: skip
