"""Compiled kernels of a rigid pad pressed on a flat part by a force and two moments.

The pad's compression is the plane ``delta = d + a x + b y`` over the pad face and the
pressure ``s * max(delta, 0)``. Everything the solvers need is a moment of the contact region
``C = {delta > 0} ∩ pad``: the integrals of 1, x, y, x^2, xy, y^2 over a disk cut by a line
(closed forms of the circular segment) or over a rectangle cut by a line (the clipped polygon,
by Green's theorem). Plain floats in SI units; the wrappers in :mod:`.tilt` validate input.

Faces: ``ROUND`` with ``p1`` the radius; ``RECTANGLE`` with ``p1`` the length along x and
``p2`` the width along y.
"""

from __future__ import annotations

import math

import numba
import numpy as np

ROUND = 0
RECTANGLE = 1

# status codes of the solvers
OK = 0
NOT_CONVERGED = 1

_MAX_ITERATIONS = 100
_jit = numba.njit(cache=True, fastmath=False, nogil=True)


@_jit
def _segment(
    R: float, nx: float, ny: float, c: float
) -> tuple[float, float, float, float, float, float]:
    """Moments (A, Sx, Sy, Sxx, Sxy, Syy) of the disk ``r <= R`` where ``n . p > c``, |n| = 1.

    In the frame ``u = n . p``, ``v`` across it, the segment has ``Sv = Suv = 0`` and
    ``A = R^2 acos(c/R) - c h``, ``Su = 2 h^3 / 3``,
    ``Suu = R^4 acos(c/R) / 4 - c (2 c^2 - R^2) h / 4``,
    ``Svv = R^4 acos(c/R) / 4 - c (5 R^2 - 2 c^2) h / 12``, with ``h = sqrt(R^2 - c^2)``.
    """
    if c >= R:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if c <= -R:
        quarter = 0.25 * math.pi * R**4
        return math.pi * R * R, 0.0, 0.0, quarter, 0.0, quarter
    h = math.sqrt((R - c) * (R + c))
    t = math.acos(c / R)
    area = R * R * t - c * h
    su = 2.0 * h**3 / 3.0
    base = 0.25 * R**4 * t
    suu = base - c * (2.0 * c * c - R * R) * h / 4.0
    svv = base - c * (5.0 * R * R - 2.0 * c * c) * h / 12.0
    return (
        area,
        nx * su,
        ny * su,
        nx * nx * suu + ny * ny * svv,
        nx * ny * (suu - svv),
        ny * ny * suu + nx * nx * svv,
    )


@_jit
def _clip_rectangle(
    L: float, W: float, d: float, a: float, b: float, xs: np.ndarray, ys: np.ndarray
) -> int:
    """Vertices (counter-clockwise, into ``xs``, ``ys``) of the rectangle ``|x| <= L/2``,
    ``|y| <= W/2`` where ``d + a x + b y >= 0``; returns their number (0 to 5)."""
    hx, hy = 0.5 * L, 0.5 * W
    cx = (hx, -hx, -hx, hx)
    cy = (hy, hy, -hy, -hy)
    n = 0
    for i in range(4):
        j = (i + 1) % 4
        xi, yi, xj, yj = cx[i], cy[i], cx[j], cy[j]
        fi = d + a * xi + b * yi
        fj = d + a * xj + b * yj
        if fi >= 0.0:
            xs[n] = xi
            ys[n] = yi
            n += 1
        if (fi >= 0.0) != (fj >= 0.0):
            t = fi / (fi - fj)
            xs[n] = xi + t * (xj - xi)
            ys[n] = yi + t * (yj - yi)
            n += 1
    return n


@_jit
def _polygon(
    xs: np.ndarray, ys: np.ndarray, n: int
) -> tuple[float, float, float, float, float, float]:
    """Moments (A, Sx, Sy, Sxx, Sxy, Syy) of a simple counter-clockwise polygon."""
    area = sx = sy = sxx = sxy = syy = 0.0
    for i in range(n):
        j = (i + 1) % n
        xi, yi, xj, yj = xs[i], ys[i], xs[j], ys[j]
        cr = xi * yj - xj * yi
        area += cr
        sx += (xi + xj) * cr
        sy += (yi + yj) * cr
        sxx += (xi * xi + xi * xj + xj * xj) * cr
        syy += (yi * yi + yi * yj + yj * yj) * cr
        sxy += (xi * yj + 2.0 * xi * yi + 2.0 * xj * yj + xj * yi) * cr
    return area / 2.0, sx / 6.0, sy / 6.0, sxx / 12.0, sxy / 24.0, syy / 12.0


@_jit
def moments(
    kind: int, p1: float, p2: float, d: float, a: float, b: float
) -> tuple[float, float, float, float, float, float]:
    """Moments (A, Sx, Sy, Sxx, Sxy, Syy) of the contact region ``{d + a x + b y > 0}``."""
    if kind == ROUND:
        g = math.hypot(a, b)
        if g == 0.0:
            return _segment(p1, 1.0, 0.0, -math.inf if d > 0.0 else math.inf)
        return _segment(p1, a / g, b / g, -d / g)
    return _clipped_moments(p1, p2, d, a, b)


@_jit
def _clipped_moments(
    L: float, W: float, d: float, a: float, b: float
) -> tuple[float, float, float, float, float, float]:
    """:func:`_polygon` of :func:`_clip_rectangle`'s polygon, accumulated edge by edge as
    its vertices are made (no arrays: this runs at every Newton step)."""
    hx, hy = 0.5 * L, 0.5 * W
    cx = (hx, -hx, -hx, hx)
    cy = (hy, hy, -hy, -hy)
    area = sx = sy = sxx = sxy = syy = 0.0
    n = 0
    x0 = y0 = xp = yp = 0.0
    for i in range(4):
        j = (i + 1) % 4
        xi, yi, xj, yj = cx[i], cy[i], cx[j], cy[j]
        fi = d + a * xi + b * yi
        fj = d + a * xj + b * yj
        for k in range(2):
            if k == 0:
                if not fi >= 0.0:
                    continue
                vx, vy = xi, yi
            else:
                if (fi >= 0.0) == (fj >= 0.0):
                    continue
                t = fi / (fi - fj)
                vx, vy = xi + t * (xj - xi), yi + t * (yj - yi)
            if n == 0:
                x0, y0 = vx, vy
            else:
                cr = xp * vy - vx * yp
                area += cr
                sx += (xp + vx) * cr
                sy += (yp + vy) * cr
                sxx += (xp * xp + xp * vx + vx * vx) * cr
                syy += (yp * yp + yp * vy + vy * vy) * cr
                sxy += (xp * vy + 2.0 * xp * yp + 2.0 * vx * vy + vx * yp) * cr
            xp, yp = vx, vy
            n += 1
    if n < 3:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    cr = xp * y0 - x0 * yp
    area += cr
    sx += (xp + x0) * cr
    sy += (yp + y0) * cr
    sxx += (xp * xp + xp * x0 + x0 * x0) * cr
    syy += (yp * yp + yp * y0 + y0 * y0) * cr
    sxy += (xp * y0 + 2.0 * xp * yp + 2.0 * x0 * y0 + x0 * yp) * cr
    return area / 2.0, sx / 6.0, sy / 6.0, sxx / 12.0, sxy / 24.0, syy / 12.0


@_jit
def pad_area(kind: int, p1: float, p2: float) -> float:
    """Area of the pad face, m^2."""
    return math.pi * p1 * p1 if kind == ROUND else p1 * p2


@_jit
def pad_reach(kind: int, p1: float, p2: float, a: float, b: float) -> float:
    """Largest ``a x + b y`` over the pad face (the rise of the plane from the centre)."""
    if kind == ROUND:
        return p1 * math.hypot(a, b)
    return 0.5 * (p1 * abs(a) + p2 * abs(b))


@_jit
def _solve3(
    m00: float,
    m01: float,
    m02: float,
    m11: float,
    m12: float,
    m22: float,
    t0: float,
    t1: float,
    t2: float,
) -> tuple[float, float, float, bool]:
    """Solution of the symmetric 3 x 3 system by Cholesky; False where it is not positive."""
    l00 = m00
    if not l00 > 0.0:
        return 0.0, 0.0, 0.0, False
    l00 = math.sqrt(l00)
    l10 = m01 / l00
    l20 = m02 / l00
    q11 = m11 - l10 * l10
    if not q11 > 0.0:
        return 0.0, 0.0, 0.0, False
    l11 = math.sqrt(q11)
    l21 = (m12 - l20 * l10) / l11
    q22 = m22 - l20 * l20 - l21 * l21
    if not q22 > 0.0:
        return 0.0, 0.0, 0.0, False
    l22 = math.sqrt(q22)
    y0 = t0 / l00
    y1 = (t1 - l10 * y0) / l11
    y2 = (t2 - l20 * y0 - l21 * y1) / l22
    z2 = y2 / l22
    z1 = (y1 - l21 * z2) / l11
    z0 = (y0 - l10 * z1 - l20 * z2) / l00
    return z0, z1, z2, True


@_jit
def _energy(
    kind: int, p1: float, p2: float, d: float, a: float, b: float, ex: float, ey: float
) -> float:
    """Potential of the pad per unit stiffness at load (1, ex, ey): half the integral of
    ``max(delta, 0)^2`` less ``d + a ex + b ey``."""
    A, sx, sy, sxx, sxy, syy = moments(kind, p1, p2, d, a, b)
    quad = d * d * A + 2.0 * d * (a * sx + b * sy) + a * a * sxx + 2.0 * a * b * sxy + b * b * syy
    return 0.5 * quad - (d + a * ex + b * ey)


@_jit
def _round_line(R: float, e: float) -> float:
    """The lift line ``u = c`` of a round face whose centre of pressure lies ``e`` from the
    centre (R/4 < e < R).

    The segment's centre of pressure ``e(c) = N / D``, ``N = Suu - c Su``, ``D = Su - c A``,
    rises with c, and ``N' = -Su``, ``D' = -A``: Newton's method kept inside a shrinking
    bracket (a bisection step wherever Newton's would leave it).
    """
    lo, hi = -R, R
    c = 0.0
    for _ in range(200):
        A, su, _, suu, _, _ = _segment(R, 1.0, 0.0, c)
        num = suu - c * su
        den = su - c * A
        f = num - e * den  # same sign as e(c) - e, since den > 0
        if f > 0.0:
            hi = c
        else:
            lo = c
        slope = -su + e * A  # f'(c)
        step = c - f / slope if slope < 0.0 or slope > 0.0 else 0.5 * (lo + hi)
        if not lo < step < hi:
            step = 0.5 * (lo + hi)
        if abs(step - c) <= 1e-15 * R or hi - lo <= 1e-15 * R:
            return step
        c = step
    return c


@_jit
def solve_wrench(
    kind: int, p1: float, p2: float, ex: float, ey: float
) -> tuple[float, float, float, int, int]:
    """The plane ``(d, a, b)`` per unit ``F / s`` whose contact has centre of pressure
    ``(ex, ey)`` (m), with the number of iterations and a status.

    The plane minimises the convex potential ``1/2 int max(delta, 0)^2 - (d + a ex + b ey)``,
    whose gradient is ``int_C delta (1, x, y) - (1, ex, ey)`` and whose Hessian is the matrix
    of the contact region's moments: Newton's step solves the linear system of the current
    contact region (an active-set step), damped by halving until the potential falls. On a
    round face the plane rises towards the centre of pressure by symmetry, and the one unknown
    left, the lift line, is found by bisection, which stays exact up to the tipping limit. The
    centre of pressure must lie inside the face (the caller checks).
    """
    # full contact first: exact when the plane stays positive over the whole pad
    A, sx, sy, sxx, sxy, syy = moments(kind, p1, p2, 1.0, 0.0, 0.0)
    d, a, b, ok = _solve3(A, sx, sy, sxx, sxy, syy, 1.0, ex, ey)
    if not ok:
        return 0.0, 0.0, 0.0, 0, NOT_CONVERGED
    if d - pad_reach(kind, p1, p2, a, b) >= 0.0:
        return d, a, b, 0, OK
    if kind == ROUND:
        e = math.hypot(ex, ey)
        c = _round_line(p1, e)
        A, su, _, _, _, _ = _segment(p1, 1.0, 0.0, c)
        g = 1.0 / (su - c * A)
        return -g * c, g * ex / e, g * ey / e, 1, OK
    # Newton in the plane written about the centre of pressure, q = d + a ex + b ey the
    # compression there: near the tipping limit d and a nearly cancel, q does not
    q = d + a * ex + b * ey
    energy = _energy(kind, p1, p2, d, a, b, ex, ey)
    scale = pad_reach(kind, p1, p2, 1.0, 1.0)
    last = math.inf
    residual = math.inf
    for it in range(1, _MAX_ITERATIONS + 1):
        A, sx, sy, sxx, sxy, syy = moments(kind, p1, p2, d, a, b)
        residual = _residual(A, sx, sy, sxx, sxy, syy, d, a, b, ex, ey, scale)
        if residual <= 1e-13:
            return d, a, b, it, OK
        ux, uy = sx - ex * A, sy - ey * A
        uxx = sxx - 2.0 * ex * sx + ex * ex * A
        uyy = syy - 2.0 * ey * sy + ey * ey * A
        uxy = sxy - ex * sy - ey * sx + ex * ey * A
        nq, na, nb, ok = _solve3(A, ux, uy, uxx, uxy, uyy, 1.0, 0.0, 0.0)
        if not ok:
            return d, a, b, it, NOT_CONVERGED
        step_q, step_a, step_b = nq - q, na - a, nb - b
        size = abs(step_q) + scale * (abs(step_a) + abs(step_b))
        norm = abs(q) + scale * (abs(a) + abs(b))
        # converged, or at the rounding floor that a sliver of contact leaves
        if size <= 1e-13 * norm or (size >= last and size <= 1e-9 * norm):
            return nq - na * ex - nb * ey, na, nb, it, OK
        last = size
        t = 1.0
        while True:
            tq, ta, tb = q + t * step_q, a + t * step_a, b + t * step_b
            e = _energy(kind, p1, p2, tq - ta * ex - tb * ey, ta, tb, ex, ey)
            if e <= energy:
                break
            if t < 1e-3:  # no fall left but rounding: take the full step
                tq, ta, tb = nq, na, nb
                e = _energy(kind, p1, p2, tq - ta * ex - tb * ey, ta, tb, ex, ey)
                break
            t *= 0.5
        q, a, b, energy = tq, ta, tb, e
        d = q - a * ex - b * ey
    # a sliver of contact at the face's edge: rounding stalls the steps near 1e-11
    return d, a, b, _MAX_ITERATIONS, OK if residual <= 1e-9 else NOT_CONVERGED


@_jit
def _residual(
    A: float,
    sx: float,
    sy: float,
    sxx: float,
    sxy: float,
    syy: float,
    d: float,
    a: float,
    b: float,
    ex: float,
    ey: float,
    scale: float,
) -> float:
    """Largest relative error of the plane's resultant against the load ``(1, ex, ey)``."""
    f = d * A + a * sx + b * sy
    if not f > 0.0:
        return math.inf
    gx = d * sx + a * sxx + b * sxy
    gy = d * sy + a * sxy + b * syy
    return max(abs(f - 1.0), abs(gx / f - ex) / scale, abs(gy / f - ey) / scale)


@_jit
def solve_offset(
    kind: int, p1: float, p2: float, load: float, a: float, b: float
) -> tuple[float, int, int]:
    """The offset ``d`` (m) at which ``int max(d + a x + b y, 0) dA = load`` (m^3), the slopes
    fixed; with the number of iterations and a status.

    The integral rises with ``d`` and is convex in it (its derivative is the contact area),
    so Newton's method from a point above the root falls to it monotonically.
    """
    if load <= 0.0:
        return -pad_reach(kind, p1, p2, a, b), 0, OK
    area = pad_area(kind, p1, p2)
    reach = pad_reach(kind, p1, p2, a, b)
    d = load / area
    if d >= reach:
        return d, 0, OK  # full contact: the slopes carry no net force over a centred face
    d = d + reach  # above the root
    for it in range(1, _MAX_ITERATIONS + 1):
        A, sx, sy, _, _, _ = moments(kind, p1, p2, d, a, b)
        value = d * A + a * sx + b * sy - load
        if A <= 0.0:
            return d, it, NOT_CONVERGED
        step = value / A
        d -= step
        if abs(step) <= 1e-15 * abs(d) or value <= 0.0:
            return d, it, OK
    return d, _MAX_ITERATIONS, NOT_CONVERGED


@_jit
def width(
    kind: int, p1: float, p2: float, d: float, a: float, b: float, mx: float, my: float
) -> float:
    """Extent (m) of the contact region along the unit direction ``(mx, my)``."""
    if kind == ROUND:
        R = p1
        g = math.hypot(a, b)
        if g == 0.0:
            return 2.0 * R if d > 0.0 else 0.0
        nx, ny = a / g, b / g
        c = -d / g
        if c >= R:
            return 0.0
        if c <= -R:
            return 2.0 * R
        h = math.sqrt((R - c) * (R + c))
        along = mx * nx + my * ny
        across = abs(-mx * ny + my * nx)
        chord = c * along + h * across  # the chord's end furthest along m
        up = R if R * along >= c else chord
        down = R if -R * along >= c else -(c * along - h * across)
        return up + down
    xs = np.empty(8)
    ys = np.empty(8)
    n = _clip_rectangle(p1, p2, d, a, b, xs, ys)
    if n < 3:
        return 0.0
    lo = math.inf
    hi = -math.inf
    for i in range(n):
        v = xs[i] * mx + ys[i] * my
        lo = min(lo, v)
        hi = max(hi, v)
    return hi - lo


@_jit
def summary(
    kind: int, p1: float, p2: float, d: float, a: float, b: float
) -> tuple[float, float, float, float, float, bool, float]:
    """What a contact reports, per unit stiffness: (area, force, int p x, int p y, largest
    compression, whether the whole face touches, share of the face in contact)."""
    A, sx, sy, sxx, sxy, syy = moments(kind, p1, p2, d, a, b)
    reach = pad_reach(kind, p1, p2, a, b)
    return (
        A,
        d * A + a * sx + b * sy,
        d * sx + a * sxx + b * sxy,
        d * sy + a * sxy + b * syy,
        max(d + reach, 0.0),
        d - reach >= 0.0 and A > 0.0,
        A / pad_area(kind, p1, p2),
    )
