"""Independent numerical integrator of the pad contact model, for cross-checking the removal law.

The model is the one of thesis sec. 3.2-3.4, stated from first principles and nothing more:

- part surface ``q(x, y) = (k2 x**2 + k1 y**2) / 2`` (x along the k2 principal direction);
- a flat pad disk of radius R centred at the origin; pressure
  ``p = K max(0, d - q)`` on the disk with ``K = pad_modulus / pad_thickness`` and the offset
  ``d`` set by the force ``f = integral of p over the disk``;
- travel at ``heading`` from the x axis; the depth at perpendicular offset ``s`` is
  ``h(s) = kp v / v_l * integral of p along the travel line at s`` with ``v = E omega_m``;
- the width is the measure of ``{s : h(s) > 0}`` and the average depth is
  ``integral of h ds / width``.

Nothing here uses a closed form of the thesis or code of :mod:`teleosand.removal`; the only
thing taken from the package is the *attributes* of a ``Sander`` (any object with
``pad_radius``, ``eccentricity``, ``orbital_speed``, ``pad_modulus`` and ``pad_thickness``
works). Every number comes from quadrature:

- the force ``f(d)`` is integrated in polar coordinates, radially with a Gauss rule between the
  zeros of the pressure (exact for the piecewise polynomial integrand) and over the angle with
  an adaptive Gauss-Legendre rule whose panels start at the angles, found by root-finding,
  where the pressure's zero line meets the pad rim;
- the line integral of the pressure is a Gauss rule between the chord ends and the roots of the
  line's quadratic against ``q = d``;
- the integral of ``h(s)`` over ``s`` is adaptive Gauss-Legendre after ``s = m - r cos(theta)``
  on each smooth piece, which turns the square-root behaviour at the ends of a piece into an
  analytic one;
- the contact intervals in ``s`` are located by a scan and bisected on "the travel line touches
  the contact region" down to the last bits of a double.

Examples
--------
>>> from types import SimpleNamespace
>>> pad = SimpleNamespace(pad_radius=0.0285, eccentricity=0.0047, orbital_speed=350.0,
...                       pad_modulus=672e3, pad_thickness=0.009)
>>> stiffness = 672e3 / 0.009
>>> f = pad_force(1e-4, 0.0, 0.0, sander=pad)  # flat: pressure times area
>>> abs(f / (stiffness * 1e-4 * 3.141592653589793 * 0.0285**2) - 1) < 1e-13
True
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from itertools import pairwise
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy import integrate, optimize

if TYPE_CHECKING:  # only the attributes of the parameter object are used
    from teleosand.removal import Sander

__all__ = [
    "GridResult",
    "contact_intervals",
    "line_pressure_integral",
    "offset_for_force",
    "pad_force",
    "profile_force_quad",
    "removal_for_force",
    "removal_for_offset",
]

Array = NDArray[np.float64]

RTOL = 1e-12  # target relative accuracy of every quadrature (the cross-check needs 1e-5)

# Exact for polynomials up to degree 5, i.e. for the piecewise quadratic/cubic inner integrands.
_EXACT_NODES, _EXACT_WEIGHTS = np.polynomial.legendre.leggauss(3)
# Panel rule of the adaptive integrator; its error estimate is panel vs. two half panels.
_PANEL_NODES, _PANEL_WEIGHTS = np.polynomial.legendre.leggauss(10)
_MAX_PANELS = 20_000  # a smooth piece needs a few dozen; more means a kink was missed
_SCAN_POINTS = 4001  # scan of s over [-R, R] before bisection (contact lobes are mm wide)


@dataclass(frozen=True)
class GridResult:
    """What the numerical model gives for one force (or offset) and one pass.

    Attributes
    ----------
    force : float
        Contact force, N (integrated over the pad in polar coordinates).
    offset : float
        The offset ``d`` of the pressure ``K max(0, d - q)``, m.
    compression : float
        Maximum pad compression ``max over the disk of d - q``, m.
    width : float
        Measure of the set of perpendicular offsets where material is removed, m.
    depth : float
        Average depth over that width, m.
    profile_force : float
        Integral over ``s`` of the line integrals of the pressure along the travel direction,
        N. Computed along a different path than ``force``; the two must agree.
    intervals : tuple of (float, float)
        The contact intervals in ``s``, m.
    """

    force: float
    offset: float
    compression: float
    width: float
    depth: float
    profile_force: float
    intervals: tuple[tuple[float, float], ...]


def _pad(sander: Sander) -> tuple[float, float]:
    radius = float(sander.pad_radius)
    stiffness = float(sander.pad_modulus) / float(sander.pad_thickness)
    return radius, stiffness


def _surface(x: Array, y: Array, k1: float, k2: float) -> Array:
    return 0.5 * (k2 * x * x + k1 * y * y)


def _gauss(f: Callable[[Array], Array], lo: Array, hi: Array, nodes: Array, w: Array) -> Array:
    half = 0.5 * (hi - lo)
    x = (0.5 * (hi + lo))[..., None] + half[..., None] * nodes
    return np.asarray(half * (f(x) @ w))


def _adaptive(
    f: Callable[[Array, NDArray[np.intp]], Array],
    lo: Array,
    hi: Array,
    tag: NDArray[np.intp],
    atol: float,
    rtol: float = RTOL,
) -> tuple[float, float]:
    """Integrate ``f(x, tag)`` over the panels ``[lo, hi]``, refining where needed.

    ``f`` must be smooth inside every initial panel. A panel is accepted when its two halves
    agree with the whole to ``rtol`` times the panel's value or times its share (by length) of
    the total, or when the error is below its share of ``atol``, the rounding level of the
    integrand (``d - q`` is a difference of nearly equal numbers where the pad barely presses).
    Returns the integral and the sum of the accepted error estimates.
    """
    lo, hi, tag = np.asarray(lo, float), np.asarray(hi, float), np.asarray(tag, np.intp)
    keep = hi > lo
    lo, hi, tag = lo[keep], hi[keep], tag[keep]
    if lo.size == 0:
        return 0.0, 0.0
    span = float(np.sum(hi - lo))
    total, error, scale = 0.0, 0.0, None

    def rule(a: Array, b: Array, t: NDArray[np.intp]) -> Array:
        half = 0.5 * (b - a)
        x = (0.5 * (b + a))[:, None] + half[:, None] * _PANEL_NODES
        return np.asarray(half * (f(x, np.broadcast_to(t[:, None], x.shape)) @ _PANEL_WEIGHTS))

    for _ in range(60):
        if lo.size > _MAX_PANELS:
            break
        mid = 0.5 * (lo + hi)
        whole = rule(lo, hi, tag)
        halves = rule(lo, mid, tag) + rule(mid, hi, tag)
        err = np.abs(halves - whole)
        if scale is None:
            scale = max(float(np.sum(np.abs(halves))), 1e-300)
        # Relative to the panel itself, or to its share of the total: a concentrated integrand
        # would otherwise ask more of its peak than the rounding of d - q allows.
        share = (hi - lo) / span
        ok = err <= np.maximum(rtol * np.maximum(np.abs(halves), scale * share), atol * share)
        total += float(np.sum(halves[ok]))
        error += float(np.sum(err[ok]))
        if ok.all():
            return total, error
        bad = ~ok
        lo, hi, tag = (
            np.concatenate([lo[bad], mid[bad]]),
            np.concatenate([mid[bad], hi[bad]]),
            np.concatenate([tag[bad], tag[bad]]),
        )
    raise RuntimeError(
        f"gridcheck: adaptive quadrature did not converge; {lo.size} panels left, e.g. "
        f"[{lo[0]!r}, {hi[0]!r}] of piece {tag[0]}"
    )


# --- the pressure along a travel line --------------------------------------------------------


def _line_quadratic(
    s: Array, d: float, heading: float, k1: float, k2: float, R: float
) -> tuple[Array, Array, Array, Array]:
    """Line ``s n + t u``: ``d - q = -(A t^2 + B t + C)`` there, and the half chord of the pad.

    The coefficients are read off ``q`` at three points of the line, so they follow from the
    surface as defined, with no algebra of our own in between.
    """
    u = np.array([math.cos(heading), math.sin(heading)])
    n = np.array([-u[1], u[0]])

    def q_at(t: float) -> Array:
        return _surface(s * n[0] + t * u[0], s * n[1] + t * u[1], k1, k2)

    q_minus, q_zero, q_plus = q_at(-R), q_at(0.0), q_at(R)
    A = (q_plus + q_minus - 2.0 * q_zero) / (2.0 * R * R)
    B = (q_plus - q_minus) / (2.0 * R)
    C = q_zero - d  # roots of A t^2 + B t + C are where the pressure is zero
    half_chord = np.sqrt(np.maximum(R * R - s * s, 0.0))
    return A, B, C, half_chord


def line_pressure_integral(
    s: Array, d: float, heading: float, k1: float, k2: float, *, sander: Sander
) -> Array:
    """Integral of the pressure along the travel line at perpendicular offset ``s``, N/m.

    Parameters
    ----------
    s : array_like
        Offsets along ``n = (-sin(heading), cos(heading))``, m.
    d : float
        Offset of the pressure ``K max(0, d - q)``, m.
    heading : float
        Direction of travel from the x (k2) axis, rad.
    k1, k2 : float
        Principal curvatures, 1/m.
    sander : Sander
        Only ``pad_radius``, ``pad_modulus`` and ``pad_thickness`` are read.
    """
    R, K = _pad(sander)
    s = np.asarray(s, dtype=float)
    A, B, C, L = _line_quadratic(s, d, heading, k1, k2, R)
    disc = B * B - 4.0 * A * C
    root = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        big = -0.5 * (B + np.where(B >= 0.0, root, -root))  # cancellation-free roots
        r1, r2 = big / A, C / big
    cuts = [-L, L]
    for r in (r1, r2):
        r = np.where(np.isfinite(r) & (disc >= 0.0), r, L)
        cuts.append(np.clip(r, -L, L))
    cuts_arr = np.sort(np.stack(cuts, axis=-1), axis=-1)

    def g(t: Array) -> Array:
        return -((A[..., None] * t + B[..., None]) * t + C[..., None])  # = d - q

    total = np.zeros_like(s)
    for j in range(3):  # between consecutive cuts the pressure is one polynomial, or zero
        lo, hi = cuts_arr[..., j], cuts_arr[..., j + 1]
        pressed = g(0.5 * (lo + hi)[..., None])[..., 0] > 0.0
        piece = _gauss(g, lo, hi, _EXACT_NODES, _EXACT_WEIGHTS)
        total += np.where(pressed & (hi > lo), piece, 0.0)
    return K * total


def _line_touches(s: Array, d: float, heading: float, k1: float, k2: float, R: float) -> Array:
    """Whether the travel line at ``s`` crosses the contact region (max of d - q on chord > 0)."""
    A, B, C, L = _line_quadratic(s, d, heading, k1, k2, R)
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(A != 0.0, -B / np.where(A != 0.0, 2.0 * A, 1.0), -L)
    best = np.full_like(s, -np.inf)
    for t in (-L, L, np.clip(vertex, -L, L)):
        best = np.maximum(best, -((A * t + B) * t + C))
    return np.asarray(best > 0.0)


def contact_intervals(
    d: float, heading: float, k1: float, k2: float, *, sander: Sander
) -> list[tuple[float, float]]:
    """The intervals of ``s`` whose travel line meets the contact region, m.

    A scan over ``[-R, R]`` finds every change of "the line touches", then each change is
    bisected to the resolution of a double.
    """
    R, _ = _pad(sander)
    grid = np.linspace(-R, R, _SCAN_POINTS)
    inside = _line_touches(grid, d, heading, k1, k2, R)
    flips = np.flatnonzero(inside[1:] != inside[:-1])
    lo, hi = grid[flips], grid[flips + 1]
    lo_in = inside[flips]
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if not np.any((mid > lo) & (mid < hi)):
            break
        same = _line_touches(mid, d, heading, k1, k2, R) == lo_in
        lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
    edges = 0.5 * (lo + hi)
    # Walk the scan: starts where the contact begins, ends where it ends.
    intervals: list[tuple[float, float]] = []
    start = -R if inside[0] else None
    for edge, entering in zip(edges, ~lo_in, strict=True):
        if entering:
            start = float(edge)
        elif start is not None:
            intervals.append((start, float(edge)))
            start = None
    if start is not None:
        intervals.append((start, R))
    return intervals


# --- the force over the pad ------------------------------------------------------------------


def _rim_crossings(d: float, k1: float, k2: float, R: float) -> Array:
    """Angles where the zero line of the pressure meets the pad rim, by scan and brentq."""

    def rim(theta: Array | float) -> Array:
        return np.asarray(_surface(R * np.cos(theta), R * np.sin(theta), k1, k2) - d)

    grid = np.linspace(0.0, 2.0 * math.pi, 721)
    values = rim(grid)
    found = []
    for i in np.flatnonzero(np.sign(values[1:]) * np.sign(values[:-1]) < 0.0):
        found.append(optimize.brentq(rim, grid[i], grid[i + 1], xtol=1e-15, rtol=1e-15))
    found.extend(grid[1:-1][values[1:-1] == 0.0])
    return np.sort(np.asarray(found, dtype=float))


def pad_force(d: float, k1: float, k2: float, *, sander: Sander) -> float:
    """Integral of the pressure ``K max(0, d - q)`` over the pad disk, N.

    Polar coordinates: along each ray the pressure is a polynomial in ``r`` on either side of
    its zero, integrated exactly by a Gauss rule; over the angle, adaptive Gauss-Legendre with
    panel edges at the rim crossings, between which the ray integral is analytic.
    """
    R, K = _pad(sander)

    def ray(theta: Array, _tag: NDArray[np.intp]) -> Array:
        c, s = np.cos(theta), np.sin(theta)
        curv = _surface(c, s, k1, k2)  # q = r^2 curv along the ray
        with np.errstate(divide="ignore", invalid="ignore"):
            r_zero = np.sqrt(np.where(d / curv > 0.0, d / curv, np.inf))
        r_zero = np.clip(np.where(np.isfinite(r_zero), r_zero, R), 0.0, R)
        total = np.zeros_like(theta)
        for lo, hi in ((np.zeros_like(theta), r_zero), (r_zero, np.full_like(theta, R))):
            mid = 0.5 * (lo + hi)
            pressed = d - mid * mid * curv > 0.0

            def integrand(r: Array, curv: Array = curv) -> Array:
                return (d - r * r * curv[..., None]) * r

            total += np.where(pressed, _gauss(integrand, lo, hi, _EXACT_NODES, _EXACT_WEIGHTS), 0)
        return K * total

    edges = np.unique(np.concatenate([[0.0, 2.0 * math.pi], _rim_crossings(d, k1, k2, R)]))
    lo, hi = edges[:-1], edges[1:]
    value, _ = _adaptive(
        ray, lo, hi, np.zeros(lo.size, dtype=np.intp), atol=_rounding_force(d, k1, k2, R, K)
    )
    return value


def _rounding_force(d: float, k1: float, k2: float, R: float, K: float) -> float:
    """A force below which ``K (d - q)`` integrated over the pad is rounding noise, N."""
    q_low, q_high = _surface_range(k1, k2, R)
    return 1e-13 * K * math.pi * R * R * max(abs(d), abs(q_low), abs(q_high))


def _surface_range(k1: float, k2: float, R: float) -> tuple[float, float]:
    """Minimum and maximum of ``q`` over the disk (a quadratic form: centre or rim axes)."""
    values = [0.0, 0.5 * k1 * R * R, 0.5 * k2 * R * R]
    return min(values), max(values)


def offset_for_force(force: float, k1: float, k2: float, *, sander: Sander) -> float:
    """The offset ``d`` at which :func:`pad_force` equals ``force``, by brentq, m."""
    R, K = _pad(sander)
    q_min, q_max = _surface_range(k1, k2, R)
    if force <= 0.0:
        return q_min
    lo = q_min  # no contact yet
    # At q_max + f / (K pi R^2) the pad is in full contact and presses with at least f (exactly
    # f when flat, hence the margin against rounding).
    hi = q_max + 1.01 * force / (K * math.pi * R * R)
    span = hi - lo
    return float(
        optimize.brentq(
            lambda d: pad_force(d, k1, k2, sander=sander) - force,
            lo,
            hi,
            xtol=1e-15 * span,
            rtol=1e-15,
            maxiter=200,
        )
    )


# --- one pass --------------------------------------------------------------------------------


def _profile_pieces(
    d: float, heading: float, k1: float, k2: float, R: float, intervals: list[tuple[float, float]]
) -> list[tuple[float, float]]:
    """Split the contact intervals where the line integral of the pressure is not analytic.

    Those are the projections of the rim crossings of the pressure's zero line and the offsets
    where the travel line is tangent to that zero line (discriminant of the line quadratic).
    """
    events = [R * math.sin(t - heading) for t in _rim_crossings(d, k1, k2, R)]
    probe = np.array([0.0, R])
    A, B, C, _ = _line_quadratic(probe, d, heading, k1, k2, R)
    disc = B * B - 4.0 * A * C  # = alpha s^2 + beta exactly: read alpha, beta off two offsets
    beta = float(disc[0])
    alpha = float(disc[1] - disc[0]) / (R * R)
    if alpha != 0.0 and -beta / alpha > 0.0:
        events.extend([math.sqrt(-beta / alpha), -math.sqrt(-beta / alpha)])
    events.append(0.0)  # harmless, and keeps pieces symmetric
    pieces = []
    for lo, hi in intervals:
        inner = sorted(e for e in events if lo + 1e-12 * R < e < hi - 1e-12 * R)
        cuts = [lo, *inner, hi]
        pieces.extend(pairwise(cuts))
    return pieces


def _profile_force(
    d: float,
    heading: float,
    k1: float,
    k2: float,
    *,
    sander: Sander,
    intervals: list[tuple[float, float]],
) -> float:
    R, _ = _pad(sander)
    pieces = _profile_pieces(d, heading, k1, k2, R, intervals)
    if not pieces:
        return 0.0
    mid = np.array([0.5 * (a + b) for a, b in pieces])
    rad = np.array([0.5 * (b - a) for a, b in pieces])

    def integrand(theta: Array, tag: NDArray[np.intp]) -> Array:
        s = mid[tag] - rad[tag] * np.cos(theta)
        jac = rad[tag] * np.sin(theta)
        flat = line_pressure_integral(s.ravel(), d, heading, k1, k2, sander=sander)
        return flat.reshape(s.shape) * jac

    # Two panels per piece so the first error estimate is already meaningful.
    n = len(pieces)
    lo = np.tile([0.0, 0.5 * math.pi], n)
    hi = np.tile([0.5 * math.pi, math.pi], n)
    tag = np.repeat(np.arange(n), 2)
    value, _ = _adaptive(
        integrand, lo, hi, tag, atol=_rounding_force(d, k1, k2, R, _pad(sander)[1])
    )
    return value


def profile_force_quad(
    d: float, heading: float, k1: float, k2: float, *, sander: Sander
) -> tuple[float, float]:
    """Reference for the profile integral: ``scipy.integrate.quad`` over ``s`` per piece.

    Slow; used only to check the vectorised rule. Returns the integral (N) and quad's error
    estimate. Raises if quad reports a problem.
    """
    R, _ = _pad(sander)
    intervals = contact_intervals(d, heading, k1, k2, sander=sander)

    def line(s: float) -> float:
        return float(line_pressure_integral(np.array([s]), d, heading, k1, k2, sander=sander)[0])

    total, error = 0.0, 0.0
    for lo, hi in _profile_pieces(d, heading, k1, k2, R, intervals):
        value, err, _info, *msg = integrate.quad(
            line,
            lo,
            hi,
            epsabs=0.0,
            epsrel=1e-12,
            limit=200,
            full_output=1,
        )
        if msg and err > 1e-9 * abs(value):
            raise RuntimeError(f"gridcheck: quad failed on [{lo}, {hi}]: {msg[0]}")
        total += value
        error += err
    return total, error


def removal_for_offset(
    d: float,
    speed: float,
    k1: float,
    k2: float,
    heading: float,
    *,
    sander: Sander,
    preston: float,
) -> GridResult:
    """Force, width, average depth and compression of one pass at offset ``d``.

    Parameters
    ----------
    d : float
        Offset of the pressure ``K max(0, d - q)``, m.
    speed : float
        Travel speed v_l, m/s, > 0.
    k1, k2 : float
        Principal curvatures, 1/m, ``k1 >= k2``.
    heading : float
        Direction of travel from the x (k2) axis, rad.
    sander : Sander
        Only its attributes are read.
    preston : float
        Preston coefficient kp, m s^2/kg.
    """
    R, _ = _pad(sander)
    abrasive_speed = float(sander.eccentricity) * float(sander.orbital_speed)
    intervals = contact_intervals(d, heading, k1, k2, sander=sander)
    width = float(sum(b - a for a, b in intervals))
    profile = _profile_force(d, heading, k1, k2, sander=sander, intervals=intervals)
    depth = preston * abrasive_speed / speed * profile / width if width > 0.0 else 0.0
    q_min, _ = _surface_range(k1, k2, R)
    return GridResult(
        force=pad_force(d, k1, k2, sander=sander),
        offset=d,
        compression=max(d - q_min, 0.0),
        width=width,
        depth=depth,
        profile_force=profile,
        intervals=tuple(intervals),
    )


def removal_for_force(
    force: float,
    speed: float,
    k1: float,
    k2: float,
    heading: float,
    *,
    sander: Sander,
    preston: float,
) -> GridResult:
    """As :func:`removal_for_offset`, with the offset found from the contact force (N)."""
    d = offset_for_force(force, k1, k2, sander=sander)
    return removal_for_offset(d, speed, k1, k2, heading, sander=sander, preston=preston)
