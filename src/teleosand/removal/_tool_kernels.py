"""Compiled kernels of the law for pads of any shape and tools of any kind.

The pad is a round disk (``shape = ROUND``, radius ``a``) or a rectangle (``shape = RECT``,
half-length ``a`` along its own u axis, half-width ``b`` along v). Everything is written in
the pad's frame: the part under the pad is ``q(u, v) = (A u^2 + 2 B u v + C v^2) / 2``, the
quadric of :mod:`._kernels` turned by the angle between the pad's u axis and the k2 principal
direction, and the pressure is ``s * max(0, d - q)`` on the pad.

The speed of the abrasive enters as a power of the distance from the pad's centre: the removal
rate integrates ``p * r^n`` over the contact, ``n = 0`` for a speed constant over the pad
(orbital palm sanders, belts) and ``n = 1`` for a rotary tool (speed ``omega r``). In polar
coordinates about the centre the radial integral of ``(d - kappa(theta) r^2 / 2) r^(n+1)`` is
closed at every angle; the angle is integrated by Gauss-Legendre on the pieces between the
angles where a limit of the radial integral changes form (the pad's corners, the crossings of
the pad's edge with the conic ``q = d`` and the zeros of ``kappa``), where the integrand is
analytic, so a few nodes per piece reach rounding.

The removal width perpendicular to travel is exact: the projection of the contact region can
begin or end only at the projection of a point where the linear function is extreme along the
region's boundary (a corner of the pad inside the conic, a crossing of an edge with the conic,
a point of the conic whose normal is the projection direction); between consecutive such values
a single line test says whether the region is there.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import _kernels

ROUND = 0
RECT = 1

FLAT = _kernels.FLAT
UNCONSTRAINED = _kernels.UNCONSTRAINED
PARTIAL = _kernels.PARTIAL
FULL = _kernels.FULL

_jit = numba.njit(cache=True, fastmath=False, nogil=True)
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(20)
_BB_RTOL = 1e-9  # relative gap of the ratio's bounds at which an interval is not split
_BB_DTOL = 1e-14  # relative width of the offset's range at which an interval is not split
_BB_STACK = 128  # intervals held at once: one more per halving, 2^-47 of the range at most
_MAX_BREAKS = 24
_MIN_GRADE = 2.0**-40  # first graded step, as a share of the piece, where an end is a zero


@_jit
def quadric(k1: float, k2: float, beta: float) -> tuple[float, float, float]:
    """(A, B, C) of the part in the pad frame, the pad's u axis at ``beta`` (rad) from the k2
    principal direction."""
    c = math.cos(beta)
    sn = math.sin(beta)
    return k2 * c * c + k1 * sn * sn, (k1 - k2) * sn * c, k2 * sn * sn + k1 * c * c


@_jit
def _q(u: float, v: float, A: float, B: float, C: float) -> float:
    return 0.5 * (A * u * u + 2.0 * B * u * v + C * v * v)


@_jit
def _edge_roots(
    A2: float, B1: float, C0: float, lim: float, out: np.ndarray, n: int
) -> tuple[int, int]:
    """Roots of ``A2 x^2 / 2 + B1 x + C0 = 0`` with ``|x| <= lim`` appended to ``out[n:]``;
    returns (new n, number added)."""
    added = 0
    if A2 == 0.0:
        if B1 != 0.0:
            x = -C0 / B1
            if abs(x) <= lim:
                out[n] = x
                n += 1
                added += 1
        return n, added
    disc = B1 * B1 - 2.0 * A2 * C0
    if disc < 0.0:
        return n, added
    sq = math.sqrt(disc)
    # the root of larger magnitude first, the other from the product, so none cancels
    t = -(B1 + math.copysign(sq, B1)) if B1 != 0.0 else sq
    roots = (t / A2, (2.0 * C0) / t if t != 0.0 else -t / A2)
    for x in roots:
        if abs(x) <= lim:
            out[n] = x
            n += 1
            added += 1
    return n, added


@_jit
def offset_limits(
    shape: int, a: float, b: float, A: float, B: float, C: float
) -> tuple[float, float]:
    """(onset, full): the offset where contact begins (the lowest point of the part under the
    pad) and where the whole pad touches (the highest), m."""
    if shape == ROUND:
        # in the principal frame the extremes of q on the disk: centre and rim
        lo_k = 0.5 * (A + C) - math.sqrt(0.25 * (A - C) ** 2 + B * B)
        hi_k = 0.5 * (A + C) + math.sqrt(0.25 * (A - C) ** 2 + B * B)
        return min(0.0, lo_k) * a * a / 2.0, max(0.0, hi_k) * a * a / 2.0
    lo = 0.0
    hi = 0.0
    for su in (-1.0, 1.0):
        for sv in (-1.0, 1.0):
            qc = _q(su * a, sv * b, A, B, C)
            lo = min(lo, qc)
            hi = max(hi, qc)
        # stationary points of q along the edges u = +-a and v = +-b
        if C != 0.0:
            v = -B * su * a / C
            if abs(v) <= b:
                qe = _q(su * a, v, A, B, C)
                lo = min(lo, qe)
                hi = max(hi, qe)
        if A != 0.0:
            u = -B * su * b / A
            if abs(u) <= a:
                qe = _q(u, su * b, A, B, C)
                lo = min(lo, qe)
                hi = max(hi, qe)
    return lo, hi


@_jit
def _primitive(d: float, kappa: float, r: float, n: int) -> float:
    """``F(r)``, the radial integral of ``(d - kappa r^2 / 2) r^(n+1)`` from 0 to r."""
    r2 = r * r
    if n == 0:
        return r2 * (0.5 * d - 0.125 * kappa * r2)
    return r2 * r * (d / 3.0 - 0.1 * kappa * r2)


@_jit
def _rim(shape: int, a: float, b: float, theta: float) -> float:
    """Distance from the centre to the pad's edge along polar angle ``theta``, m."""
    if shape == ROUND:
        return a
    c = abs(math.cos(theta))
    sn = abs(math.sin(theta))
    if a * sn <= b * c:
        return a / c
    return b / sn


@_jit
def _radial(d: float, kappa: float, rim: float, n: int) -> float:
    """Integral of ``(d - kappa r^2 / 2) r^(n+1)`` over the part of [0, rim] in contact."""
    lo = 0.0
    hi = rim
    if kappa > 0.0:
        if d <= 0.0:
            return 0.0
        hi = min(rim, math.sqrt(2.0 * d / kappa))
    elif kappa == 0.0:
        if d <= 0.0:
            return 0.0
    elif d < 0.0:
        lo = math.sqrt(2.0 * d / kappa)
        if lo >= rim:
            return 0.0
    return _primitive(d, kappa, hi, n) - _primitive(d, kappa, lo, n)


@_jit
def _breaks(
    d: float, shape: int, a: float, b: float, A: float, B: float, C: float
) -> tuple[np.ndarray, int]:
    """Sorted angles in [0, pi] where the radial integral changes form."""
    out = np.empty(_MAX_BREAKS)
    out[0] = 0.0
    out[1] = math.pi
    n = 2
    # zeros of kappa(theta) = A c^2 + 2 B c s + C s^2: C t^2 + 2 B t + A = 0 in t = tan
    tmp = np.empty(2)
    m, _ = _edge_roots(2.0 * C, 2.0 * B, A, math.inf, tmp, 0)
    for i in range(m):
        th = math.atan(tmp[i])
        out[n] = th if th >= 0.0 else th + math.pi
        n += 1
    if C == 0.0 and A != 0.0:  # kappa has a zero at theta = pi/2 when C = 0
        out[n] = 0.5 * math.pi
        n += 1
    if shape == ROUND:
        # the rim crosses q = d where kappa(theta) = 2 d / a^2
        rho = 2.0 * d / (a * a)
        mid = 0.5 * (A + C)
        amp = math.sqrt(0.25 * (A - C) ** 2 + B * B)
        if amp > 0.0 and abs(rho - mid) <= amp:
            phi = math.atan2(B, 0.5 * (A - C))
            base = math.acos((rho - mid) / amp)
            for sgn in (-1.0, 1.0):
                th = 0.5 * (phi + sgn * base)
                while th < 0.0:
                    th += math.pi
                while th > math.pi:
                    th -= math.pi
                out[n] = th
                n += 1
    else:
        corner = math.atan2(b, a)
        out[n] = corner
        out[n + 1] = math.pi - corner
        n += 2
        # edge u = a: C v^2 / 2 + B a v + A a^2 / 2 - d = 0
        m, _ = _edge_roots(C, B * a, 0.5 * A * a * a - d, b, tmp, 0)
        for i in range(m):
            th = math.atan2(tmp[i], a)
            out[n] = th if th >= 0.0 else th + math.pi
            n += 1
        # edge v = b: A u^2 / 2 + B b u + C b^2 / 2 - d = 0
        m, _ = _edge_roots(A, B * b, 0.5 * C * b * b - d, a, tmp, 0)
        for i in range(m):
            out[n] = math.atan2(b, tmp[i])
            n += 1
    res = np.sort(out[:n])
    return res, n


@_jit
def _piece(
    t0: float, t1: float, d: float, shape: int, a: float, b: float, k1: float, k2: float,
    beta: float, n: int, rim_only: bool,
) -> float:  # fmt: skip
    """Gauss-Legendre over principal-frame angles [t0, t1] of the radial integral (or, with
    ``rim_only``, of its primitive at the pad's edge)."""
    h = 0.5 * (t1 - t0)
    mid = 0.5 * (t0 + t1)
    acc = 0.0
    for i in range(_NODES.size):
        th = mid + h * _NODES[i]
        c = math.cos(th)
        sn = math.sin(th)
        kappa = k2 * c * c + k1 * sn * sn
        rim = _rim(shape, a, b, th - beta)
        value = _primitive(d, kappa, rim, n) if rim_only else _radial(d, kappa, rim, n)
        acc += _WEIGHTS[i] * value
    return h * acc


@_jit
def _ellipse_piece(t0: float, t1: float, d: float, k1: float, k2: float, n: int) -> float:
    """The primitive at the conic, ``F(sqrt(2 d / kappa))``, integrated over [t0, t1] in the
    conic's own parameter phi, ``tan(theta) = sqrt(k2 / k1) tan(phi)`` (k1 and k2 of one
    sign), in which the conic's ``1 / kappa`` is flat."""
    r1 = math.sqrt(abs(k1))
    r2 = math.sqrt(abs(k2))
    p0 = _to_phi(t0, r1, r2)
    p1 = _to_phi(t1, r1, r2)
    h = 0.5 * (p1 - p0)
    mid = 0.5 * (p0 + p1)
    acc = 0.0
    for i in range(_NODES.size):
        phi = mid + h * _NODES[i]
        cp = math.cos(phi)
        sp = math.sin(phi)
        den = abs(k1) * cp * cp + abs(k2) * sp * sp
        kappa = math.copysign(abs(k1 * k2) / den, k1)
        acc += _WEIGHTS[i] * (r1 * r2 / den) * _primitive(d, kappa, math.sqrt(2.0 * d / kappa), n)
    return h * acc


@_jit
def _to_phi(theta: float, r1: float, r2: float) -> float:
    """The conic's parameter of angle theta in [0, pi], continuous and increasing."""
    phi = math.atan2(r1 * math.sin(theta), r2 * math.cos(theta))
    if phi < 0.0:
        phi += 2.0 * math.pi
    return phi


@_jit
def weighted_force(
    d: float, shape: int, a: float, b: float, A: float, B: float, C: float, s: float, n: int,
    k1: float, k2: float, beta: float,
) -> float:  # fmt: skip
    """``s`` times the integral of ``max(0, d - q) r^n`` over the pad: the contact force (N)
    for ``n = 0``, the force's first moment about the centre (N m) for ``n = 1``.

    ``beta`` is the angle of the pad frame from the principal frame, in which the angle is
    integrated. On a piece where the conic bounds the contact, a definite quadric's piece is
    integrated in the conic's own parameter (a long thin ellipse then needs no more nodes
    than a round one) and a saddle's piece is graded towards its ends when they lie close to
    a direction where kappa vanishes, where the integrand has a pole just outside the piece.
    """
    raw, m = _breaks(d, shape, a, b, A, B, C)
    brk = np.empty(m + 2)
    for j in range(m):
        th = raw[j] + beta
        while th < 0.0:
            th += math.pi
        while th > math.pi:
            th -= math.pi
        brk[j] = th
    brk[m] = 0.0
    brk[m + 1] = math.pi
    brk = np.sort(brk)
    definite = k1 * k2 > 0.0
    zeros = np.empty(4)
    nz = 0
    if k1 * k2 < 0.0:
        z = math.atan(math.sqrt(-k2 / k1))
        zeros[0] = z
        zeros[1] = math.pi - z
        zeros[2] = z - math.pi
        zeros[3] = 2.0 * math.pi - z
        nz = 4
    total = 0.0
    for j in range(m + 1):
        t0 = brk[j]
        t1 = brk[j + 1]
        span = t1 - t0
        if span <= 0.0:
            continue
        tm = 0.5 * (t0 + t1)
        c = math.cos(tm)
        sn = math.sin(tm)
        kappa = k2 * c * c + k1 * sn * sn
        rim = _rim(shape, a, b, tm - beta)
        conic = kappa != 0.0 and 0.0 < 2.0 * d / kappa < rim * rim
        if conic and definite:
            # convex: the ellipse bounds the contact; concave: the ring from it to the edge
            ring = _ellipse_piece(t0, t1, d, k1, k2, n)
            if d > 0.0:
                total += ring
            else:
                total += _piece(t0, t1, d, shape, a, b, k1, k2, beta, n, True) - ring
            continue
        if not conic or nz == 0:
            total += _piece(t0, t1, d, shape, a, b, k1, k2, beta, n, False)
            continue
        # graded towards each end by its distance to the nearest zero of kappa
        d0 = math.inf
        d1 = math.inf
        for i in range(nz):
            d0 = min(d0, abs(zeros[i] - t0))
            d1 = min(d1, abs(zeros[i] - t1))
        # an end on the zero itself starts at 2^-40 of the piece: the doubling must end
        lo = t0
        step = max(d0, span * _MIN_GRADE)
        while step < 0.25 * span and lo + step < tm:
            total += _piece(lo, lo + step, d, shape, a, b, k1, k2, beta, n, False)
            lo += step
            step *= 2.0
        hi = t1
        step = max(d1, span * _MIN_GRADE)
        while step < 0.25 * span and hi - step > tm:
            total += _piece(hi - step, hi, d, shape, a, b, k1, k2, beta, n, False)
            hi -= step
            step *= 2.0
        total += _piece(lo, hi, d, shape, a, b, k1, k2, beta, n, False)
    return 2.0 * s * max(total, 0.0)  # the other half-turn by central symmetry


@_jit
def full_moments(
    shape: int, a: float, b: float, A: float, B: float, C: float, n: int
) -> tuple[float, float]:
    """(integral of r^n, integral of q r^n) over the whole pad: the force with the whole pad
    in contact is ``s (d M - Q)``."""
    if shape == ROUND:
        M = 2.0 * math.pi * a ** (n + 2.0) / (n + 2.0)
        Q = 0.5 * math.pi * (A + C) * a ** (n + 4.0) / (n + 4.0)
        return M, Q
    if n == 0:  # the B u v term integrates to zero over the centred rectangle
        return 4.0 * a * b, 2.0 * a * b * (A * a * a + C * b * b) / 3.0
    corner = math.atan2(b, a)
    edges = (0.0, corner, math.pi - corner, math.pi)
    M = 0.0
    Q = 0.0
    for j in range(3):
        t0 = edges[j]
        t1 = edges[j + 1]
        h = 0.5 * (t1 - t0)
        mid = 0.5 * (t0 + t1)
        for i in range(_NODES.size):
            th = mid + h * _NODES[i]
            c = math.cos(th)
            sn = math.sin(th)
            kappa = A * c * c + 2.0 * B * c * sn + C * sn * sn
            rim = _rim(shape, a, b, th)
            # M and Q are the primitive's parts with and without the offset
            m_part = _primitive(1.0, 0.0, rim, n)
            M += h * _WEIGHTS[i] * m_part
            Q += h * _WEIGHTS[i] * (m_part - _primitive(1.0, kappa, rim, n))
    return 2.0 * M, 2.0 * Q


@_jit
def _line_touches(
    t: float, nu: float, nv: float, a: float, b: float, A: float, B: float, C: float, d: float
) -> bool:
    """Whether the line ``nu u + nv v = t`` meets the rectangle where ``q <= d``."""
    mu = -nv  # the line's direction
    mv = nu
    lo = -math.inf
    hi = math.inf
    for p0, m0, lim in ((t * nu, mu, a), (t * nv, mv, b)):
        if m0 == 0.0:
            if abs(p0) > lim:
                return False
        else:
            s1 = (-lim - p0) / m0
            s2 = (lim - p0) / m0
            lo = max(lo, min(s1, s2))
            hi = min(hi, max(s1, s2))
    if lo > hi:
        return False
    pu = t * nu
    pv = t * nv
    # q(p + sigma m) = q0 + sigma g1 + sigma^2 g2 / 2
    q0 = _q(pu, pv, A, B, C)
    g1 = A * pu * mu + B * (pu * mv + pv * mu) + C * pv * mv
    g2 = A * mu * mu + 2.0 * B * mu * mv + C * mv * mv
    best = min(q0 + lo * g1 + 0.5 * g2 * lo * lo, q0 + hi * g1 + 0.5 * g2 * hi * hi)
    if g2 > 0.0:
        sg = -g1 / g2
        if lo < sg < hi:
            best = min(best, q0 + sg * g1 + 0.5 * g2 * sg * sg)
    return best <= d


@_jit
def rect_width(d: float, a: float, b: float, A: float, B: float, C: float, alpha: float) -> float:
    """Width (m) of the contact region of the rectangle perpendicular to travel, the pad's u
    axis at ``alpha`` (rad) from the travel direction: the length of the region's projection
    on ``n = (sin alpha, cos alpha)`` of the pad frame."""
    nu = math.sin(alpha)
    nv = math.cos(alpha)
    ts = np.empty(16)
    k = 0
    for su in (-1.0, 1.0):
        for sv in (-1.0, 1.0):
            if _q(su * a, sv * b, A, B, C) <= d:
                ts[k] = su * a * nu + sv * b * nv
                k += 1
    tmp = np.empty(2)
    m, _ = _edge_roots(C, B * a, 0.5 * A * a * a - d, b, tmp, 0)
    for i in range(m):
        ts[k] = a * nu + tmp[i] * nv
        ts[k + 1] = -ts[k]
        k += 2
    m, _ = _edge_roots(A, B * b, 0.5 * C * b * b - d, a, tmp, 0)
    for i in range(m):
        ts[k] = tmp[i] * nu + b * nv
        ts[k + 1] = -ts[k]
        k += 2
    det = A * C - B * B
    if det != 0.0:
        # points of the conic whose normal is n: p = lambda Q^-1 n
        iu = (C * nu - B * nv) / det
        iv = (-B * nu + A * nv) / det
        D = nu * iu + nv * iv
        if D != 0.0 and d / D > 0.0:
            lam = math.sqrt(2.0 * d / D)
            if abs(lam * iu) <= a and abs(lam * iv) <= b:
                ts[k] = lam * D
                ts[k + 1] = -lam * D
                k += 2
    if d >= 0.0:
        ts[k] = 0.0
        k += 1
    if k < 2:
        return 0.0
    vals = np.sort(ts[:k])
    total = 0.0
    for i in range(k - 1):
        gap = vals[i + 1] - vals[i]
        if gap > 0.0 and _line_touches(0.5 * (vals[i] + vals[i + 1]), nu, nv, a, b, A, B, C, d):
            total += gap
    return total


@_jit
def width(
    d: float, shape: int, a: float, b: float, k1: float, k2: float, A: float, B: float,
    C: float, heading: float, alpha: float,
) -> float:  # fmt: skip
    """Removal width perpendicular to travel at offset ``d``, m."""
    if shape == ROUND:
        return _kernels.exact_width(d, k1, k2, a, heading)
    return rect_width(d, a, b, A, B, C, alpha)


@_jit
def ratio(
    d: float, shape: int, a: float, b: float, k1: float, k2: float, A: float, B: float,
    C: float, s: float, n: int, heading: float, alpha: float,
) -> float:  # fmt: skip
    """Speed-weighted force per unit removal width at offset ``d``, N m^n / m."""
    w = width(d, shape, a, b, k1, k2, A, B, C, heading, alpha)
    if w <= 0.0:
        return 0.0
    beta = heading + alpha
    return weighted_force(d, shape, a, b, A, B, C, s, n, k1, k2, beta) / w


_root = _kernels.root_finder(ratio)


@_jit
def classify(d: float, lo: float, full: float, k1: float, k2: float, d_unc: float) -> int:
    """Contact case at offset ``d``: flat, the conic inside the pad, partial, the whole pad."""
    if k1 == 0.0 and k2 == 0.0:
        return FLAT
    if d >= full:
        return FULL
    if k2 > 0.0 and d <= d_unc:
        return UNCONSTRAINED
    return PARTIAL


@_jit
def _unconstrained_limit(
    shape: int, a: float, b: float, k1: float, k2: float, A: float, B: float, C: float
) -> float:
    """Largest offset at which the pressure ellipse still lies inside the pad (k2 > 0)."""
    if k2 <= 0.0:
        return 0.0
    if shape == ROUND:
        return k2 * a * a / 2.0
    det = A * C - B * B
    return min(a * a * det / (2.0 * C), b * b * det / (2.0 * A))


@_jit
def law(
    value: float, from_force: bool, shape: int, a: float, b: float, k1: float, k2: float,
    s: float, n: int, heading: float, alpha: float,
) -> tuple[float, float, float, float, int, int]:  # fmt: skip
    """The law at one point: from a force (N) or from ``g``, the target speed-weighted force
    per width (the depth times the travel speed over Preston's coefficient and the speed
    factor). Returns (force, offset, ratio, width, case, number of offsets with this ratio).
    """
    beta = heading + alpha
    A, B, C = quadric(k1, k2, beta)
    lo, full = offset_limits(shape, a, b, A, B, C)
    d_unc = _unconstrained_limit(shape, a, b, k1, k2, A, B, C)
    M, Q = full_moments(shape, a, b, A, B, C, n)
    w_full = width(full + 1.0, shape, a, b, k1, k2, A, B, C, heading, alpha)
    if from_force:
        f = value
        if f <= 0.0:
            d = lo
        else:
            M0, Q0 = full_moments(shape, a, b, A, B, C, 0)
            d = (f / s + Q0) / M0
            if d < full:
                d = _offset_for_force(f, lo, full, shape, a, b, A, B, C, s, k1, k2, beta)
        w = width(d, shape, a, b, k1, k2, A, B, C, heading, alpha)
        g = weighted_force(d, shape, a, b, A, B, C, s, n, k1, k2, beta) / w if w > 0.0 else 0.0
        count = 1
        if k2 < 0.0 and g > 0.0:
            count = _count_roots(g, lo, full, shape, a, b, k1, k2, A, B, C, s, n, heading, alpha)
        return f, max(0.0, d - lo), g, w, classify(d, lo, full, k1, k2, d_unc), count
    g = value
    if g <= 0.0:
        return 0.0, 0.0, 0.0, width(lo, shape, a, b, k1, k2, A, B, C, heading, alpha), \
            classify(lo, lo, full, k1, k2, d_unc), 1  # fmt: skip
    # the whole pad in contact: the ratio is linear in the offset
    d_all = (g * w_full / s + Q) / M
    count = 0
    if d_all >= full:
        d = d_all
        count = 1
    if k1 == 0.0 and k2 == 0.0:
        d = d_all
        count = 1
    elif k2 > 0.0 and shape == RECT and n == 0:
        # the ellipse inside the pad (eqs. 3.30, 3.47 with the pad frame's quadric)
        det = A * C - B * B
        nu = math.sin(alpha)
        nv = math.cos(alpha)
        D = (nu * (C * nu - B * nv) + nv * (-B * nu + A * nv)) / det
        d_u = (g * 2.0 * math.sqrt(2.0 * D * det) / (s * math.pi)) ** (2.0 / 3.0)
        if d_u <= d_unc:
            d = d_u
            count = 1
    if count == 0 and k2 >= 0.0:
        # one region: the ratio rises with the offset (the tests check it on random parts)
        f_hi = ratio(full, shape, a, b, k1, k2, A, B, C, s, n, heading, alpha) - g
        params = (shape, a, b, k1, k2, A, B, C, s, n, heading, alpha)
        d = full if f_hi <= 0.0 else _root(params, g, lo, full, -g, f_hi)
        count = 1
    if count == 0 or (k2 < 0.0 and d_all >= full):
        d_first, found = _crossings(g, lo, full, shape, a, b, k1, k2, A, B, C, s, n, heading,
                                    alpha)  # fmt: skip
        if found > 0:
            d = d_first
            count += found
        elif count == 0:  # rounding at the top of the range
            d = full
            count = 1
    if d >= full:  # the whole pad: the force is linear in the offset
        M0, Q0 = (M, Q) if n == 0 else full_moments(shape, a, b, A, B, C, 0)
        return s * (d * M0 - Q0), d - lo, g, w_full, classify(d, lo, full, k1, k2, d_unc), count
    w = width(d, shape, a, b, k1, k2, A, B, C, heading, alpha)
    f = weighted_force(d, shape, a, b, A, B, C, s, 0, k1, k2, beta)
    return f, max(0.0, d - lo), g, w, classify(d, lo, full, k1, k2, d_unc), count


@_jit
def _offset_for_force(
    f: float, lo: float, hi: float, shape: int, a: float, b: float, A: float, B: float,
    C: float, s: float, k1: float, k2: float, beta: float,
) -> float:  # fmt: skip
    """Offset in [lo, hi] at which the contact force is ``f``: the force rises with the offset
    (its derivative is the contact area), so bisection with secant steps (Illinois)."""
    xa, fa = lo, -f
    xb, fb = hi, weighted_force(hi, shape, a, b, A, B, C, s, 0, k1, k2, beta) - f
    if fb <= 0.0:
        return hi
    best, best_r = xb, fb
    side = 0
    for _ in range(300):
        x = (xa * fb - xb * fa) / (fb - fa)
        if not (xa < x < xb):
            x = 0.5 * (xa + xb)
        fx = weighted_force(x, shape, a, b, A, B, C, s, 0, k1, k2, beta) - f
        if abs(fx) < abs(best_r):
            best, best_r = x, fx
        if abs(fx) <= 1e-15 * f:
            return x
        if fx > 0.0:
            xb, fb = x, fx
            if side == 1:
                fa *= 0.5
            side = 1
        else:
            xa, fa = x, fx
            if side == -1:
                fb *= 0.5
            side = -1
        if xb - xa <= 1e-15 * max(abs(xa), abs(xb)) + 1e-300:
            break
    return best


@_jit
def _chord(shape: int, a: float, b: float, alpha: float) -> float:
    """Longest chord of the pad along the travel (m): the chord through the centre, the pad
    being convex and centrally symmetric; the travel is ``(cos alpha, -sin alpha)`` in the
    pad frame."""
    if shape == ROUND:
        return 2.0 * a
    c = abs(math.cos(alpha))
    sn = abs(math.sin(alpha))
    return min(2.0 * a / c if c > 0.0 else math.inf, 2.0 * b / sn if sn > 0.0 else math.inf)


@_jit
def _crossings(
    g: float, lo: float, full: float, shape: int, a: float, b: float, k1: float, k2: float,
    A: float, B: float, C: float, s: float, n: int, heading: float, alpha: float,
) -> tuple[float, int]:  # fmt: skip
    """(first offset in (lo, full] where the ratio reaches ``g``, number of offsets in
    (lo, full) where ``ratio - g`` changes sign), found with certainty by branch and bound.

    Bounds: the speed-weighted force ``S(d)`` and the width ``w(d)`` both never decrease
    with the offset (the pressure ``s max(0, d - q)`` does not at any point, and the contact
    region ``{q <= d}`` only grows, so its projection does too). On ``[d0, d1]`` therefore
    ``S(d0) / w(d1) <= ratio(d) <= S(d1) / w(d0)``. Where ``w(d0)`` vanishes (the onset) a
    second upper bound holds: ``S(d) <= s (d - lo) r_max^n area(d)`` and the contact's area
    is at most its width times the pad's longest chord ``L`` along the travel, so
    ``ratio(d) <= s (d - lo) r_max^n L``.

    The range is split in halves, the lower half searched first; an interval is dropped
    when its upper bound is below ``g`` (no offset in it reaches ``g``) or its lower bound
    above it (no sign change), and kept whole when its bounds are within ``_BB_RTOL g`` of
    each other (or it is ``_BB_DTOL`` of the range wide, where the width jumps). So every
    offset below the returned one has a ratio below ``g (1 + _BB_RTOL)``: no crossing that
    rises more than that above the target is missed. In the first interval whose ends
    straddle ``g`` Brent's method finds the crossing to rounding. A kept interval counts one
    crossing when its ends are on either side of ``g`` and none otherwise (a hump that
    touches ``g`` by less than the tolerance).
    """
    if g <= 0.0 or full <= lo:
        return lo, 0
    r_n = 1.0
    if n == 1:
        r_n = a if shape == ROUND else math.hypot(a, b)
    onset_slope = s * r_n * _chord(shape, a, b, alpha)
    beta = heading + alpha
    span = full - lo
    d_tol = _BB_DTOL * span
    # the stack of intervals: ends, S and w at each; the lower half on top
    st = np.empty((_BB_STACK, 6))
    st[0, 0] = lo
    st[0, 1] = 0.0
    st[0, 2] = width(lo, shape, a, b, k1, k2, A, B, C, heading, alpha)
    st[0, 3] = full
    st[0, 4] = weighted_force(full, shape, a, b, A, B, C, s, n, k1, k2, beta)
    st[0, 5] = width(full, shape, a, b, k1, k2, A, B, C, heading, alpha)
    top = 1
    first = math.nan
    count = 0
    while top > 0:
        top -= 1
        d0, S0, w0, d1, S1, w1 = st[top, 0], st[top, 1], st[top, 2], st[top, 3], st[top, 4], \
            st[top, 5]  # fmt: skip
        upper = onset_slope * (d1 - lo)
        if w0 > 0.0:
            upper = min(upper, S1 / w0)
        if upper < g:
            continue
        lower = S0 / w1 if w1 > 0.0 else 0.0
        if lower > g:
            continue
        r0 = S0 / w0 - g if w0 > 0.0 else -g
        r1 = S1 / w1 - g if w1 > 0.0 else -g
        if upper - lower <= _BB_RTOL * g or d1 - d0 <= d_tol or top + 2 > _BB_STACK:
            if (r0 < 0.0) != (r1 < 0.0):
                count += 1
                if count == 1:
                    if r1 == 0.0:
                        first = d1
                    else:
                        params = (shape, a, b, k1, k2, A, B, C, s, n, heading, alpha)
                        first = _root(params, g, d0, d1, r0, r1)
            continue
        m = 0.5 * (d0 + d1)
        Sm = weighted_force(m, shape, a, b, A, B, C, s, n, k1, k2, beta)
        wm = width(m, shape, a, b, k1, k2, A, B, C, heading, alpha)
        st[top, 0], st[top, 1], st[top, 2] = m, Sm, wm
        st[top, 3], st[top, 4], st[top, 5] = d1, S1, w1
        st[top + 1, 0], st[top + 1, 1], st[top + 1, 2] = d0, S0, w0
        st[top + 1, 3], st[top + 1, 4], st[top + 1, 5] = m, Sm, wm
        top += 2
    if count == 0:
        return full, 0
    return first, count


@_jit
def _count_roots(
    g: float, lo: float, full: float, shape: int, a: float, b: float, k1: float, k2: float,
    A: float, B: float, C: float, s: float, n: int, heading: float, alpha: float,
) -> int:  # fmt: skip
    """How many offsets have ratio ``g``: the sign changes below the full pad
    (:func:`_crossings`) and the root above it, where the ratio rises linearly."""
    _, found = _crossings(g, lo, full, shape, a, b, k1, k2, A, B, C, s, n, heading, alpha)
    M, Q = full_moments(shape, a, b, A, B, C, n)
    w_full = width(full + 1.0, shape, a, b, k1, k2, A, B, C, heading, alpha)
    if (g * w_full / s + Q) / M >= full:
        found += 1
    return max(found, 1)


@_jit
def law_many(
    value: np.ndarray, from_force: bool, shape: int, a: float, b: float, k1: np.ndarray,
    k2: np.ndarray, s: float, n: int, heading: np.ndarray, alpha: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """:func:`law` over flat arrays of one length."""
    m = value.size
    f = np.empty(m)
    d = np.empty(m)
    g = np.empty(m)
    w = np.empty(m)
    case = np.empty(m, dtype=np.int8)
    count = np.empty(m, dtype=np.int32)
    for i in range(m):
        f[i], d[i], g[i], w[i], c, count[i] = law(
            value[i], from_force, shape, a, b, k1[i], k2[i], s, n, heading[i], alpha
        )
        case[i] = c
    return f, d, g, w, case, count
