"""An independent numerical computation of one pass of any tool, from first principles.

Pressure on a grid over the pad (the part's height from the principal curvatures, the
penetration clipped at zero, times the stiffness, the pad's shape as the grid's domain), the
abrasive speed evaluated point by point from the kind's kinematics (an orbit's time average
by sampling its phase), the removal integrated along the travel and averaged over the width,
the width found by testing lines parallel to the travel for contact (minimising the height
along each line numerically) and bisecting the ends. Nothing here calls the law's kernels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from teleosand.removal.tool import BeltMotion, OrbitalMotion, RectangularPad, RotaryMotion, Tool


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
        return lo, hi
    R = shape.radius
    if abs(xi) >= R:
        return 1.0, 0.0
    half = math.sqrt(R * R - xi * xi)
    return -half, half


def _touches(tool, xi, nrm, tng, k1, k2, beta, d) -> bool:  # type: ignore[no-untyped-def]
    lo, hi = _line_ends(tool, xi, nrm, tng)
    if lo > hi:
        return False
    eta = np.linspace(lo, hi, 401)
    z = _height(xi * nrm[0] + eta * tng[0], xi * nrm[1] + eta * tng[1], k1, k2, beta)
    i = int(np.argmin(z))
    if z[i] <= d:
        return True
    a, b = eta[max(i - 1, 0)], eta[min(i + 1, eta.size - 1)]

    def height(e: float) -> float:
        return float(
            _height(np.array(xi * nrm[0] + e * tng[0]), np.array(xi * nrm[1] + e * tng[1]),
                    k1, k2, beta)
        )  # fmt: skip

    opt = minimize_scalar(height, bounds=(a, b), method="bounded", options={"xatol": 1e-14})
    return min(float(opt.fun), height(lo), height(hi)) <= d


def width(tool: Tool, k1: float, k2: float, heading: float, d: float, scan: int = 200) -> float:
    """Measure of the lateral positions whose line along the travel meets the contact."""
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
    inside = [_touches(tool, x, nrm, tng, k1, k2, beta, d) for x in xs]
    total = 0.0
    start = None
    for i in range(xs.size):
        if inside[i] and start is None:
            start = xs[i] if i == 0 else _edge(tool, xs[i - 1], xs[i], nrm, tng, k1, k2, beta, d)
        if start is not None and (not inside[i] or i == xs.size - 1):
            end = xs[i] if inside[i] else _edge(tool, xs[i], xs[i - 1], nrm, tng, k1, k2, beta, d)
            total += end - start
            start = None
    return total


def _edge(tool, out_x, in_x, nrm, tng, k1, k2, beta, d) -> float:  # type: ignore[no-untyped-def]
    for _ in range(60):
        mid = 0.5 * (out_x + in_x)
        if _touches(tool, mid, nrm, tng, k1, k2, beta, d):
            in_x = mid
        else:
            out_x = mid
    return 0.5 * (out_x + in_x)


def onset(tool: Tool, k1: float, k2: float, heading: float, n: int = 400) -> float:
    """Lowest point of the part under the pad (to the grid's resolution, then refined)."""
    beta = _frame(tool, heading)
    U, V, _ = _grid(tool, n)
    z = _height(U, V, k1, k2, beta)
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
    return float(min(z.min(), *(c.min() for c in cands), 0.0))


def one_pass(
    tool: Tool, k1: float, k2: float, heading: float, d: float, v_l: float, n: int = 400
) -> Pass:
    """Force, speed-weighted force and width at offset d, with the grid refined once and
    extrapolated (Richardson, the midpoint rule's h^2)."""
    beta = _frame(tool, heading)
    alpha = beta - heading
    travel = np.array([math.cos(alpha), -math.sin(alpha)])
    s = tool.stiffness

    def integrals(m: int) -> tuple[float, float]:
        U, V, W = _grid(tool, m)
        p = s * np.maximum(d - _height(U, V, k1, k2, beta), 0.0)
        return float(np.sum(p * W)), float(np.sum(p * _speed(tool, U, V, v_l, travel) * W))

    f1, r1 = integrals(n)
    f2, r2 = integrals(2 * n)
    force = f2 + (f2 - f1) / 3.0
    removal = r2 + (r2 - r1) / 3.0
    return Pass(force, removal, width(tool, k1, k2, heading, d), onset(tool, k1, k2, heading))
