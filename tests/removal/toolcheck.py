"""An independent numerical computation of one pass of any tool, from first principles.

Pressure on a grid over the pad (the part's height from the principal curvatures, the
penetration clipped at zero, times the stiffness, the pad's shape as the grid's domain), the
abrasive speed evaluated point by point from the kind's kinematics (an orbit's time average
by sampling its phase), the removal integrated along the travel and averaged over the width,
the width found by testing lines parallel to the travel for contact (minimising the height
along each line numerically) and bisecting the ends. Nothing here calls the law's kernels.

The force and the speed-weighted force integrate the penetration exactly along lines of
constant u (the height along a line is a quadratic in v, read off three of its values; the
rotary speed's r = hypot(u, v) times it has a closed primitive; a rotating orbital pad's speed
by Gauss-Legendre on each clipped piece), and the lines by the midpoint rule, twice, with
Richardson's extrapolation: to about 1e-7 with 1000 lines, where a 2-D grid of 240 cells a side
misses by up to 2e-4 on strongly concave parts (its kinks run along the whole contact edge).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from teleosand.removal.tool import (
    BeltMotion,
    OrbitalMotion,
    RectangularPad,
    RotaryMotion,
    RoundPad,
    Tool,
)


@dataclass(frozen=True)
class Pass:
    force: float  # N
    removal: float  # integral of p v over the pad, N m/s
    width: float  # m
    onset: float  # m, lowest point of the part under the pad

    def depth(self, kp: float, v_l: float) -> float:
        return kp * self.removal / (v_l * self.width)


def _frame(tool: Tool, heading: float) -> float:
    """Angle of the pad frame's first axis from the k2 direction."""
    shape = tool.shape
    return heading + (shape.angle if isinstance(shape, RectangularPad) else 0.0)


def _height(u: np.ndarray, v: np.ndarray, k1: float, k2: float, beta: float) -> np.ndarray:
    """Height of the part at pad-frame points, the pad frame turned by beta from (k2, k1)."""
    x = u * math.cos(beta) - v * math.sin(beta)
    y = u * math.sin(beta) + v * math.cos(beta)
    return 0.5 * (k2 * x * x + k1 * y * y)


def _speed(tool: Tool, u: np.ndarray, v: np.ndarray, v_l: float, travel: np.ndarray) -> np.ndarray:
    """Abrasive speed over the part at pad-frame points, from the kinematics."""
    kind = tool.kind
    if isinstance(kind, RotaryMotion):
        return kind.spindle_speed * np.hypot(u, v)
    if isinstance(kind, BeltMotion):
        along = np.array([1.0, 0.0]) * kind.belt_speed + v_l * travel
        return np.full(u.shape, float(np.hypot(*along)))
    assert isinstance(kind, OrbitalMotion)
    phases = np.linspace(0.0, 2.0 * math.pi, 512, endpoint=False)
    orbit = kind.eccentricity * kind.orbital_speed
    if kind.pad_speed > 0.0:
        # the pad turns at omega_p about its centre while the centre orbits: relative phase
        radii, back = np.unique(np.round(np.hypot(u, v), 15), return_inverse=True)
        vx = orbit * np.cos(phases) + kind.pad_speed * radii[:, None]
        vy = orbit * np.sin(phases)
        return np.mean(np.hypot(vx, vy), axis=-1)[back].reshape(u.shape)
    t = v_l * travel if kind.travel else np.zeros(2)
    vx = -orbit * np.sin(phases) + t[0]
    vy = orbit * np.cos(phases) + t[1]
    return np.full(u.shape, float(np.mean(np.hypot(vx, vy))))


def _grid(tool: Tool, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Midpoint nodes over the pad (polar for a disk, Cartesian for a rectangle), weights."""
    shape = tool.shape
    if isinstance(shape, RectangularPad):
        a, b = 0.5 * shape.length, 0.5 * shape.width
        uu = (np.arange(n) + 0.5) / n * 2 * a - a
        vv = (np.arange(n) + 0.5) / n * 2 * b - b
        U, V = np.meshgrid(uu, vv, indexing="ij")
        return U, V, np.full(U.shape, (2 * a / n) * (2 * b / n))
    R = shape.radius
    r = (np.arange(n) + 0.5) / n * R
    th = (np.arange(4 * n) + 0.5) / (4 * n) * 2 * math.pi
    rr, tt = np.meshgrid(r, th, indexing="ij")
    return rr * np.cos(tt), rr * np.sin(tt), rr * (R / n) * (2 * math.pi / (4 * n))


def _line_ends(tool: Tool, xi: float, nrm: np.ndarray, tng: np.ndarray) -> tuple[float, float]:
    """Parameter range of the line xi * nrm + eta * tng inside the pad."""
    shape = tool.shape
    p0 = xi * nrm
    if isinstance(shape, RectangularPad):
        lo, hi = -math.inf, math.inf
        for i, lim in ((0, 0.5 * shape.length), (1, 0.5 * shape.width)):
            if abs(tng[i]) < 1e-300:
                if abs(p0[i]) > lim:
                    return 1.0, 0.0
                continue
            s1, s2 = (-lim - p0[i]) / tng[i], (lim - p0[i]) / tng[i]
            lo, hi = max(lo, min(s1, s2)), min(hi, max(s1, s2))
        if 0.0 < lo - hi <= 1e-12 * (abs(lo) + abs(hi)):  # through a corner, but for rounding
            hi = lo
        return lo, hi
    R = shape.radius
    if abs(xi) >= R:
        return 1.0, 0.0
    half = math.sqrt(R * R - xi * xi)
    return -half, half


def _lowest_many(tool, xis, nrm, tng, k1, k2, beta) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Lowest height of the part along each line xi * nrm + eta * tng inside the pad (inf
    where the line misses the pad): 101 samples, the sampled minimum's bracket then narrowed
    by golden section (the height along a line is unimodal: a quadratic)."""
    ends = np.array([_line_ends(tool, float(x), nrm, tng) for x in xis])
    lo, hi = ends[:, 0], ends[:, 1]
    miss = lo > hi
    lo, hi = np.where(miss, 0.0, lo), np.where(miss, 0.0, hi)

    def z(eta: np.ndarray) -> np.ndarray:
        return _height(xis * nrm[0] + eta * tng[0], xis * nrm[1] + eta * tng[1], k1, k2, beta)

    grid = np.linspace(0.0, 1.0, 101)
    eta = lo[:, None] + (hi - lo)[:, None] * grid[None, :]
    zz = _height(xis[:, None] * nrm[0] + eta * tng[0], xis[:, None] * nrm[1] + eta * tng[1],
                 k1, k2, beta)  # fmt: skip
    i = np.argmin(zz, axis=1)
    best = zz[np.arange(xis.size), i]
    a = eta[np.arange(xis.size), np.maximum(i - 1, 0)]
    b = eta[np.arange(xis.size), np.minimum(i + 1, grid.size - 1)]
    gold = 0.5 * (3.0 - math.sqrt(5.0))
    c, e = a + gold * (b - a), b - gold * (b - a)
    zc, ze = z(c), z(e)
    for _ in range(50):
        left = zc < ze
        b = np.where(left, e, b)
        a = np.where(left, a, c)
        c, e = np.where(left, a + gold * (b - a), e), np.where(left, c, b - gold * (b - a))
        zc, ze = np.where(left, z(c), ze), np.where(left, zc, z(e))
    best = np.minimum(best, np.minimum(zc, ze))
    return np.where(miss, np.inf, best)


def _lowest_one(tool, xi, nrm, tng, k1, k2, beta) -> float:  # type: ignore[no-untyped-def]
    """:func:`_lowest_many` for one line, in scalar arithmetic (1.0 where it misses): 17
    samples, then golden section about the lowest."""
    lo, hi = _line_ends(tool, xi, nrm, tng)
    if lo > hi:
        return 1.0
    cb, sb = math.cos(beta), math.sin(beta)

    def z(eta: float) -> float:
        u = xi * nrm[0] + eta * tng[0]
        v = xi * nrm[1] + eta * tng[1]
        x = u * cb - v * sb
        y = u * sb + v * cb
        return 0.5 * (k2 * x * x + k1 * y * y)

    step = (hi - lo) / 16.0
    zs = [z(lo + i * step) for i in range(17)]
    i = min(range(17), key=zs.__getitem__)
    a, b = lo + max(i - 1, 0) * step, lo + min(i + 1, 16) * step
    gold = 0.5 * (3.0 - math.sqrt(5.0))
    c, e = a + gold * (b - a), b - gold * (b - a)
    zc, ze = z(c), z(e)
    for _ in range(70):
        if zc < ze:
            b, e, ze = e, c, zc
            c = a + gold * (b - a)
            zc = z(c)
        else:
            a, c, zc = c, e, ze
            e = b - gold * (b - a)
            ze = z(e)
    return min(zs[i], zc, ze)


def width(tool: Tool, k1: float, k2: float, heading: float, d: float, scan: int = 1000) -> float:
    """Measure of the lateral positions whose line along the travel meets the contact: lines
    scanned across the pad, each end of a run of touching lines solved (Brent) on the lowest
    height along the line, which is continuous in the line's position. A lobe or a gap
    between lobes narrower than the lines' spacing escapes it: hence 1001 lines and the lines
    through a rectangle's corners."""
    beta = _frame(tool, heading)
    alpha = beta - heading
    tng = np.array([math.cos(alpha), -math.sin(alpha)])  # travel in the pad frame
    nrm = np.array([math.sin(alpha), math.cos(alpha)])
    shape = tool.shape
    if isinstance(shape, RectangularPad):
        ext = 0.5 * (shape.length * abs(nrm[0]) + shape.width * abs(nrm[1]))
    else:
        ext = shape.radius
    xs = np.linspace(-ext, ext, scan + 1)
    if isinstance(shape, RectangularPad):
        # the lines through the corners too: a corner's lobe can be narrower than the spacing
        a, b = 0.5 * shape.length, 0.5 * shape.width
        corners = [su * a * nrm[0] + sv * b * nrm[1] for su in (-1, 1) for sv in (-1, 1)]
        xs = np.unique(np.clip(np.concatenate([xs, corners]), -ext, ext))
    gap = _lowest_many(tool, xs, nrm, tng, k1, k2, beta) - d
    inside = gap <= 0.0

    def edge(x0: float, x1: float) -> float:
        def f(x: float) -> float:
            return _lowest_one(tool, x, nrm, tng, k1, k2, beta) - d

        return float(brentq(f, x0, x1, xtol=1e-16, rtol=8.9e-16))

    total = 0.0
    start = None
    for i in range(xs.size):
        if inside[i] and start is None:
            start = xs[i] if i == 0 else edge(xs[i - 1], xs[i])
        if start is not None and (not inside[i] or i == xs.size - 1):
            end = xs[i] if inside[i] else edge(xs[i - 1], xs[i])
            total += end - start
            start = None
    return total


def onset(tool: Tool, k1: float, k2: float, heading: float) -> float:
    """Lowest point of the part under the pad: the height is a quadratic form, so it is
    lowest at the centre (0) or on the pad's boundary, sampled at 20001 points."""
    beta = _frame(tool, heading)
    shape = tool.shape
    if isinstance(shape, RectangularPad):
        a, b = 0.5 * shape.length, 0.5 * shape.width
        edges = np.linspace(-1, 1, 20001)
        cands = [
            _height(a * np.ones_like(edges), b * edges, k1, k2, beta),
            _height(a * edges, b * np.ones_like(edges), k1, k2, beta),
        ]
    else:
        th = np.linspace(0, 2 * math.pi, 20001)
        cands = [_height(shape.radius * np.cos(th), shape.radius * np.sin(th), k1, k2, beta)]
    return float(min(*(c.min() for c in cands), 0.0))


def _speed_of_radius(tool: Tool, v_l: float, travel: np.ndarray) -> tuple[str, float]:
    """How the abrasive speed varies over the pad: ("const", c), ("radius", omega) for
    omega r, or ("table", 0) for a rotating orbital pad (evaluated point by point)."""
    kind = tool.kind
    if isinstance(kind, RotaryMotion):
        return "radius", kind.spindle_speed
    if isinstance(kind, OrbitalMotion) and kind.pad_speed > 0.0:
        return "table", 0.0
    one = _speed(tool, np.zeros(1), np.zeros(1), v_l, travel)
    return "const", float(one[0])


def _rotating_speed(tool: Tool, r: np.ndarray) -> np.ndarray:
    """Mean over the relative phase of |E omega_m e^(i phi) + r omega_p|: trapezoidal in the
    phase (the integrand is periodic and analytic, r omega_p < E omega_m on the pad, so the
    error falls as (r omega_p / E omega_m)^m with m phases: 32 reach rounding here, 0.2^32),
    as a function of r interpolated at 33 Chebyshev points over the pad's radius (it is
    analytic in r, so the interpolant converges geometrically too)."""
    kind = tool.kind
    shape = tool.shape
    assert isinstance(kind, OrbitalMotion)
    assert isinstance(shape, RoundPad)
    phases = np.linspace(0.0, 2.0 * math.pi, 32, endpoint=False)
    orbit = kind.eccentricity * kind.orbital_speed

    def mean_speed(rr: np.ndarray) -> np.ndarray:
        vx = orbit * np.cos(phases) + kind.pad_speed * rr[..., None]
        return np.mean(np.hypot(vx, orbit * np.sin(phases)), axis=-1)

    fit = np.polynomial.chebyshev.Chebyshev.interpolate(mean_speed, 32, domain=[0.0, shape.radius])
    return fit(r)


_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


def _poly_primitive(v: np.ndarray, e0: np.ndarray, c1: np.ndarray, c2: np.ndarray) -> np.ndarray:
    """A primitive in v of the penetration e0 - c1 v - c2 v^2."""
    return e0 * v - c1 * v * v / 2.0 - c2 * v**3 / 3.0


def _radius_primitive(
    v: np.ndarray, u: np.ndarray, e0: np.ndarray, c1: np.ndarray, c2: np.ndarray
) -> np.ndarray:
    """A primitive in v of (e0 - c1 v - c2 v^2) hypot(u, v), u != 0."""
    uu = np.abs(u)
    r = np.hypot(u, v)
    j0 = 0.5 * (v * r + uu * uu * np.arcsinh(v / uu))
    j1 = r**3 / 3.0
    j2 = v * r**3 / 4.0 - uu * uu * j0 / 4.0
    return e0 * j0 - c1 * j1 - c2 * j2


def _line_integrals(
    tool: Tool, u: np.ndarray, half: np.ndarray, k1: float, k2: float, beta: float, d: float,
    how: tuple[str, float],
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Integrals of the penetration max(0, d - z) and of it times the speed along the lines
    of constant u, v in [-half, half]: exact for a polynomial speed (the penetration is a
    quadratic in v, clipped at its roots), Gauss-Legendre on the clipped pieces otherwise."""
    # the height along each line as a quadratic in v, read from three values of it
    z0 = _height(u, 0.0 * u, k1, k2, beta)
    zp = _height(u, half, k1, k2, beta)
    zm = _height(u, -half, k1, k2, beta)
    c1 = (zp - zm) / (2.0 * half)
    c2 = ((zp + zm) / 2.0 - z0) / (half * half)
    e0 = d - z0  # penetration e0 - c1 v - c2 v^2
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = c1 * c1 + 4.0 * c2 * e0
        sq = np.sqrt(np.maximum(disc, 0.0))
        quad = np.abs(c2) > 1e-12 * (np.abs(c1) / half + np.abs(e0) / (half * half) + 1e-300)
        lin = np.where(c1 != 0.0, e0 / c1, np.nan)
        ra = np.where(quad, np.where(disc >= 0.0, (-c1 - sq) / (2.0 * c2), np.nan), lin)
        rb = np.where(quad, np.where(disc >= 0.0, (-c1 + sq) / (2.0 * c2), np.nan), lin)
    ra = np.clip(np.nan_to_num(ra, nan=-np.inf), -half, half)
    rb = np.clip(np.nan_to_num(rb, nan=-np.inf), -half, half)
    cuts = np.sort(np.stack([-half, ra, rb, half]), axis=0)
    force = np.zeros(u.shape)
    removal = np.zeros(u.shape)
    kind, c = how
    for j in range(3):
        v0, v1 = cuts[j], cuts[j + 1]
        mid = 0.5 * (v0 + v1)
        on = (v1 > v0) & (e0 - c1 * mid - c2 * mid * mid > 0.0)
        v0, v1 = np.where(on, v0, 0.0), np.where(on, v1, 0.0)
        f = _poly_primitive(v1, e0, c1, c2) - _poly_primitive(v0, e0, c1, c2)
        force += f
        if kind == "const":
            removal += c * f
        elif kind == "radius":
            removal += c * (
                _radius_primitive(v1, u, e0, c1, c2) - _radius_primitive(v0, u, e0, c1, c2)
            )
        else:
            h = 0.5 * (v1 - v0)
            vv = 0.5 * (v0 + v1)[:, None] + h[:, None] * _GL_X[None, :]
            pen = np.maximum(e0[:, None] - c1[:, None] * vv - c2[:, None] * vv * vv, 0.0)
            spd = _rotating_speed(tool, np.hypot(u[:, None], vv))
            removal += h * np.sum(_GL_W[None, :] * pen * spd, axis=1)
    return force, removal


def integrals(
    tool: Tool, k1: float, k2: float, heading: float, d: float, v_l: float, n: int
) -> tuple[float, float]:
    """(force N, integral of pressure times speed N m/s) at offset d: the lines of constant u
    integrated exactly in v, the midpoint rule over n lines in u (for a disk in the angle t,
    u = R sin t, so that the chord R cos t is smooth)."""
    beta = _frame(tool, heading)
    alpha = beta - heading
    travel = np.array([math.cos(alpha), -math.sin(alpha)])
    how = _speed_of_radius(tool, v_l, travel)
    shape = tool.shape
    mid = (np.arange(n) + 0.5) / n
    if isinstance(shape, RectangularPad):
        a, b = 0.5 * shape.length, 0.5 * shape.width
        u = (2.0 * mid - 1.0) * a
        half = np.full(n, b)
        jac = np.full(n, 2.0 * a / n)
    else:
        R = shape.radius
        t = (mid - 0.5) * math.pi
        u = R * np.sin(t)
        half = R * np.cos(t)
        jac = R * np.cos(t) * math.pi / n
    f, r = _line_integrals(tool, u, half, k1, k2, beta, d, how)
    s = tool.stiffness
    return s * float(np.sum(f * jac)), s * float(np.sum(r * jac))


def one_pass(
    tool: Tool, k1: float, k2: float, heading: float, d: float, v_l: float, n: int = 1000
) -> Pass:
    """Force, speed-weighted force and width at offset d: :func:`integrals` with n and 2n
    lines, extrapolated (Richardson, the midpoint rule's h^2)."""
    f1, r1 = integrals(tool, k1, k2, heading, d, v_l, n)
    f2, r2 = integrals(tool, k1, k2, heading, d, v_l, 2 * n)
    force = f2 + (f2 - f1) / 3.0
    removal = r2 + (r2 - r1) / 3.0
    return Pass(force, removal, width(tool, k1, k2, heading, d), onset(tool, k1, k2, heading))


def grid_pass(
    tool: Tool, k1: float, k2: float, heading: float, d: float, v_l: float, n: int = 400
) -> tuple[float, float]:
    """(force, speed-weighted force) on a midpoint grid over the pad, refined once and
    extrapolated: a cruder check of :func:`integrals` that shares none of its algebra."""
    beta = _frame(tool, heading)
    alpha = beta - heading
    travel = np.array([math.cos(alpha), -math.sin(alpha)])
    s = tool.stiffness

    def on(m: int) -> tuple[float, float]:
        U, V, W = _grid(tool, m)
        p = s * np.maximum(d - _height(U, V, k1, k2, beta), 0.0)
        return float(np.sum(p * W)), float(np.sum(p * _speed(tool, U, V, v_l, travel) * W))

    f1, r1 = on(n)
    f2, r2 = on(2 * n)
    return f2 + (f2 - f1) / 3.0, r2 + (r2 - r1) / 3.0
