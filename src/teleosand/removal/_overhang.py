"""Compiled kernels of the contact of a pad that hangs over a straight edge of the part.

Notation of :mod:`._kernels`: the part is ``q(u, w) = (k2 u^2 + k1 w^2) / 2`` in the pad's
principal frame (u along the k2 direction), the pad a disk of radius ``R``, the pressure
``s * max(0, d - q)``. The part ends at a straight edge: only the points with
``p . n <= e`` are on the part, where ``n = (cos beta, sin beta)`` is the edge's outward normal
in the principal frame and ``e`` the signed distance from the pad centre to the edge (positive
while the centre is on the part). Nothing presses beyond the edge.

Every integral is taken along lines parallel to the edge: at ``a = p . n`` the line is
``p = a n + b n_perp`` and ``d - q`` is a quadratic in ``b``, whose integral over the line's
contact intervals is closed. Over ``a``, from ``-R`` to ``min(R, e)``, the line integral is
smooth between the offsets where a line is tangent to the conic ``q = d`` and where that
conic crosses the rim; each smooth piece is integrated by Gauss-Legendre after
``a = m + h sin(phi)``, which turns the square-root behaviour at a piece's ends into an
analytic one. The width perpendicular to travel is the spread of the contact region's
projection; on convex parts (``k2 >= 0``) the region is convex and that spread is the extreme
of a concave function of ``a``, found by golden section.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import _kernels

_jit = numba.njit(cache=True, fastmath=False, nogil=True)

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(24)
# the nodes as angles phi of a = m + h sin(phi), with the Jacobian folded into the weights
_SIN_NODES = np.sin(0.5 * np.pi * _NODES)
_SIN_WEIGHTS = _WEIGHTS * 0.5 * np.pi * np.cos(0.5 * np.pi * _NODES)
_GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)
_GOLDEN_STEPS = 64


@_jit
def _line(
    a: float, d: float, k1: float, k2: float, R: float, cb: float, sb: float
) -> tuple[float, float, float, float, float]:
    """Contact of the line ``a n + b n_perp`` with the pad: (integral of d - q over b,
    length in contact, lowest b in contact, highest b in contact, number of intervals).

    At most two intervals (``A < 0`` on saddles and concave parts); ``b_lo > b_hi`` when the
    line carries no pressure.
    """
    h2 = R * R - a * a
    if h2 <= 0.0:
        return 0.0, 0.0, 1.0, -1.0, 0.0
    h = math.sqrt(h2)
    A = 0.5 * (k2 * sb * sb + k1 * cb * cb)
    B = a * (k1 - k2) * sb * cb
    C = 0.5 * a * a * (k2 * cb * cb + k1 * sb * sb)
    total = 0.0
    length = 0.0
    lo = 1.0
    hi = -1.0
    count = 0.0
    scale = abs(k1) + abs(k2) + 1e-300
    if abs(A) <= 1e-14 * scale:
        # d - q = (d - C) - B b: linear (a line parallel to an asymptote or a cylinder's axis)
        if abs(B) <= 1e-14 * scale * R:
            if d - C > 0.0:
                return (d - C) * 2.0 * h, 2.0 * h, -h, h, 1.0
            return 0.0, 0.0, 1.0, -1.0, 0.0
        root = (d - C) / B
        if B > 0.0:
            b0, b1 = -h, min(h, root)
        else:
            b0, b1 = max(-h, root), h
        if b1 > b0:
            integral = (d - C) * (b1 - b0) - 0.5 * B * (b1 * b1 - b0 * b0)
            return integral, b1 - b0, b0, b1, 1.0
        return 0.0, 0.0, 1.0, -1.0, 0.0
    # d - q = D - A t^2 with t = b - bv, about the vertex bv
    bv = -B / (2.0 * A)
    D = d - C + A * bv * bv
    if A > 0.0:
        if D <= 0.0:
            return 0.0, 0.0, 1.0, -1.0, 0.0
        r = math.sqrt(D / A)
        b0 = max(-h, bv - r)
        b1 = min(h, bv + r)
        if b1 <= b0:
            return 0.0, 0.0, 1.0, -1.0, 0.0
        t0 = b0 - bv
        t1 = b1 - bv
        integral = D * (t1 - t0) - A * (t1 * t1 * t1 - t0 * t0 * t0) / 3.0
        return integral, b1 - b0, b0, b1, 1.0
    # A < 0: d - q = D + |A| t^2 presses outside the roots bv +- r, or everywhere if D >= 0
    if D >= 0.0:
        intervals = ((-h, h), (1.0, -1.0))
    else:
        r = math.sqrt(D / A)
        intervals = ((-h, min(h, bv - r)), (max(-h, bv + r), h))
    for b0, b1 in intervals:
        if b1 > b0:
            t0 = b0 - bv
            t1 = b1 - bv
            total += D * (t1 - t0) - A * (t1 * t1 * t1 - t0 * t0 * t0) / 3.0
            length += b1 - b0
            lo = min(lo, b0) if count > 0.0 else b0
            hi = max(hi, b1) if count > 0.0 else b1
            count += 1.0
    return total, length, lo, hi, count


@_jit
def _breaks(
    d: float, k1: float, k2: float, R: float, cb: float, sb: float, top: float
) -> np.ndarray:
    """Sorted ends of the smooth pieces of the line integral over ``a`` in ``[-R, top]``."""
    out = np.empty(10)
    n = 0
    out[n] = -R
    n += 1
    A = 0.5 * (k2 * sb * sb + k1 * cb * cb)
    kk = k1 * k2
    if kk != 0.0:
        t2 = 4.0 * A * d / kk  # lines tangent to the conic q = d
        if t2 > 0.0:
            t = math.sqrt(t2)
            for v in (-t, t):
                if -R < v < top:
                    out[n] = v
                    n += 1
    if k1 != k2:  # where the conic crosses the rim: sin^2(theta) = (2 d / R^2 - k2) / (k1 - k2)
        s2 = (2.0 * d / (R * R) - k2) / (k1 - k2)
        if 0.0 < s2 < 1.0:
            st = math.sqrt(s2)
            ct = math.sqrt(1.0 - s2)
            for cu, sw in ((ct, st), (ct, -st), (-ct, st), (-ct, -st)):
                v = R * (cu * cb + sw * sb)
                if -R < v < top:
                    out[n] = v
                    n += 1
    out[n] = top
    n += 1
    pts = np.sort(out[:n])
    return pts


@_jit
def force_and_area(
    d: float, k1: float, k2: float, R: float, s: float, edge_angle: float, e: float
) -> tuple[float, float]:
    """Contact force (N) and contact area (m^2) at offset ``d`` with the edge at ``e`` (m)."""
    if e >= R:
        return _kernels.force_and_area(d, k1, k2, R, s)
    if e <= -R:
        return 0.0, 0.0
    cb = math.cos(edge_angle)
    sb = math.sin(edge_angle)
    pts = _breaks(d, k1, k2, R, cb, sb, e)
    force = 0.0
    area = 0.0
    for i in range(pts.size - 1):
        lo = pts[i]
        hi = pts[i + 1]
        if hi <= lo:
            continue
        m = 0.5 * (lo + hi)
        half = 0.5 * (hi - lo)
        for j in range(_SIN_NODES.size):
            a = m + half * _SIN_NODES[j]
            integral, length, _, _, _ = _line(a, d, k1, k2, R, cb, sb)
            force += half * _SIN_WEIGHTS[j] * integral
            area += half * _SIN_WEIGHTS[j] * length
    return s * max(force, 0.0), max(area, 0.0)


@_jit
def _support(
    a: float,
    sign: float,
    d: float,
    k1: float,
    k2: float,
    R: float,
    cb: float,
    sb: float,
    mu: float,
    nu: float,
) -> float:
    """``sign * max over the line's contact of sign * (p . m)``, with ``p . m = mu a + nu b``."""
    r = _line(a, d, k1, k2, R, cb, sb)
    lo = r[2]
    hi = r[3]
    if r[4] <= 0.0:
        return -math.inf
    return sign * mu * a + max(sign * nu * lo, sign * nu * hi)


@_jit
def _extreme(
    a0: float,
    a1: float,
    sign: float,
    d: float,
    k1: float,
    k2: float,
    R: float,
    cb: float,
    sb: float,
    mu: float,
    nu: float,
) -> float:
    """Maximum over ``a`` in ``[a0, a1]`` of :func:`_support`, a concave function there."""
    best = max(
        _support(a0, sign, d, k1, k2, R, cb, sb, mu, nu),
        _support(a1, sign, d, k1, k2, R, cb, sb, mu, nu),
    )
    lo = a0
    hi = a1
    x1 = hi - _GOLDEN * (hi - lo)
    x2 = lo + _GOLDEN * (hi - lo)
    f1 = _support(x1, sign, d, k1, k2, R, cb, sb, mu, nu)
    f2 = _support(x2, sign, d, k1, k2, R, cb, sb, mu, nu)
    for _ in range(_GOLDEN_STEPS):
        if f1 < f2:
            lo = x1
            x1, f1 = x2, f2
            x2 = lo + _GOLDEN * (hi - lo)
            f2 = _support(x2, sign, d, k1, k2, R, cb, sb, mu, nu)
        else:
            hi = x2
            x2, f2 = x1, f1
            x1 = hi - _GOLDEN * (hi - lo)
            f1 = _support(x1, sign, d, k1, k2, R, cb, sb, mu, nu)
    return max(best, f1, f2)


@_jit
def convex_width(
    d: float, k1: float, k2: float, R: float, heading: float, edge_angle: float, e: float
) -> float:
    """Removal width perpendicular to travel of the contact cut by the edge (``k2 >= 0``).

    ``heading`` is the angle from the k2 direction to travel; the width is the spread of the
    contact region's projection on ``m = (-sin heading, cos heading)``.
    """
    if e >= R:
        return _kernels.exact_width(d, k1, k2, R, heading)
    if e <= -R or d <= 0.0:
        return 0.0
    cb = math.cos(edge_angle)
    sb = math.sin(edge_angle)
    mx = -math.sin(heading)
    my = math.cos(heading)
    mu = cb * mx + sb * my  # m . n
    nu = -sb * mx + cb * my  # m . n_perp
    # The uncut contact is convex and centrally symmetric: the lines parallel to the edge that
    # touch it are those within half its width along the edge's normal.
    half = 0.5 * _kernels.exact_width(d, k1, k2, R, 0.5 * math.pi - edge_angle)
    lo = -half
    hi_uncut = half
    if e <= lo:
        return 0.0
    hi = min(hi_uncut, e)
    top = _extreme(lo, hi, 1.0, d, k1, k2, R, cb, sb, mu, nu)
    bottom = -_extreme(lo, hi, -1.0, d, k1, k2, R, cb, sb, mu, nu)
    return max(top - bottom, 0.0)


@_jit
def min_height(k1: float, k2: float, R: float, edge_angle: float, e: float) -> float:
    """Lowest ``q`` over the part of the pad on the part: where the contact begins, m."""
    if e >= R:
        return _kernels.min_offset(k2, R)
    cb = math.cos(edge_angle)
    sb = math.sin(edge_angle)
    best = math.inf
    if e >= 0.0:
        best = 0.0
    for sg in (-1.0, 1.0):  # rim points on the k2 axis, the rim's lowest
        if sg * R * cb <= e:
            best = min(best, 0.5 * k2 * R * R)
    h = math.sqrt(max(R * R - e * e, 0.0))
    A = 0.5 * (k2 * sb * sb + k1 * cb * cb)
    B = e * (k1 - k2) * sb * cb
    C = 0.5 * e * e * (k2 * cb * cb + k1 * sb * sb)
    for b in (-h, h):  # the ends of the edge's chord
        best = min(best, A * b * b + B * b + C)
    if A > 0.0:
        bv = -B / (2.0 * A)
        if -h <= bv <= h:
            best = min(best, C - A * bv * bv)
    # q is convex, or has no interior minimum (a saddle's centre is not one); on the rim it
    # grows with sin^2 of the angle from the k2 axis, so a cut arc is lowest at a k2-axis
    # point or at its ends, the chord's ends: every candidate is above
    return best


@_jit
def offset_for_force(
    f: float, k1: float, k2: float, R: float, s: float, edge_angle: float, e: float
) -> float:
    """Offset at which the cut contact carries force ``f`` (N): Newton's method from above,
    monotonic because the force is convex in the offset (its slope, ``s`` times the area,
    grows with it)."""
    if e >= R:
        return _kernels.offset_for_force(f, k1, k2, R, s)
    d_min = min_height(k1, k2, R, edge_angle, e)
    if f <= 0.0 or e <= -R:
        return d_min
    # the area of the disk on the part, and a height no point of the pad exceeds
    pad_area = R * R * math.acos(-e / R) + e * math.sqrt(R * R - e * e)
    q_max = 0.5 * R * R * max(k1, 0.0)
    d = q_max + f / (s * pad_area)
    for _ in range(100):
        g, area = force_and_area(d, k1, k2, R, s, edge_angle, e)
        if area <= 0.0:
            return d
        d_new = d - (g - f) / (s * area)
        if d_new <= d_min:
            d_new = 0.5 * (d + d_min)
        if abs(d_new - d) <= 1e-15 * max(abs(d), R * R * (abs(k1) + abs(k2))):
            return d_new
        d = d_new
    return d


@_jit
def ratio(
    d: float, k1: float, k2: float, R: float, s: float, heading: float, edge_angle: float, e: float
) -> float:
    """Force per unit removal width at offset ``d`` with the edge at ``e``, N/m (k2 >= 0)."""
    w = convex_width(d, k1, k2, R, heading, edge_angle, e)
    if w <= 0.0:
        return 0.0
    return force_and_area(d, k1, k2, R, s, edge_angle, e)[0] / w


@_jit
def offset_for_ratio(
    g: float, k1: float, k2: float, R: float, s: float, heading: float, edge_angle: float, e: float
) -> float:
    """Offset at which force per removal width is ``g`` (N/m), convex parts (``k2 >= 0``).

    The ratio rises with the offset; the root is bracketed by doubling from the uncut pad's
    offset and found by the Illinois variant of regula falsi, to about 1e-14 relative.
    """
    if g <= 0.0:
        return 0.0
    lo = 0.0
    f_lo = -g
    # from the uncut pad's offset, a little below the answer as a rule (less force at an
    # offset, a width no wider), so that the bracket takes a step or two
    uncut = _kernels.offset_for_ratio(
        g, k1, k2, R, s, heading, _kernels.WIDTH_EXACT, _kernels.NO_WEIGHTS
    )
    hi = max(uncut, 1e-12)
    f_hi = ratio(hi, k1, k2, R, s, heading, edge_angle, e) - g
    for _ in range(200):
        if f_hi >= 0.0:
            break
        lo, f_lo = hi, f_hi
        hi *= 2.0
        f_hi = ratio(hi, k1, k2, R, s, heading, edge_angle, e) - g
    side = 0
    x = hi
    for _ in range(200):
        x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not (lo < x < hi):
            x = 0.5 * (lo + hi)
        fx = ratio(x, k1, k2, R, s, heading, edge_angle, e) - g
        if abs(fx) <= 1e-14 * g or hi - lo <= 1e-14 * hi:
            return x
        if fx > 0.0:
            hi, f_hi = x, fx
            if side == 1:
                f_lo *= 0.5
            side = 1
        else:
            lo, f_lo = x, fx
            if side == -1:
                f_hi *= 0.5
            side = -1
    return x


@numba.njit(cache=True, nogil=True)
def offsets_for_forces(
    force: np.ndarray,
    k1: np.ndarray,
    k2: np.ndarray,
    R: float,
    s: float,
    edge_angle: np.ndarray,
    e: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Offset (m), contact case and largest compression (m) of each force (N) with its edge."""
    n = force.size
    offset = np.empty(n)
    case = np.empty(n, dtype=np.int8)
    comp = np.empty(n)
    for k in range(n):
        d = offset_for_force(force[k], k1[k], k2[k], R, s, edge_angle[k], e[k])
        base = min_height(k1[k], k2[k], R, edge_angle[k], e[k])
        offset[k] = max(d, base)
        case[k] = _kernels.classify(d, k1[k], k2[k], R)
        comp[k] = max(0.0, d - base)
    return offset, case, comp
