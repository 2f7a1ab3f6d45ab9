"""Compiled scalar kernels of the contact model and the force-for-depth law.

Everything here works on plain floats in SI units and is compiled with numba, so that one
call of the law costs about a microsecond in every contact case; the public wrappers in
:mod:`.contact` and :mod:`.law` validate input and build named results around them.

Notation (thesis sec. 3.4-3.5): the part is ``z = (k2 x^2 + k1 y^2) / 2`` in the pad frame
(x along the minimum-curvature direction), the pad a disk of radius ``R`` whose pressure is
``p = s * max(0, d - z)`` with ``s`` the pad stiffness. ``d`` is the *offset*: the compression
at the pad centre. For convex surfaces it is the maximum compression the thesis calls d; on
concave and saddle surfaces it may be negative (the centre lifts off and the rim carries the
load). ``rho = 2 d / R^2`` compares the offset with the curvatures: the rim point at polar
angle theta touches when ``k2 cos^2 + k1 sin^2 <= rho``.

The force integral in polar form has a closed radial integral at every angle; integrated over
the angle it gives one closed form for every surface shape (the angular integrals of the
thesis's eqs. 3.39 and 3.40, extended to the arctanh forms of saddles and to concave rims).

A speed that varies over the pad (the pad's free rotation) enters as ``weights``: the speed at
radius r over the centre's is ``1 + sum_n weights[n-1] (r / R)^(2n)``, and the law solves for
the force weighted by it (:func:`weighted_force`). An empty array is a speed constant over the
pad; the kernels then reduce to the closed forms.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numba
import numpy as np

# Contact-case codes; must match ContactCase in .contact.
FLAT = 0
UNCONSTRAINED = 1
PARTIAL = 2
FULL = 3

WIDTH_EXACT = 0
WIDTH_THESIS = 1
_CHUNK_BITS = 8  # the parallel batch is cut into 2^8 contiguous chunks

_HALF_PI = 0.5 * math.pi
_jit = numba.njit(cache=True, fastmath=False, nogil=True)


@_jit
def _atanh_from(a: float, one_minus_a2: float) -> float:
    """artanh(a) for 0 <= a < 1, accurate also close to 1 where 1 - a^2 is given separately."""
    if a < 0.5:
        return math.atanh(a)
    return 0.5 * math.log((1.0 + a) * (1.0 + a) / one_minus_a2)


@_jit
def _t_pos(k1: float, k2: float, rho: float, full_quadrant: bool) -> float:
    """Integral of 1/(k2 cos^2 + k1 sin^2) over [theta*, pi/2], where the pressure region
    ends inside the pad (requires k1 > 0 and rho > 0)."""
    if full_quadrant:  # theta* = 0: only reached with k2 > 0
        return _HALF_PI / math.sqrt(k1 * k2)
    u = math.sqrt((k1 - rho) / (rho - k2))  # cot(theta*)
    if k2 > 0.0:
        return math.atan(u * math.sqrt(k2 / k1)) / math.sqrt(k1 * k2)
    if k2 == 0.0:
        return u / k1
    a = u * math.sqrt(-k2 / k1)
    one_minus_a2 = rho * (k1 - k2) / (k1 * (rho - k2))
    return _atanh_from(a, one_minus_a2) / math.sqrt(-k1 * k2)


@_jit
def _t_neg(k1: float, k2: float, rho: float, full_quadrant: bool) -> float:
    """Integral of 1/(k2 cos^2 + k1 sin^2) over [0, theta*], where the centre is out of
    contact and the pressure region starts inside the pad (requires k2 < 0 and rho < 0)."""
    if full_quadrant:  # theta* = pi/2: the whole rim touches, only reached with k1 < 0
        return -_HALF_PI / math.sqrt(k1 * k2)
    t = math.sqrt((rho - k2) / (k1 - rho))  # tan(theta*)
    if k1 < 0.0:
        return -math.atan(t * math.sqrt(k1 / k2)) / math.sqrt(k1 * k2)
    if k1 == 0.0:
        return t / k2
    b = t * math.sqrt(-k1 / k2)
    one_minus_b2 = rho * (k1 - k2) / (k2 * (k1 - rho))
    return -_atanh_from(b, one_minus_b2) / math.sqrt(-k1 * k2)


@_jit
def _theta_minus_sincos(theta: float, sc: float) -> float:
    """``theta - sin(theta) cos(theta)`` without cancellation when theta is small."""
    if theta > 0.25:
        return theta - sc
    # (x - sin x) / 2 with x = 2 theta, by its Taylor series (terms to x^17 suffice here)
    x = 2.0 * theta
    x2 = x * x
    term = x * x2 / 6.0
    total = 0.0
    for n in range(1, 9):
        total += term
        term *= -x2 / ((2 * n + 2) * (2 * n + 3))
    return 0.5 * total


@_jit
def min_offset(k2: float, R: float) -> float:
    """Offset at which contact begins (force zero): the lowest point of the part under the pad."""
    return min(0.0, k2) * R * R / 2.0


@_jit
def full_offset(k1: float, R: float) -> float:
    """Offset from which the whole pad is in contact."""
    return max(0.0, k1) * R * R / 2.0


@_jit
def force_and_area(d: float, k1: float, k2: float, R: float, s: float) -> tuple[float, float]:
    """Contact force (N) and contact area (m^2) at offset ``d`` (m).

    The area is the derivative of the force with respect to the offset, divided by ``s``.
    """
    R2 = R * R
    if d <= min_offset(k2, R):
        return 0.0, 0.0
    rho = 2.0 * d / R2
    if rho >= k1:  # the whole rim touches
        theta = _HALF_PI
        sc = 0.0
        full_q = True
    elif rho <= k2:  # no rim point touches (unconstrained ellipse)
        theta = 0.0
        sc = 0.0
        full_q = True
    else:
        sin2 = (rho - k2) / (k1 - k2)
        theta = math.atan2(math.sqrt(rho - k2), math.sqrt(k1 - rho))
        sc = math.sqrt(sin2 * (1.0 - sin2))
        full_q = False
    # (k1 + k2) theta + (k2 - k1) sin cos, regrouped so that small theta loses no digits
    t_minus = _theta_minus_sincos(theta, sc)
    angular = k1 * t_minus + k2 * (2.0 * theta - t_minus)
    force = 2.0 * d * R2 * theta - 0.25 * R2 * R2 * angular
    area = 2.0 * R2 * theta
    if d > 0.0 and theta < _HALF_PI:
        tp = _t_pos(k1, k2, rho, full_q)
        force += 2.0 * d * d * tp
        area += 4.0 * d * tp
    elif d < 0.0 and theta > 0.0:
        tn = _t_neg(k1, k2, rho, full_q)
        force -= 2.0 * d * d * tn
        area -= 4.0 * d * tn
    return s * max(force, 0.0), max(area, 0.0)


@_jit
def classify(d: float, k1: float, k2: float, R: float) -> int:
    """Contact case at offset ``d``."""
    if k1 == 0.0 and k2 == 0.0:
        return FLAT
    if d >= full_offset(k1, R):
        return FULL
    if k2 > 0.0 and d <= k2 * R * R / 2.0:
        return UNCONSTRAINED
    return PARTIAL


@_jit
def max_compression(d: float, k2: float, R: float) -> float:
    """Largest pad compression over the contact, m (equals ``d`` on convex surfaces)."""
    return max(0.0, d - min_offset(k2, R))


@_jit
def exact_width(d: float, k1: float, k2: float, R: float, heading: float) -> float:
    """Removal width perpendicular to travel: the length of the contact region's projection.

    ``heading`` is the angle between travel and the k2 principal direction. The extremes of a
    linear function over the contact region (disk intersected with the conic ``q <= d``) lie
    at the disk's support point, at a point of the conic whose normal is the projection
    direction, or at a corner where circle and conic cross; the width is read off those
    candidates, each kept only if it lies in the region.
    """
    if d <= min_offset(k2, R):
        return 0.0
    R2 = R * R
    rho = 2.0 * d / R2
    if rho >= k1:  # whole rim in contact: the projection is the full diameter
        return 2.0 * R
    nx = abs(math.sin(heading))
    ny = abs(math.cos(heading))
    q_rim = 0.5 * R2 * (k2 * nx * nx + k1 * ny * ny)
    if d >= 0.0:
        # Star-shaped, centrally symmetric region: width = 2 * max(n . p).
        if q_rim <= d:
            return 2.0 * R
        best = 0.0
        if rho > k2:  # circle and conic cross
            cos2c = (k1 + k2 - 2.0 * rho) / (k1 - k2)
            cos2c = min(1.0, max(-1.0, cos2c))
            cc = math.sqrt(0.5 * (1.0 + cos2c))
            sc = math.sqrt(0.5 * (1.0 - cos2c))
            best = R * (nx * cc + ny * sc)
        if k2 != 0.0:
            D = nx * nx / k2 + ny * ny / k1
            if D > 0.0:
                mu = math.sqrt(2.0 * d / D)
                px = mu * nx / k2
                py = mu * ny / k1
                if px * px + py * py <= R2 * (1.0 + 1e-12):
                    best = max(best, mu * D)
        return 2.0 * best
    # d < 0 and not the whole rim: two lobes around (+-R, 0); project the one with x > 0.
    cos2c = (k1 + k2 - 2.0 * rho) / (k1 - k2)
    cos2c = min(1.0, max(-1.0, cos2c))
    cc = math.sqrt(0.5 * (1.0 + cos2c))
    sc = math.sqrt(0.5 * (1.0 - cos2c))
    hi = R * (nx * cc + ny * sc)
    lo = R * (nx * cc - ny * sc)
    if q_rim <= d and nx > 0.0:
        hi = max(hi, R)
    D = nx * nx / k2 + ny * ny / k1 if k1 != 0.0 else 0.0  # k1 = 0: straight edges, corners do
    if D < 0.0:
        mu = math.sqrt(2.0 * d / D)
        for sign in (-1.0, 1.0):
            px = sign * mu * nx / k2
            py = sign * mu * ny / k1
            if px > 0.0 and px * px + py * py <= R2 * (1.0 + 1e-12):
                v = sign * mu * D
                hi = max(hi, v)
                lo = min(lo, v)
    if lo >= 0.0:
        return 2.0 * (hi - lo)
    return 2.0 * max(hi, -lo)


@_jit
def thesis_width(d: float, k1: float, k2: float, R: float, heading: float) -> float:
    """The thesis's width, ``min(2R, sqrt(d) * w_s)`` (eqs. 3.25, 3.27; sec. 3.5.3).

    Defined for ``k2 >= 0``; a cylinder (``k2 = 0``) gives ``2R``.
    """
    if d <= 0.0:
        return 0.0 if (k1 > 0.0 or k2 > 0.0) else 2.0 * R
    if k2 == 0.0:
        return 2.0 * R
    sn = math.sin(heading)
    cs = math.cos(heading)
    ws = 2.0 * math.sqrt(2.0 * (sn * sn / k2 + cs * cs / k1))
    return min(2.0 * R, math.sqrt(d) * ws)


@_jit
def width(d: float, k1: float, k2: float, R: float, heading: float, mode: int) -> float:
    if mode == WIDTH_THESIS:
        return thesis_width(d, k1, k2, R, heading)
    return exact_width(d, k1, k2, R, heading)


@_jit
def offset_for_force(f: float, k1: float, k2: float, R: float, s: float) -> float:
    """Offset ``d`` at which the contact force is ``f`` (inverse of :func:`force_and_area`).

    Closed forms where the thesis has them (eqs. 3.30, 3.48); elsewhere Newton's method from
    above, which converges monotonically because the force is convex in the offset.
    """
    R2 = R * R
    d_min = min_offset(k2, R)
    if f <= 0.0:
        return d_min
    d_full = full_offset(k1, R)
    f_full, _ = force_and_area(d_full, k1, k2, R, s)
    if f >= f_full:  # eq. 3.48
        return f / (s * math.pi * R2) + R2 * (k1 + k2) / 8.0
    if k2 > 0.0:
        d_unc = k2 * R2 / 2.0
        f_unc, _ = force_and_area(d_unc, k1, k2, R, s)
        if f <= f_unc:  # eq. 3.30
            return math.sqrt(f * math.sqrt(k1 * k2) / (s * math.pi))
    d = d_full
    for _ in range(100):
        g, a = force_and_area(d, k1, k2, R, s)
        if a <= 0.0:
            return d
        d_new = d - (g - f) / (s * a)
        if d_new <= d_min:  # rounding near the onset of contact: halve the step instead
            d_new = 0.5 * (d + d_min)
        if abs(d_new - d) <= 1e-15 * max(abs(d), R2 * (abs(k1) + abs(k2))):
            return d_new
        d = d_new
    return d


# Gauss-Legendre nodes on [-1, 1] for the angular integral of the speed-weighted force, per
# piece of the angle; pieces near a zero of the curvature along the angle are graded.
_ANGLE_NODES, _ANGLE_WEIGHTS = np.polynomial.legendre.leggauss(12)
_MAX_GRADED = 40  # sub-pieces of one graded piece, each twice the last
NO_WEIGHTS = np.zeros(0)


@_jit
def weighted_force(
    d: float, k1: float, k2: float, R: float, s: float, weights: np.ndarray
) -> float:
    """The contact force with the pressure weighted by the abrasive speed over the pad, N.

    The speed at radius r relative to the pad centre's is ``1 + sum_n weights[n-1] u^n`` with
    ``u = (r / R)^2`` (:meth:`~teleosand.removal.SpeedModel.radial_weights`). The first term is
    the force's closed form; each power of ``u`` has a closed radial integral at every polar
    angle, integrated over the angle by Gauss-Legendre quadrature on the pieces between the
    angles where the rim enters or leaves the contact (as :mod:`.polar` does for any weight).
    Along a piece where the contact ends inside the rim, its edge ``u = d / (c R^2)`` grows
    without bound towards a zero of ``c``; such a piece is cut into sub-pieces that double in
    length away from the end nearer the zero, each as long as its distance from it, where
    Gauss-Legendre converges fast again. With no weights this is :func:`force_and_area`'s.
    """
    f = force_and_area(d, k1, k2, R, s)[0]
    if weights.size == 0 or f <= 0.0:
        return f
    R2 = R * R
    rho = 2.0 * d / R2
    bounds = np.empty(4)
    bounds[0] = 0.0
    m = 1
    if k1 > k2 and k2 < rho < k1:  # the rim enters the contact
        bounds[m] = math.atan2(math.sqrt(rho - k2), math.sqrt(k1 - rho))
        m += 1
    if k1 > 0.0 > k2:  # the surface's height changes sign (a saddle's asymptote)
        bounds[m] = math.atan(math.sqrt(-k2 / k1))
        m += 1
    if m == 3 and bounds[2] < bounds[1]:
        bounds[1], bounds[2] = bounds[2], bounds[1]
    bounds[m] = _HALF_PI
    p, q = _radial_polynomials(weights)
    total = 0.0
    for piece in range(m):
        a = bounds[piece]
        b = bounds[piece + 1]
        if b <= a:
            continue
        mid = 0.5 * (a + b)
        c_mid = 0.5 * (k2 * math.cos(mid) ** 2 + k1 * math.sin(mid) ** 2)
        u_edge = d / (c_mid * R2) if c_mid != 0.0 else math.inf
        if not 0.0 < u_edge < 1.0:  # the contact runs to the rim (or the centre): smooth
            total += _angular_piece(a, b, d, k1, k2, R2, p, q)
            continue
        # grade from the end nearer the zero of c (in the complex plane of the angle)
        dist_a = _zero_distance(a, k1, k2)
        dist_b = _zero_distance(b, k1, k2)
        start, direction = (a, 1.0) if dist_a <= dist_b else (b, -1.0)
        step = max(min(dist_a, dist_b), 1e-9 * (b - a))
        length = b - a
        done = 0.0
        for _ in range(_MAX_GRADED):  # 2^40 first steps are past any piece's end
            step = min(step, length - done)
            lo = start + direction * done
            hi = start + direction * (done + step)
            total += _angular_piece(min(lo, hi), max(lo, hi), d, k1, k2, R2, p, q)
            done += step
            if done >= length:
                break
            step *= 2.0
    return f + 4.0 * s * 0.5 * R2 * total


@_jit
def _zero_distance(theta: float, k1: float, k2: float) -> float:
    """Distance from the angle ``theta`` in [0, pi/2] to the nearest zero of
    ``c = (k2 cos^2 + k1 sin^2) / 2`` in the complex plane of the angle: where
    ``tan^2 = -k2 / k1``, real on saddles, imaginary on convex and concave parts."""
    if k1 == 0.0:
        return _HALF_PI - theta
    t2 = -k2 / k1
    if t2 >= 0.0:  # a real zero
        return abs(theta - math.atan(math.sqrt(t2)))
    y = math.sqrt(-t2)  # tan = +-i y
    if y < 1.0:  # near 0: at i atanh(y)
        return math.hypot(theta, math.atanh(y))
    if y > 1.0:  # near pi/2: at pi/2 + i atanh(1/y)
        return math.hypot(_HALF_PI - theta, math.atanh(1.0 / y))
    return math.inf  # k1 == k2: c has no zero


@_jit
def _angular_piece(
    a: float, b: float, d: float, k1: float, k2: float, R2: float, p: np.ndarray, q: np.ndarray
) -> float:
    """Gauss-Legendre integral over the angle in [a, b] of the weighted terms' radial
    integral ``sum_n w_n * integral of (d - c R^2 u) u^n du`` over the contact, which is
    ``d P(u) - c R^2 Q(u)`` between the contact's ends, with ``P = sum w_n u^(n+1) / (n+1)``
    and ``Q = sum w_n u^(n+2) / (n+2)`` (coefficients ``p``, ``q`` from the top power down,
    see :func:`_radial_polynomials`)."""
    half = 0.5 * (b - a)
    part = 0.0
    for j in range(_ANGLE_NODES.size):
        sn = math.sin(a + half * (_ANGLE_NODES[j] + 1.0))
        c = 0.5 * (k2 + (k1 - k2) * sn * sn)
        # the contact along this angle: u from u_in to u_out (u = (r / R)^2)
        u_in = 0.0
        u_out = 1.0
        if c > 0.0:
            u_out = min(1.0, d / (c * R2)) if d > 0.0 else 0.0
        elif c < 0.0:
            if d < 0.0:
                u_in = min(1.0, d / (c * R2))
        elif d < 0.0:
            u_out = 0.0
        if u_out <= u_in:
            continue
        radial = d * _horner(p, u_out) * u_out - c * R2 * _horner(q, u_out) * u_out * u_out
        if u_in > 0.0:
            radial -= d * _horner(p, u_in) * u_in - c * R2 * _horner(q, u_in) * u_in * u_in
        part += _ANGLE_WEIGHTS[j] * radial
    return half * part


@_jit
def _horner(coefficients: np.ndarray, u: float) -> float:
    """``sum_n coefficients[-n] u^n`` over n from 1 (highest power first)."""
    total = 0.0
    for value in coefficients:
        total = (total + value) * u
    return total


@_jit
def _radial_polynomials(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients of P / u and Q / u^2 for :func:`_angular_piece`, highest power first."""
    m = weights.size
    p = np.empty(m)
    q = np.empty(m)
    for n in range(1, m + 1):
        p[m - n] = weights[n - 1] / (n + 1)
        q[m - n] = weights[n - 1] / (n + 2)
    return p, q


@_jit
def depth_ratio(
    d: float,
    k1: float,
    k2: float,
    R: float,
    s: float,
    heading: float,
    mode: int,
    weights: np.ndarray,
) -> float:
    """Force per unit removal width at offset ``d``, N/m (zero where there is no contact),
    the force weighted by the abrasive speed over the pad (:func:`weighted_force`)."""
    w = width(d, k1, k2, R, heading, mode)
    if w <= 0.0:
        return 0.0
    return weighted_force(d, k1, k2, R, s, weights) / w


def root_finder(fn: Any) -> Callable[..., float]:
    """The compiled bracketed root finder of ``fn(d, *params) - g`` (Brent's method).

    ``fn`` is a compiled function of the offset and its parameters; the finder returned is
    ``root(params, g, lo, hi, f_lo, f_hi)``, with ``f_lo`` and ``f_hi`` the values of
    ``fn - g`` at the ends (of opposite signs), and returns the root to ~1e-13 relative. One
    finder serves the round law and the other tools' law: ``fn`` is bound when the finder is
    compiled, so the call into it is direct (a function passed as an argument would be a
    Python object at run time, and nothing that calls it could be cached).
    """

    @_jit
    def root(
        params: Any, g: float, lo: float, hi: float, f_lo: float, f_hi: float
    ) -> float:  # fmt: skip
        a, b = lo, hi
        fa, fb = f_lo, f_hi
        c, fc = a, fa
        e = b - a
        dd = e
        for _ in range(200):
            if (fb > 0.0) == (fc > 0.0):
                c, fc = a, fa
                e = b - a
                dd = e
            if abs(fc) < abs(fb):
                a, fa = b, fb
                b, fb = c, fc
                c, fc = a, fa
            tol = 2e-14 * abs(b) + 1e-300
            m = 0.5 * (c - b)
            if abs(m) <= tol or fb == 0.0:
                return b
            if abs(e) >= tol and abs(fa) > abs(fb):
                r = fb / fa
                if a == c:  # secant
                    p = 2.0 * m * r
                    q = 1.0 - r
                else:  # inverse quadratic interpolation
                    q0 = fa / fc
                    r0 = fb / fc
                    p = r * (2.0 * m * q0 * (q0 - r0) - (b - a) * (r0 - 1.0))
                    q = (q0 - 1.0) * (r0 - 1.0) * (r - 1.0)
                if p > 0.0:
                    q = -q
                else:
                    p = -p
                if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                    e = dd
                    dd = p / q
                else:
                    dd = m
                    e = m
            else:
                dd = m
                e = m
            a, fa = b, fb
            if abs(dd) > tol:
                b += dd
            else:
                b += tol if m > 0.0 else -tol
            fb = fn(b, *params) - g
        return b

    return root


@_jit
def _plain_ratio(
    d: float, k1: float, k2: float, R: float, s: float, heading: float, mode: int
) -> float:
    """:func:`depth_ratio` for a speed constant over the pad (the empty weights a constant
    here rather than a member of the finder's parameters)."""
    return depth_ratio(d, k1, k2, R, s, heading, mode, NO_WEIGHTS)


_ratio_root = root_finder(depth_ratio)
_plain_root = root_finder(_plain_ratio)


@_jit
def offset_for_ratio(
    g: float,
    k1: float,
    k2: float,
    R: float,
    s: float,
    heading: float,
    mode: int,
    weights: np.ndarray,
) -> float:
    """Offset ``d`` at which force per removal width equals ``g`` (N/m).

    Closed forms in the flat, fully constrained and unconstrained cases (eqs. 3.46-3.48); a
    bracketed root in the partially constrained range, whose ends those two cases bound.
    On non-convex surfaces (``k2 < 0``) the ratio need not be monotonic in the offset: this
    returns *a* root; :func:`first_offset_for_ratio` returns the first.
    """
    return _offset_for_ratio_from(g, min_offset(k2, R), k1, k2, R, s, heading, mode, weights)


@_jit
def _offset_for_ratio_from(
    g: float,
    lo: float,
    k1: float,
    k2: float,
    R: float,
    s: float,
    heading: float,
    mode: int,
    weights: np.ndarray,
) -> float:
    """:func:`offset_for_ratio` searching only offsets ``>= lo`` (``lo`` >= the onset), where
    the ratio rises with the offset.

    With a speed that varies over the pad the weighted force lies between the force and
    ``gain`` times it, ``gain`` the speed at the rim over the centre's, so the root lies
    between the plain roots for ``g / gain`` and ``g``: a narrow bracket, closed forms at
    both ends in most cases. With the whole pad in contact each power ``u^n`` of the speed
    adds a term linear in the offset, ``pi R^2 (d / (n + 1) - R^2 (k1 + k2) / (4 (n + 2)))``
    times its weight, and the root has a closed form again.
    """
    if weights.size == 0 or g <= 0.0:
        return _plain_offset_from(g, lo, k1, k2, R, s, heading, mode)
    R2 = R * R
    slope = 1.0
    shift = 0.5
    gain = 1.0
    for n in range(1, weights.size + 1):
        slope += weights[n - 1] / (n + 1)
        shift += weights[n - 1] / (n + 2)
        gain += weights[n - 1]
    d_fullpad = ((2.0 * R * g) / (s * math.pi * R2) + R2 * (k1 + k2) * shift / 4.0) / slope
    if d_fullpad >= full_offset(k1, R):
        return d_fullpad
    below = _plain_offset_from(g / gain, lo, k1, k2, R, s, heading, mode)
    above = _plain_offset_from(g, lo, k1, k2, R, s, heading, mode)
    f_lo = depth_ratio(below, k1, k2, R, s, heading, mode, weights) - g
    if f_lo >= 0.0:
        return below
    f_hi = depth_ratio(above, k1, k2, R, s, heading, mode, weights) - g
    if f_hi <= 0.0:
        return above
    return _ratio_root((k1, k2, R, s, heading, mode, weights), g, below, above, f_lo, f_hi)


@_jit
def _plain_offset_from(
    g: float, lo: float, k1: float, k2: float, R: float, s: float, heading: float, mode: int
) -> float:
    """:func:`_offset_for_ratio_from` for a speed constant over the pad."""
    R2 = R * R
    if g <= 0.0:
        return min_offset(k2, R)
    d_fullpad = (2.0 * R * g) / (s * math.pi * R2) + R2 * (k1 + k2) / 8.0  # eqs. 3.46, 3.48
    d_full = full_offset(k1, R)
    if d_fullpad >= d_full:
        return d_fullpad
    if k2 > 0.0:
        nx = math.sin(heading)
        ny = math.cos(heading)
        ws = 2.0 * math.sqrt(2.0 * (nx * nx / k2 + ny * ny / k1))
        d_unc: float = (g * ws * math.sqrt(k1 * k2) / (s * math.pi)) ** (2.0 / 3.0)  # eq. 3.47
        lo = k2 * R2 / 2.0
        if d_unc <= lo:
            return d_unc
    # The force is at least the full-pad formula's (which counts the part of the pad out of
    # contact as negative pressure) and the width at most 2 R, so the ratio is at least the
    # full pad's: the root is below d_fullpad.
    hi = d_fullpad
    f_lo = depth_ratio(lo, k1, k2, R, s, heading, mode, NO_WEIGHTS) - g
    if f_lo >= 0.0:
        return lo
    f_hi = depth_ratio(hi, k1, k2, R, s, heading, mode, NO_WEIGHTS) - g
    if f_hi <= 0.0:
        return hi
    return _plain_root((k1, k2, R, s, heading, mode), g, lo, hi, f_lo, f_hi)


# Samples per smooth piece of the split-contact range; the pieces end at the width's kinks,
# and each also has a sample this close (relative to its length) to its end, where a hump
# that ends at a kink (the width grows like the root of the distance to it) is caught.
SPLIT_SAMPLES = 4
SPLIT_END_GAP = 1e-9
_GOLDEN = 0.5 * (3.0 - math.sqrt(5.0))


@_jit
def split_end(k1: float, k2: float, R: float) -> float:
    """Offset above which the contact is one region and the ratio rises with the offset.

    Below it, on a part with ``k2 < 0``, the contact can be two lobes near the rim (saddle:
    until the centre touches, ``d = 0``; concave: until the whole rim touches).
    """
    return min(0.0, k1) * R * R / 2.0 if k2 < 0.0 else min_offset(k2, R)


@_jit
def split_nodes(k1: float, k2: float, R: float, heading: float) -> np.ndarray:
    """Ends of the smooth pieces of the ratio on the split range, sorted: the onset, the
    offsets where the width changes formula (the rim point across travel touches; the lobes'
    projections meet, when the rim point along travel touches; the lobe's tangent point
    reaches the rim), and :func:`split_end`."""
    R2 = R * R
    lo = min_offset(k2, R)
    hi = split_end(k1, k2, R)
    nx = abs(math.sin(heading))
    ny = abs(math.cos(heading))
    out = np.empty(5)
    out[0] = lo
    n = 1
    # kinks closer than this to an end (relative) would only make pieces too short to sample
    gap = SPLIT_END_GAP * (hi - lo)
    lo_in = lo + gap
    hi_in = hi - gap
    q_rim = 0.5 * R2 * (k2 * nx * nx + k1 * ny * ny)
    if lo_in < q_rim < hi_in:
        out[n] = q_rim
        n += 1
    q_merge = 0.5 * R2 * (k2 * ny * ny + k1 * nx * nx)
    if lo_in < q_merge < hi_in:
        out[n] = q_merge
        n += 1
    if k1 != 0.0:
        D = nx * nx / k2 + ny * ny / k1
        S = nx * nx / (k2 * k2) + ny * ny / (k1 * k1)
        if D < 0.0 and S > 0.0:
            d_c = 0.5 * R2 * D / S
            if lo_in < d_c < hi_in:
                out[n] = d_c
                n += 1
    out[n] = hi
    n += 1
    for i in range(2, n - 1):  # insertion sort of the kinks between the ends
        v = out[i]
        j = i - 1
        while out[j] > v:
            out[j + 1] = out[j]
            j -= 1
        out[j + 1] = v
    return out[:n]


@_jit
def split_samples(k1: float, k2: float, R: float, heading: float) -> np.ndarray:
    """Offsets at which the split range is sampled, increasing from the onset of contact."""
    nodes = split_nodes(k1, k2, R, heading)
    x = np.empty((nodes.size - 1) * (SPLIT_SAMPLES + 1) + 1)
    _fill_samples(nodes, x)
    return x


@_jit
def _fill_samples(nodes: np.ndarray, x: np.ndarray) -> None:
    m = SPLIT_SAMPLES
    per = m + 1
    x[0] = nodes[0]
    for p in range(nodes.size - 1):
        a = nodes[p]
        b = nodes[p + 1]
        i = p * per
        for j in range(1, m):
            x[i + j] = a + (b - a) * j / m
        x[i + m] = b - SPLIT_END_GAP * (b - a)
        x[i + m + 1] = b


@_jit
def _refine_extremum(
    a: float,
    b: float,
    x: float,
    fx: float,
    sign: float,
    g: float,
    k1: float,
    k2: float,
    R: float,
    s: float,
    heading: float,
    mode: int,
    weights: np.ndarray,
) -> tuple[float, float]:
    """(offset, ratio - g) at the maximum (``sign = 1``) or minimum (``-1``) of the ratio on
    [a, b] around the sample ``(x, fx)``, by Brent's parabolic search; it stops early at a
    point on the far side of ``g`` (that is all a bracket needs)."""
    tol = 1e-10 * (b - a)
    v = w = x
    fv = fw = fx = -sign * fx  # minimise
    d = 0.0
    e = 0.0
    for _ in range(100):
        m = 0.5 * (a + b)
        if abs(x - m) <= 2.0 * tol - 0.5 * (b - a):
            break
        p = 0.0
        q = 0.0
        r = 0.0
        if abs(e) > tol:
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            else:
                q = -q
            r = e
            e = d
        if abs(p) < abs(0.5 * q * r) and p > q * (a - x) and p < q * (b - x):
            d = p / q  # parabolic step
            u = x + d
            if u - a < 2.0 * tol or b - u < 2.0 * tol:
                d = tol if x < m else -tol
        else:
            e = (b - x) if x < m else (a - x)  # golden step
            d = _GOLDEN * e
        u = x + d if abs(d) >= tol else (x + tol if d > 0.0 else x - tol)
        fu = -sign * (depth_ratio(u, k1, k2, R, s, heading, mode, weights) - g)
        if (sign > 0.0 and fu <= 0.0) or (sign < 0.0 and fu > 0.0):
            return u, -sign * fu  # past the target: the crossing is bracketed
        if fu <= fx:
            if u < x:
                b = x
            else:
                a = x
            v, fv = w, fw
            w, fw = x, fx
            x, fx = u, fu
        else:
            if u < x:
                a = u
            else:
                b = u
            if fu <= fw or w == x:
                v, fv = w, fw
                w, fw = u, fu
            elif fu <= fv or v == x or v == w:  # noqa: SIM109 (plain compares for numba)
                v, fv = u, fu
    return x, -sign * fx


@_jit
def _may_cross(g: float, f_a: float, w_a: float, f_b: float, w_b: float) -> bool:
    """Whether the ratio can equal ``g`` between two offsets with forces ``f_a <= f_b`` and
    widths ``w_a <= w_b``: force and width both grow with the offset, so the ratio lies
    between ``f_a / w_b`` and ``f_b / w_a`` (unbounded above where ``w_a`` is 0)."""
    return not (f_a > g * w_b or (w_a > 0.0 and f_b < g * w_a))


@_jit
def _sample(
    buf: np.ndarray,
    n: int,
    d: float,
    g: float,
    k1: float,
    k2: float,
    R: float,
    s: float,
    heading: float,
    mode: int,
    weights: np.ndarray,
) -> int:
    """Append offset ``d``, its ratio less ``g``, force and width to the scan's rows."""
    w = width(d, k1, k2, R, heading, mode)
    f = weighted_force(d, k1, k2, R, s, weights)
    buf[0, n] = d
    buf[1, n] = (f / w if w > 0.0 else 0.0) - g
    buf[2, n] = f
    buf[3, n] = w
    return n + 1


@_jit
def _swap_last(buf: np.ndarray, n: int) -> None:
    """Swap the last two columns of the scan's rows (a sample taken out of order)."""
    for row in range(4):
        buf[row, n - 1], buf[row, n - 2] = buf[row, n - 2], buf[row, n - 1]


@_jit
def first_offset_for_ratio(
    g: float,
    k1: float,
    k2: float,
    R: float,
    s: float,
    heading: float,
    mode: int,
    weights: np.ndarray,
) -> tuple[float, int]:
    """(smallest offset at which force per width equals ``g``, number of such offsets).

    Where the contact can split (``k2 < 0``, offsets below :func:`split_end`) the ratio can
    fall while the offset rises. That range is scanned upward from the onset of contact,
    :data:`SPLIT_SAMPLES` samples on every smooth piece between the width's kinks; each
    sampled local extremum is refined by golden section, so the ratio is monotonic between
    consecutive nodes and every crossing of ``g`` is bracketed. Brent's root in the first
    bracket is the answer; above the range the ratio rises and has at most one more root.
    On convex parts and cylinders this is :func:`offset_for_ratio` with one root.
    """
    if g <= 0.0 or k2 >= 0.0:
        return offset_for_ratio(g, k1, k2, R, s, heading, mode, weights), 1
    nodes = split_nodes(k1, k2, R, heading)
    pieces = nodes.size - 1
    buf = np.empty((4, pieces * (SPLIT_SAMPLES + 1) + 1))
    x = buf[0]  # offset
    r = buf[1]  # ratio - g
    f = buf[2]  # force and width, which bound the ratio
    w = buf[3]
    x[0] = nodes[0]
    f[0] = 0.0
    w[0] = 0.0
    r[0] = -g  # no contact at the onset: ratio 0
    n = 1
    f_a = 0.0
    w_a = 0.0
    for p in range(pieces):
        a = nodes[p]
        b = nodes[p + 1]
        w_b = width(b, k1, k2, R, heading, mode)
        f_b = weighted_force(b, k1, k2, R, s, weights)
        # Samples at the quarters and just before the end, each only where the half or
        # quarter it would split may hold a crossing.
        if _may_cross(g, f_a, w_a, f_b, w_b):
            n = _sample(buf, n, a + 0.5 * (b - a), g, k1, k2, R, s, heading, mode, weights)
            f_m = f[n - 1]
            w_m = w[n - 1]
            if _may_cross(g, f_a, w_a, f_m, w_m):
                n = _sample(buf, n, a + 0.25 * (b - a), g, k1, k2, R, s, heading, mode, weights)
                _swap_last(buf, n)
            if _may_cross(g, f_m, w_m, f_b, w_b):
                n = _sample(buf, n, a + 0.75 * (b - a), g, k1, k2, R, s, heading, mode, weights)
                if _may_cross(g, f[n - 1], w[n - 1], f_b, w_b):
                    n = _sample(
                        buf, n, b - SPLIT_END_GAP * (b - a), g, k1, k2, R, s, heading, mode, weights
                    )
        x[n] = b
        f[n] = f_b
        w[n] = w_b
        r[n] = (f_b / w_b if w_b > 0.0 else 0.0) - g
        n += 1
        f_a = f_b
        w_a = w_b
    # Refine the sampled extrema that stay on the near side of g (a maximum below it, a
    # minimum above it) so that no crossing hides between samples; each piece between
    # consecutive nodes then holds at most one crossing.
    # In place: the refined node replaces its sample, the sample is kept for the next one.
    x_prev = x[0]
    r_prev = r[0]
    for i in range(1, n - 1):
        x_i = x[i]
        r_i = r[i]
        rise_in = r_i - r_prev
        rise_out = r[i + 1] - r_i
        if rise_in * rise_out < 0.0:
            sign = 1.0 if rise_in > 0.0 else -1.0
            # Force and width both grow with the offset, so on [x[i-1], x[i+1]] the ratio
            # lies between f[i-1] / w[i+1] and f[i+1] / w[i-1]: no search where g is outside.
            if sign > 0.0:
                near = r_i < 0.0 and f[i + 1] >= g * w[i - 1]
            else:
                near = r_i >= 0.0 and f[i - 1] < g * w[i + 1]
            if near:
                x[i], r[i] = _refine_extremum(
                    x_prev, x[i + 1], x_i, r_i, sign, g, k1, k2, R, s, heading, mode, weights
                )
                x[i] = max(x[i], x[i - 1])
        x_prev = x_i
        r_prev = r_i
    count = 0
    first = np.nan
    for i in range(1, n):
        if (r[i - 1] < 0.0) != (r[i] < 0.0):
            count += 1
            if count == 1:
                if r[i] == 0.0:
                    first = x[i]
                else:
                    first = _ratio_root(
                        (k1, k2, R, s, heading, mode, weights), g, x[i - 1], x[i], r[i - 1], r[i]
                    )
    if r[n - 1] < 0.0:  # one more root above the split range, where the ratio rises
        count += 1
        if count == 1:
            first = _offset_for_ratio_from(g, x[n - 1], k1, k2, R, s, heading, mode, weights)
    return first, count


@_jit
def law_from_force(
    f: float,
    k1: float,
    k2: float,
    R: float,
    s: float,
    heading: float,
    mode: int,
    weights: np.ndarray,
) -> tuple[float, float, float, int, int]:
    """(force per width N/m, width m, max compression m, case, number of forces that give
    this force per width) for contact force ``f``. Here and below, "force per width" is
    the force weighted by the abrasive speed over the pad (:func:`weighted_force`) over the
    width; with no ``weights`` it is the plain force."""
    d = offset_for_force(f, k1, k2, R, s)
    w = width(d, k1, k2, R, heading, mode)
    # the given force itself where the speed is constant over the pad: at the onset of
    # contact the force recomputed at the offset can round to zero
    weighted = weighted_force(d, k1, k2, R, s, weights) if weights.size else f
    ratio = weighted / w if w > 0.0 else 0.0
    count = (
        first_offset_for_ratio(ratio, k1, k2, R, s, heading, mode, weights)[1] if k2 < 0.0 else 1
    )
    return ratio, w, max_compression(d, k2, R), classify(d, k1, k2, R), count


@_jit
def law_from_ratio(
    g: float,
    k1: float,
    k2: float,
    R: float,
    s: float,
    heading: float,
    mode: int,
    weights: np.ndarray,
) -> tuple[float, float, float, int, int]:
    """(force N, width m, max compression m, case, number of forces) for force per width
    ``g`` (N/m); the force is the smallest of those that give ``g``."""
    d, count = first_offset_for_ratio(g, k1, k2, R, s, heading, mode, weights)
    f, _ = force_and_area(d, k1, k2, R, s)
    if g <= 0.0:
        f = 0.0
    w = width(d, k1, k2, R, heading, mode)
    return f, w, max_compression(d, k2, R), classify(d, k1, k2, R), count


@_jit
def _in_fast_domain(
    value: float, speed: float, k1: float, k2: float, heading: float, mode: int
) -> bool:
    """Whether a point may take the bound law's fast path: every number finite, the value and
    the speed >= 0, ``k1 >= k2``, and a convex part for the thesis's width. NaN fails every
    comparison, so it is out; the general path then says what was wrong."""
    inf = math.inf
    return (
        0.0 <= value < inf
        and 0.0 <= speed < inf
        and -inf < k2 <= k1 < inf
        and -inf < heading < inf
        and (mode == WIDTH_EXACT or k2 >= 0.0)
    )


@_jit
def _snap(k: float, floor: float) -> float:
    return 0.0 if -floor < k < floor else k


@_jit
def bound_point(
    value: float,
    speed: float,
    k1: float,
    k2: float,
    heading: float,
    kpv: float,
    R: float,
    s: float,
    mode: int,
    floor: float,
    from_force: bool,
) -> tuple[float, float, float, float, int, int]:
    """The bound law's fast path for one depth (m) or, ``from_force``, one force (N), at one
    speed (m/s), with ``kpv`` the Preston coefficient times the abrasive speed: (force,
    depth, width, max compression, case, number of forces), the depth ``inf`` for a
    stationary pad under load; case -1 where the point is outside the fast path's domain.
    Curvatures within ``floor`` of zero count as zero, as in the general path. For a speed
    constant over the pad: an array argument would cost a tenth of the call to unbox."""
    return weighted_bound_point(
        NO_WEIGHTS, value, speed, k1, k2, heading, kpv, R, s, mode, floor, from_force
    )


@_jit
def weighted_bound_point(
    weights: np.ndarray,
    value: float,
    speed: float,
    k1: float,
    k2: float,
    heading: float,
    kpv: float,
    R: float,
    s: float,
    mode: int,
    floor: float,
    from_force: bool,
) -> tuple[float, float, float, float, int, int]:
    """:func:`bound_point` for a speed that varies over the pad (``weights``, first, so that
    the bound law can bind it)."""
    if not _in_fast_domain(value, speed, k1, k2, heading, mode):
        return value, math.nan, math.nan, math.nan, -1, 0
    c1 = _snap(k1, floor)
    c2 = _snap(k2, floor)
    if not from_force:
        f, w, comp, case, count = law_from_ratio(
            value * speed / kpv, c1, c2, R, s, heading, mode, weights
        )
        return f, value, w, comp, case, count
    ratio, w, comp, case, count = law_from_force(value, c1, c2, R, s, heading, mode, weights)
    removal = kpv * ratio
    if removal <= 0.0:
        depth = 0.0
    elif speed == 0.0:
        depth = math.inf
    else:
        depth = removal / speed
    return value, depth, w, comp, case, count


def entry_point(kernel: Any, *arg_types: Any) -> Any:
    """``kernel`` compiled for ``arg_types`` (numba types), as the function numba calls after
    its type dispatch: a per-call path for arguments whose types are known, about 0.15 us
    faster than calling ``kernel``. Arguments numba cannot convert raise TypeError."""
    return kernel.compile(tuple(arg_types))


@_jit
def _law_point(
    value: float,
    k1: float,
    k2: float,
    heading: float,
    R: float,
    s: float,
    mode: int,
    weights: np.ndarray,
    from_force: bool,
) -> tuple[float, float, float, int, int]:
    """One point of :func:`law_many`: :func:`law_from_force` or :func:`law_from_ratio`."""
    if from_force:
        return law_from_force(value, k1, k2, R, s, heading, mode, weights)
    return law_from_ratio(value, k1, k2, R, s, heading, mode, weights)


@numba.njit(cache=True, nogil=True)
def checked_curvatures(
    value: np.ndarray,
    speed: np.ndarray,
    k1: np.ndarray,
    k2: np.ndarray,
    heading: np.ndarray,
    floor: float,
) -> tuple[bool, np.ndarray, np.ndarray]:
    """One pass over a batch's 1-D inputs: (whether every point is in range, as
    :func:`_in_fast_domain` with the exact width; the curvatures snapped to zero within
    ``floor``). Where a point is out of range the law's checks then say which and why."""
    n = value.size
    c1 = np.empty(n)
    c2 = np.empty(n)
    for i in range(n):
        if not _in_fast_domain(value[i], speed[i], k1[i], k2[i], heading[i], WIDTH_EXACT):
            return False, c1, c2
        c1[i] = _snap(k1[i], floor)
        c2[i] = _snap(k2[i], floor)
    return True, c1, c2


@numba.njit(cache=True, nogil=True)
def law_many(
    value: np.ndarray,
    k1: np.ndarray,
    k2: np.ndarray,
    heading: np.ndarray,
    R: float,
    s: float,
    mode: int,
    weights: np.ndarray,
    from_force: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`law_from_force` (``from_force``) or :func:`law_from_ratio` over 1-D arrays."""
    n = value.size
    first = np.empty(n)
    w = np.empty(n)
    comp = np.empty(n)
    case = np.empty(n, dtype=np.int8)
    count = np.empty(n, dtype=np.int32)
    for i in range(n):
        first[i], w[i], comp[i], case[i], count[i] = _law_point(
            value[i], k1[i], k2[i], heading[i], R, s, mode, weights, from_force
        )
    return first, w, comp, case, count


@numba.njit(cache=True, nogil=True, parallel=True)
def law_many_parallel(
    value: np.ndarray,
    k1: np.ndarray,
    k2: np.ndarray,
    heading: np.ndarray,
    R: float,
    s: float,
    mode: int,
    weights: np.ndarray,
    from_force: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`law_many` with the points shared among numba's threads; every point is solved
    alone by the same scalar kernels, so the results are those of :func:`law_many`, bit for
    bit, whatever the number of threads."""
    n = value.size
    first = np.empty(n)
    w = np.empty(n)
    comp = np.empty(n)
    case = np.empty(n, dtype=np.int8)
    count = np.empty(n, dtype=np.int32)
    # The cost per point varies tenfold between cases, and a batch sorted by case would load
    # one thread if each took a contiguous share. So the array is cut into contiguous chunks
    # (whole cache lines, one pass over memory) and the threads' consecutive shares of the
    # chunk numbers are spread over the array by reversing the number's bits.
    chunks = 1 << _CHUNK_BITS
    for j in numba.prange(chunks):
        c = _bit_reversed(j, _CHUNK_BITS)
        for i in range(c * n // chunks, (c + 1) * n // chunks):
            a, b, f, e, g = _law_point(
                value[i], k1[i], k2[i], heading[i], R, s, mode, weights, from_force
            )
            first[i], w[i], comp[i], case[i], count[i] = a, b, f, e, g
    return first, w, comp, case, count


@_jit
def _bit_reversed(j: int, bits: int) -> int:
    """``j`` with its lowest ``bits`` bits in reverse order."""
    out = 0
    for _ in range(bits):
        out = (out << 1) | (j & 1)
        j >>= 1
    return out
