"""Compiled accumulation of the removal over the part grid, one pad footprint per sample.

The arithmetic per grid point is, operation for operation, that of the straightforward
engine: the offset from the pad centre rotated into the principal frame, then the pressure
of :func:`teleosand.removal.pressure_field` (eq. 3.19) - the same products in the same order,
no fused multiply-add (numba compiles without fastmath) - added to the depth in time order.
Only the points that can carry pressure are visited: the rows of the contact's bounding box
and, in each row, the pad's chord. Points skipped would have received ``+0.0``, so the result
is the straightforward engine's, bit for bit; the tests hold it to that.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import _kernels


@numba.njit(cache=True, nogil=True)
def _index_range(lo: float, hi: float, origin: float, spacing: float, n: int) -> tuple[int, int]:
    """Indices ``[i0, i1]`` of a uniform axis covering ``[lo, hi]``, one spare each side."""
    if n == 1:
        return 0, 0
    i0 = math.floor((lo - origin) / spacing) - 1
    i1 = math.ceil((hi - origin) / spacing) + 1
    return max(i0, 0), min(i1, n - 1)


@numba.njit(cache=True, nogil=True)
def accumulate(
    depth: np.ndarray,
    X: np.ndarray,
    Y: np.ndarray,
    spacing: float,
    cx: np.ndarray,
    cy: np.ndarray,
    e2x: np.ndarray,
    e2y: np.ndarray,
    k1: np.ndarray,
    k2: np.ndarray,
    offset: np.ndarray,
    coef: np.ndarray,
    half_x: np.ndarray,
    half_y: np.ndarray,
    active: np.ndarray,
    R2: float,
    stiffness: float,
    start: int,
    stop: int,
) -> None:
    """Add ``coef[k] * pressure`` of samples ``start <= k < stop`` to ``depth`` (in place).

    ``depth`` is ``(len(Y), len(X))``; ``half_x``, ``half_y`` bound the contact region of
    each sample around its centre (m); inactive samples carry no force.
    """
    nx = X.size
    ny = Y.size
    x0 = X[0]
    y0 = Y[0]
    for k in range(start, stop):
        if not active[k]:
            continue
        c = coef[k]
        px = cx[k]
        py = cy[k]
        ax = e2x[k]
        ay = e2y[k]
        bx = -ay  # the k1 direction
        by = ax
        c1 = k1[k]
        c2 = k2[k]
        d = offset[k]
        i0, i1 = _index_range(py - half_y[k], py + half_y[k], y0, spacing, ny)
        for i in range(i0, i1 + 1):
            dy = Y[i] - py
            chord = math.sqrt(max(R2 - dy * dy, 0.0))
            half = min(half_x[k], chord)
            j0, j1 = _index_range(px - half, px + half, x0, spacing, nx)
            # Slices, so that the inner index starts at 0: numba then drops its check for
            # negative indices and the loop vectorises (about 8x faster).
            row = depth[i, j0 : j1 + 1]
            xs = X[j0 : j1 + 1]
            for j in range(xs.size):
                dx = xs[j] - px
                u = ax * dx + ay * dy
                w = bx * dx + by * dy
                q = 0.5 * (c2 * u * u + c1 * w * w)
                e = d - q
                p = stiffness * (e if e > 0.0 else 0.0)
                # Selects, not branches, so that the loop vectorises; outside the pad the
                # point gains +0.0, which leaves it unchanged as the reference leaves it.
                row[j] += c * p if u * u + w * w <= R2 else 0.0


@numba.njit(cache=True, nogil=True)
def contacts_for_forces(
    force: np.ndarray, k1: np.ndarray, k2: np.ndarray, R: float, stiffness: float
) -> tuple[np.ndarray, np.ndarray]:
    """Offset (m) and contact case of each force (N): ``contact_for_force`` in one loop.

    The same kernels of :mod:`teleosand.removal` in the same order as
    :func:`~teleosand.removal.contact_for_force` and ``contact_for_offset``, without the
    Python call per sample; the inputs have been checked by the caller.
    """
    n = force.size
    offset = np.empty(n)
    case = np.empty(n, dtype=np.int8)
    for k in range(n):
        d = _kernels.offset_for_force(force[k], k1[k], k2[k], R, stiffness)
        offset[k] = max(d, _kernels.min_offset(k2[k], R))
        case[k] = _kernels.classify(d, k1[k], k2[k], R)
    return offset, case


@numba.njit(cache=True, nogil=True)
def _row_span(
    dy: float, ux: float, uy: float, a: float, b: float, rect: bool, half: float
) -> tuple[float, float]:
    """Range of ``dx`` (m) in ``[-half, half]`` where the row ``dy`` crosses the pad: the
    rectangle ``|ux dx + uy dy| <= a``, ``|-uy dx + ux dy| <= b`` or the disk of radius a."""
    lo = -half
    hi = half
    if not rect:
        chord = math.sqrt(max(a * a - dy * dy, 0.0))
        return max(lo, -chord), min(hi, chord)
    # |c dx + e| <= h for (c, e, h) = (ux, uy dy, a) and (-uy, ux dy, b)
    for c, e, h in ((ux, uy * dy, a), (-uy, ux * dy, b)):
        if c == 0.0:
            if abs(e) > h * (1.0 + 1e-12):
                return 1.0, -1.0
            continue
        x0 = (-h - e) / c
        x1 = (h - e) / c
        lo = max(lo, min(x0, x1))
        hi = min(hi, max(x0, x1))
    return lo, hi


@numba.njit(cache=True, nogil=True)
def accumulate_tool(
    depth: np.ndarray,
    X: np.ndarray,
    Y: np.ndarray,
    spacing: float,
    cx: np.ndarray,
    cy: np.ndarray,
    qa: np.ndarray,
    qb: np.ndarray,
    qc: np.ndarray,
    offset: np.ndarray,
    coef: np.ndarray,
    half_x: np.ndarray,
    half_y: np.ndarray,
    active: np.ndarray,
    ux: float,
    uy: float,
    a: float,
    b: float,
    rect: bool,
    power: int,
    stiffness: float,
    start: int,
    stop: int,
) -> None:
    """Add the removal of samples ``start <= k < stop`` of any pad to ``depth`` (in place).

    The pad's length axis is ``(ux, uy)`` in the part frame; ``(qa, qb, qc)`` is the quadric
    of the part in the pad frame (``q = (A u^2 + 2 B u v + C v^2) / 2``); a point at ``(u, v)``
    on the pad gains ``coef * s * max(0, d - q) * r^power`` (``r`` its distance from the pad
    centre). ``half_x``, ``half_y`` bound the contact region of each sample around its centre.
    """
    nx = X.size
    ny = Y.size
    x0 = X[0]
    y0 = Y[0]
    vx = -uy  # the pad's width axis
    vy = ux
    a2 = a * a
    for k in range(start, stop):
        if not active[k]:
            continue
        c = coef[k]
        px = cx[k]
        py = cy[k]
        A = qa[k]
        B2 = 2.0 * qb[k]
        C = qc[k]
        d = offset[k]
        i0, i1 = _index_range(py - half_y[k], py + half_y[k], y0, spacing, ny)
        for i in range(i0, i1 + 1):
            dy = Y[i] - py
            lo, hi = _row_span(dy, ux, uy, a, b, rect, half_x[k])
            if hi < lo:
                continue
            j0, j1 = _index_range(px + lo, px + hi, x0, spacing, nx)
            row = depth[i, j0 : j1 + 1]
            xs = X[j0 : j1 + 1]
            for j in range(xs.size):
                dx = xs[j] - px
                u = ux * dx + uy * dy
                v = vx * dx + vy * dy
                q = 0.5 * (A * u * u + B2 * u * v + C * v * v)
                e = d - q
                p = stiffness * (e if e > 0.0 else 0.0)
                if power == 1:
                    p = p * math.sqrt(u * u + v * v)
                inside = (abs(u) <= a and abs(v) <= b) if rect else u * u + v * v <= a2
                row[j] += c * p if inside else 0.0
