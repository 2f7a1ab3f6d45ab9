"""The rigid pad under a force and two moments, checked against a direct numerical solve.

The reference here discretises the pad face into a fine grid of springs and minimises the
pad's potential energy ``1/2 sum s A_i max(delta_i, 0)^2 - F d - G_x a - G_y b`` over the
plane ``(d, a, b)`` with scipy's trust-region Newton, the non-negative pressure holding by
construction. It shares nothing with the closed forms under test; two grids are combined by
Richardson extrapolation. The contact share of the reference plane is integrated by
``scipy.integrate.quad`` over chords.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, optimize

from teleosand.errors import ModelValidityError, ParameterOutOfRangeError
from teleosand.removal import EllipticSpeed, PadRotationSpeed, Sander, depth_for_force
from teleosand.removal.tilt import (
    contact_for_moments,
    contact_for_tilt,
    depth_for_force_tilted,
    depth_profile,
    force_for_depth_tilted,
    pad_load_from_wrench,
    slopes_for_tilt,
)

PAD = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
SMALL = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
RECT = (0.093, 0.046)  # m: a quarter-sheet sander's face
KP = 1.362e-9


# ------------------------------------------------------------------ the direct reference


def _round_grid(R: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Midpoints and areas of a polar grid of the disk: n rings, 4n sectors."""
    dr = R / n
    r = (np.arange(n) + 0.5) * dr
    t = (np.arange(4 * n) + 0.5) * (2 * math.pi / (4 * n))
    rr, tt = np.meshgrid(r, t, indexing="ij")
    area = rr * dr * (2 * math.pi / (4 * n))
    return (rr * np.cos(tt)).ravel(), (rr * np.sin(tt)).ravel(), area.ravel()


def _rect_grid(L: float, W: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    m = max(1, round(n * W / L))
    x = (np.arange(n) + 0.5) * (L / n) - L / 2
    y = (np.arange(m) + 0.5) * (W / m) - W / 2
    xx, yy = np.meshgrid(x, y, indexing="ij")
    return xx.ravel(), yy.ravel(), np.full(xx.size, (L / n) * (W / m))


def _grid_plane(
    x: np.ndarray, y: np.ndarray, area: np.ndarray, s: float, F: float, mx: float, my: float
) -> np.ndarray:
    """(d, a, b) minimising the springs' potential energy at load (F, M_x, M_y)."""
    target = np.array([F, -my, mx])  # the work conjugates of d, a, b: int p, int p x, int p y
    ell = math.sqrt(area.sum())
    scale = np.array([1.0, 1.0 / ell, 1.0 / ell])  # unknowns of one size
    z0 = F / (s * area.sum())

    def parts(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        z = u * scale * z0
        return z, z[0] + z[1] * x + z[2] * y

    def energy(u: np.ndarray) -> float:
        z, delta = parts(u)
        return float(0.5 * s * np.sum(area * np.maximum(delta, 0.0) ** 2) - target @ z) / (F * z0)

    def gradient(u: np.ndarray) -> np.ndarray:
        _, delta = parts(u)
        p = s * np.maximum(delta, 0.0) * area
        g = np.array([p.sum(), (p * x).sum(), (p * y).sum()]) - target
        return g * scale * z0 / (F * z0)

    def hessian(u: np.ndarray) -> np.ndarray:
        _, delta = parts(u)
        w = s * area * (delta > 0.0)
        basis = np.stack([np.ones_like(x), x, y])
        h = (basis * w) @ basis.T
        return h * np.outer(scale, scale) * z0 * z0 / (F * z0)

    res = optimize.minimize(
        energy,
        np.array([1.0, 0.0, 0.0]),
        jac=gradient,
        hess=hessian,
        method="trust-exact",
        options={"gtol": 1e-13, "maxiter": 500},
    )
    z, _ = parts(res.x)
    return z


def reference_plane(
    F: float, mx: float, my: float, *, sander: Sander, rectangle: tuple[float, float] | None
) -> np.ndarray:
    """The direct solve on two grids, extrapolated (the error falls as the grid step^2)."""
    planes = []
    for n in (200, 400):
        if rectangle is None:
            grid = _round_grid(sander.pad_radius, n)
        else:
            grid = _rect_grid(rectangle[0], rectangle[1], 2 * n)
        planes.append(_grid_plane(*grid, sander.stiffness, F, mx, my))
    return (4.0 * planes[1] - planes[0]) / 3.0


def reference_share(
    plane: np.ndarray, *, sander: Sander, rectangle: tuple[float, float] | None
) -> float:
    """Share of the face where the plane is positive, by adaptive quadrature over chords."""
    d, a, b = plane

    def chord(x: float, y0: float, y1: float) -> float:
        c = d + a * x  # delta = c + b y on the chord
        if b == 0.0:
            return (y1 - y0) if c > 0.0 else 0.0
        cut = -c / b
        lo, hi = (max(y0, cut), y1) if b > 0.0 else (y0, min(y1, cut))
        return max(hi - lo, 0.0)

    if rectangle is None:
        R = sander.pad_radius

        def length(phi: float) -> float:  # x = R sin(phi): no square-root end points
            x = R * math.sin(phi)
            h = R * math.cos(phi)
            return chord(x, -h, h) * h

        # where the line meets the rim, the chord's length has kinks
        g = math.hypot(a, b)
        kinks = []
        if g > 0.0 and abs(d / g) < R:
            n = np.array([a, b]) / g
            foot = -d / g * n
            half = math.sqrt(R * R - (d / g) ** 2)
            for sign in (-1.0, 1.0):
                px = foot[0] + sign * half * (-n[1])
                kinks.append(math.asin(max(-1.0, min(1.0, px / R))))
        value, _ = integrate.quad(
            length,
            -math.pi / 2,
            math.pi / 2,
            points=kinks or None,
            limit=400,
            epsabs=0.0,
            epsrel=1e-11,
        )
        return value / (math.pi * R * R)
    L, W = rectangle
    kinks = [k for k in ((-d - b * W / 2) / a, (-d + b * W / 2) / a) if abs(k) < L / 2] if a else []
    value, _ = integrate.quad(
        lambda x: chord(x, -W / 2, W / 2),
        -L / 2,
        L / 2,
        points=kinks or None,
        limit=400,
        epsabs=0.0,
        epsrel=1e-11,
    )
    return value / (L * W)


def _check_against_reference(
    F: float, mx: float, my: float, rectangle: tuple[float, float] | None
) -> None:
    c = contact_for_moments(F, mx, my, sander=PAD, rectangle=rectangle, beyond_model="flag")
    ref = reference_plane(F, mx, my, sander=PAD, rectangle=rectangle)
    ell = PAD.pad_radius if rectangle is None else 0.5 * math.hypot(*rectangle)
    got = np.array([c.offset, c.slope_x * ell, c.slope_y * ell])
    want = np.array([ref[0], ref[1] * ell, ref[2] * ell])
    assert np.max(np.abs(got - want)) <= 1e-4 * np.max(np.abs(want))
    share = reference_share(ref, sander=PAD, rectangle=rectangle)
    assert c.contact_share == pytest.approx(share, rel=1e-4, abs=1e-6)
    line = c.lift_line
    if share < 1.0 - 1e-3:
        assert line is not None
        angle, distance = line
        ref_g = math.hypot(ref[1], ref[2])
        assert angle == pytest.approx(math.atan2(ref[2], ref[1]), abs=1e-4)
        assert distance == pytest.approx(ref[0] / ref_g, rel=1e-4, abs=1e-4 * ell)
    # the resultant is the load
    assert c.force == pytest.approx(F, rel=1e-12)
    assert c.moment_x == pytest.approx(mx, rel=1e-10, abs=1e-12 * F * ell)
    assert c.moment_y == pytest.approx(my, rel=1e-10, abs=1e-12 * F * ell)


# (force N, M_x N m, M_y N m): full contact, just past the onset, deep lift-off
FAST_CASES = [
    (40.0, 0.05, -0.1, None),  # e = 2.8 mm < R/4: the whole pad
    (40.0, 0.0, -0.5, None),  # e = 12.5 mm: just past R/4 = 11 mm
    (30.0, 0.6, 0.5, None),  # e = 26 mm of 44 mm
    (20.0, -0.7, 0.3, None),  # e = 38 mm: a small segment
    (40.0, 0.02, -0.1, RECT),  # the whole rectangle
    (40.0, 0.0, -0.5, RECT),  # e = 12.5 mm along x (kern L/6 = 15.5 mm)
    (30.0, 0.25, -0.6, RECT),  # a corner lifts
    (20.0, -0.3, 0.6, RECT),  # most of the face lifts
]


@pytest.mark.parametrize(("F", "mx", "my", "rectangle"), FAST_CASES)
def test_contact_matches_the_direct_solve(
    F: float, mx: float, my: float, rectangle: tuple[float, float] | None
) -> None:
    _check_against_reference(F, mx, my, rectangle)


@pytest.mark.slow
def test_randomised_sweep_matches_the_direct_solve() -> None:
    rng = np.random.default_rng(20261215)
    for i in range(500):
        rectangle = RECT if i % 2 else None
        F = float(rng.uniform(5.0, 80.0))
        # centre of pressure anywhere up to 92 % of the way to the edge
        if rectangle is None:
            r = PAD.pad_radius * 0.92 * math.sqrt(rng.uniform())
            t = rng.uniform(0, 2 * math.pi)
            ex, ey = r * math.cos(t), r * math.sin(t)
        else:
            ex = rng.uniform(-0.46, 0.46) * RECT[0]
            ey = rng.uniform(-0.46, 0.46) * RECT[1]
        _check_against_reference(F, ey * F, -ex * F, rectangle)


# ------------------------------------------------------------------------- properties


def test_zero_moments_give_the_level_law_exactly() -> None:
    for F in (1.0, 40.0, 300.0):
        level = depth_for_force(F, 0.1, 0.0, 0.0, sander=PAD, preston=KP)
        tilted = depth_for_force_tilted(F, 0.1, sander=PAD, preston=KP)
        assert tilted.depth == pytest.approx(level.depth, rel=1e-12)
        assert tilted.contact.compression == pytest.approx(level.compression, rel=1e-12)
        assert tilted.width == pytest.approx(level.width, rel=1e-12)
        assert tilted.contact.full_contact
        assert tilted.contact.contact_share == 1.0
        elliptic = depth_for_force(F, 0.1, 0.0, 0.0, sander=PAD, preston=KP,
                                   speed_model=EllipticSpeed())  # fmt: skip
        t2 = depth_for_force_tilted(F, 0.1, sander=PAD, preston=KP, speed_model=EllipticSpeed())
        assert t2.depth == pytest.approx(elliptic.depth, rel=1e-12)


def test_symmetries() -> None:
    base = contact_for_moments(30.0, 0.4, -0.5, sander=PAD)
    turned = contact_for_moments(30.0, 0.5, 0.4, sander=PAD)  # the load turned by 90 deg
    assert turned.contact_share == pytest.approx(base.contact_share, rel=1e-13)
    assert turned.offset == pytest.approx(base.offset, rel=1e-12)
    assert (turned.slope_x, turned.slope_y) == pytest.approx(
        (-base.slope_y, base.slope_x), rel=1e-12
    )
    for rectangle in (None, RECT):
        c = contact_for_moments(30.0, 0.3, -0.5, sander=PAD, rectangle=rectangle)
        mirrored = contact_for_moments(30.0, -0.3, -0.5, sander=PAD, rectangle=rectangle)
        assert mirrored.contact_share == pytest.approx(c.contact_share, rel=1e-12)
        assert mirrored.slope_y == pytest.approx(-c.slope_y, rel=1e-9)
        assert mirrored.slope_x == pytest.approx(c.slope_x, rel=1e-9)


@pytest.mark.parametrize("rectangle", [None, RECT])
def test_more_moment_less_contact_and_continuous_onset(
    rectangle: tuple[float, float] | None,
) -> None:
    F = 40.0
    edge = PAD.pad_radius if rectangle is None else 0.5 * rectangle[0]
    onset = edge / 4 if rectangle is None else rectangle[0] / 6
    ex = np.linspace(0.0, 0.97 * edge, 300)
    shares = [
        contact_for_moments(
            F, 0.0, -e * F, sander=PAD, rectangle=rectangle, beyond_model="flag"
        ).contact_share
        for e in ex
    ]
    assert all(s == 1.0 for s, e in zip(shares, ex, strict=True) if e <= onset * (1 - 1e-9))
    assert np.all(np.diff(shares) <= 1e-15)
    assert shares[-1] < 0.2
    # continuity at the onset of lift-off: the plane just before equals the one just after
    before = contact_for_moments(F, 0.0, -onset * (1 - 1e-9) * F, sander=PAD, rectangle=rectangle)
    after = contact_for_moments(F, 0.0, -onset * (1 + 1e-9) * F, sander=PAD, rectangle=rectangle)
    assert after.offset == pytest.approx(before.offset, rel=1e-6)
    assert after.slope_x == pytest.approx(before.slope_x, rel=1e-6)
    assert after.contact_share == pytest.approx(1.0, abs=1e-6)
    # at the onset the compression just reaches zero at the rim
    assert before.offset - edge * abs(before.slope_x) == pytest.approx(
        0.0, abs=1e-9 * before.offset
    )


@pytest.mark.parametrize("rectangle", [None, RECT])
def test_moments_too_large_tip_the_tool(rectangle: tuple[float, float] | None) -> None:
    edge = PAD.pad_radius if rectangle is None else 0.5 * rectangle[1]
    with pytest.raises(ParameterOutOfRangeError, match="tips over"):
        contact_for_moments(20.0, 20.0 * edge * 1.01, 0.0, sander=PAD, rectangle=rectangle)
    with pytest.raises(ParameterOutOfRangeError, match="no contact carries"):
        contact_for_moments(0.0, 0.1, 0.0, sander=PAD, rectangle=rectangle)
    # just inside the edge there is a contact, a sliver
    c = contact_for_moments(20.0, 20.0 * edge * 0.995, 0.0, sander=PAD, rectangle=rectangle,
                            beyond_model="flag")  # fmt: skip
    assert 0.0 < c.contact_share < 0.01


def test_rectangle_at_its_edge_is_refused_or_solved() -> None:
    # within 1e-3 of the half-extent from the edge: solved, or refused as a sliver, never a bug
    rng = np.random.default_rng(5)
    refused = 0
    messages: set[bool] = set()
    for _ in range(2000):
        ex = (1.0 - rng.uniform(0.0, 1e-3)) * RECT[0] / 2 * rng.choice([-1.0, 1.0])
        ey = rng.uniform(-0.5, 0.5) * RECT[1]
        try:
            c = contact_for_moments(10.0, ey * 10.0, -ex * 10.0, sander=PAD, rectangle=RECT,
                                    beyond_model="flag")  # fmt: skip
        except ParameterOutOfRangeError as err:
            messages.add("sliver" in str(err))
            refused += 1
            continue
        assert c.centre_of_pressure == pytest.approx((ex, ey), abs=1e-8 * RECT[0])
    assert messages <= {True}
    assert refused < 500  # 319 of 2000 in this band when written


def test_compression_bound_is_refused_or_flagged() -> None:
    # a sliver of contact compresses the pad far more than the level pad under the same force
    with pytest.raises(ModelValidityError):
        contact_for_moments(40.0, 40.0 * 0.043, 0.0, sander=PAD)
    flagged = contact_for_moments(40.0, 40.0 * 0.043, 0.0, sander=PAD, beyond_model="flag")
    assert not flagged.within_model
    assert flagged.compression > PAD.max_compression
    ok = contact_for_moments(40.0, 0.2, 0.0, sander=PAD)
    assert ok.within_model
    assert ok.max_pressure == pytest.approx(PAD.stiffness * ok.compression, rel=1e-15)


def test_pressure_field_integrates_to_the_load() -> None:
    c = contact_for_moments(30.0, 0.6, 0.5, sander=PAD)
    x, y, area = _round_grid(PAD.pad_radius, 400)
    p = c.pressure(x, y)
    assert np.sum(p * area) == pytest.approx(30.0, rel=1e-4)
    assert np.sum(p * y * area) == pytest.approx(0.6, rel=1e-4)
    assert -np.sum(p * x * area) == pytest.approx(0.5, rel=1e-4)
    assert p.max() <= c.max_pressure * (1 + 1e-12)


# ------------------------------------------------------------------------------- tilt


@pytest.mark.parametrize("rectangle", [None, RECT])
@pytest.mark.parametrize(("tx", "ty"), [(0.0, 0.0), (1e-4, -5e-5), (2e-3, 0.0), (1e-3, 1.5e-3)])
def test_tilt_and_moments_are_one_contact(
    tx: float, ty: float, rectangle: tuple[float, float] | None
) -> None:
    c = contact_for_tilt(40.0, tx, ty, sander=PAD, rectangle=rectangle, beyond_model="flag")
    a, b = slopes_for_tilt(tx, ty)
    assert (c.slope_x, c.slope_y) == (a, b)
    assert c.force == pytest.approx(40.0, rel=1e-12)
    back = contact_for_moments(40.0, c.moment_x, c.moment_y, sander=PAD, rectangle=rectangle,
                               beyond_model="flag")  # fmt: skip
    assert back.offset == pytest.approx(c.offset, rel=1e-8, abs=1e-15)
    assert back.slope_x == pytest.approx(a, rel=1e-8, abs=1e-15)
    assert back.slope_y == pytest.approx(b, rel=1e-8, abs=1e-15)
    # the tilt is resisted: the moment turns the pad back
    assert c.moment_x * tx <= 0.0
    assert c.moment_y * ty <= 0.0


def test_tilt_against_the_direct_moments() -> None:
    # a tilted pad's moments, by the grid: sum of s * max(delta, 0) * (y, -x) over the springs
    tx, ty = 1e-3, -4e-4
    c = contact_for_tilt(30.0, tx, ty, sander=PAD)
    x, y, area = _round_grid(PAD.pad_radius, 400)
    p = PAD.stiffness * np.maximum(c.offset + c.slope_x * x + c.slope_y * y, 0.0) * area
    assert p.sum() == pytest.approx(30.0, rel=1e-4)
    assert c.moment_x == pytest.approx((p * y).sum(), rel=1e-4)
    assert c.moment_y == pytest.approx(-(p * x).sum(), rel=1e-4)


# ---------------------------------------------------------------------------- removal


@pytest.mark.parametrize("rectangle", [None, RECT])
@pytest.mark.parametrize("heading", [0.0, 0.6, math.pi / 2])
def test_profile_integrates_to_the_average_depth(
    heading: float, rectangle: tuple[float, float] | None
) -> None:
    r = depth_for_force_tilted(35.0, 0.08, heading, moments=(0.45, -0.3), sander=PAD,
                               preston=KP, rectangle=rectangle)  # fmt: skip
    span = 0.1
    w = np.linspace(-span, span, 400_001)
    h = depth_profile(r.contact, w, 0.08, heading, sander=PAD, preston=KP)
    total = integrate.trapezoid(h, w)
    # the rectangle's sides along the travel make the profile jump: the trapezoid's error
    # is then first order in the step
    tol = 5e-5 if rectangle is not None and heading in (0.0, math.pi / 2) else 1e-6
    assert total == pytest.approx(KP * PAD.orbit_speed * 35.0 / 0.08, rel=tol)
    wet = w[h > 0.0]
    assert wet.max() - wet.min() == pytest.approx(r.width, abs=2 * (w[1] - w[0]))
    assert total / r.width == pytest.approx(r.depth, rel=1e-4)


def test_profile_by_direct_line_integration() -> None:
    # one lateral position, the pressure summed along the line of travel by quadrature
    c = contact_for_moments(30.0, 0.5, 0.2, sander=PAD)
    heading = 0.4
    t = np.array([math.cos(heading), math.sin(heading)])
    m = np.array([-t[1], t[0]])
    for w in (-0.03, 0.0, 0.012, 0.035):

        def line(sig: float, w: float = w) -> float:
            p = w * m + sig * t
            return float(c.pressure(p[0], p[1]))

        value, _ = integrate.quad(line, -0.05, 0.05, limit=200, epsabs=0, epsrel=1e-12)
        want = KP * PAD.orbit_speed * value / 0.1
        got = depth_profile(c, w, 0.1, heading, sander=PAD, preston=KP)
        assert got == pytest.approx(want, rel=1e-9, abs=1e-20)


@pytest.mark.parametrize("rectangle", [None, RECT])
def test_inverse_round_trips(rectangle: tuple[float, float] | None) -> None:
    for moments in ((0.0, 0.0), (0.3, 0.0), (0.45, -0.3)):
        for h in (12e-6, 20e-6, 40e-6):
            r = force_for_depth_tilted(h, 0.1, 0.3, moments=moments, sander=PAD, preston=KP,
                                       rectangle=rectangle)  # fmt: skip
            back = depth_for_force_tilted(r.contact.force, 0.1, 0.3, moments=moments,
                                          sander=PAD, preston=KP, rectangle=rectangle)  # fmt: skip
            assert back.depth == pytest.approx(h, rel=1e-9)
    for tilt in ((0.0, 0.0), (1e-3, 0.0), (5e-4, -1e-3)):
        r = force_for_depth_tilted(10e-6, 0.1, 1.0, tilt=tilt, sander=PAD, preston=KP,
                                   rectangle=rectangle)  # fmt: skip
        back = depth_for_force_tilted(r.contact.force, 0.1, 1.0, tilt=tilt, sander=PAD,
                                      preston=KP, rectangle=rectangle)  # fmt: skip
        assert back.depth == pytest.approx(10e-6, rel=1e-9)


def test_least_depth_at_fixed_moments() -> None:
    # below the least depth no force removes it; the force returned is on the rising branch
    forces = np.linspace(0.5 / PAD.pad_radius * 1.001, 200.0, 4000)
    depths = [
        depth_for_force_tilted(f, 0.1, moments=(0.5, 0.0), sander=PAD, preston=KP,
                               beyond_model="flag").depth
        for f in forces
    ]  # fmt: skip
    least = min(depths)
    with pytest.raises(ParameterOutOfRangeError, match="least average depth"):
        force_for_depth_tilted(least * 0.99, 0.1, moments=(0.5, 0.0), sander=PAD, preston=KP)
    r = force_for_depth_tilted(least * 1.2, 0.1, moments=(0.5, 0.0), sander=PAD, preston=KP,
                               beyond_model="flag")  # fmt: skip
    assert r.solutions == 2
    assert r.contact.force > forces[int(np.argmin(depths))]


def test_speed_models() -> None:
    with pytest.raises(ValueError, match="constant over the pad"):
        depth_for_force_tilted(30.0, 0.1, moments=(0.1, 0.0), sander=PAD, preston=KP,
                               speed_model=PadRotationSpeed(12.0))  # fmt: skip
    with pytest.raises(ValueError, match="one or the other"):
        depth_for_force_tilted(30.0, 0.1, moments=(0.1, 0.0), tilt=(0.0, 0.0), sander=PAD,
                               preston=KP)  # fmt: skip


# ----------------------------------------------------------------------- wrench input


def test_wrench_moved_to_the_pad_face() -> None:
    # a force applied at a known point of the face, measured at a sensor 80 mm above it
    sensor = np.array([0.0, 0.0, 0.08])
    face = np.zeros(3)
    for point, force in (
        (np.array([0.01, -0.02, 0.0]), np.array([1.5, -0.5, 30.0])),
        (np.array([-0.03, 0.0, 0.0]), np.array([0.0, 3.0, 12.0])),
    ):
        measured = np.cross(point - sensor, force)
        load = pad_load_from_wrench(force, measured, sensor_to_pad=face - sensor)
        expected = np.cross(point - face, force)
        assert load.force == force[2]
        assert (load.moment_x, load.moment_y) == pytest.approx(tuple(expected[:2]), abs=1e-14)
        # the centre of pressure of the resulting contact is the point of application
        c = contact_for_moments(load.force, load.moment_x, load.moment_y, sander=PAD)
        assert c.centre_of_pressure == pytest.approx(tuple(point[:2]), abs=1e-14)
    # the same wrench in a frame whose z points into the part
    f, m = np.array([1.0, 2.0, 30.0]), np.array([0.3, -0.2, 0.05])
    flipped = pad_load_from_wrench(f * [1, -1, -1], m * [1, -1, -1], z_into_part=True)
    direct = pad_load_from_wrench(f, m)
    assert flipped == pytest.approx(direct, abs=1e-15)
    with pytest.raises(ValueError, match="three numbers"):
        pad_load_from_wrench((1.0, 2.0), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="finite"):
        pad_load_from_wrench((1.0, 2.0, math.nan), (0.0, 0.0, 0.0))


# ----------------------------------------------------------------------- curved parts


def _grid_curved(
    d: float, a: float, b: float, k1: float, k2: float, n: int
) -> tuple[float, float, float]:
    """Force and moments per unit stiffness summed over a polar grid of springs."""
    x, y, area = _round_grid(SMALL.pad_radius, n)
    delta = np.maximum(d + a * x + b * y - 0.5 * (k2 * x * x + k1 * y * y), 0.0) * area
    return float(delta.sum()), float((delta * y).sum()), float(-(delta * x).sum())


@pytest.mark.parametrize(
    ("d", "a", "b", "k1", "k2"),
    [
        (2e-4, 0.0, 0.0, 2.0, 1.33),  # level, ellipse inside the pad
        (2e-4, 5e-3, -3e-3, 2.0, 1.33),  # the ellipse moved off centre, still inside
        (6e-4, 2e-2, 1e-2, 2.0, 1.33),  # moved onto the rim
        (-1e-4, 3e-2, 0.0, 5.0, 3.0),  # the pad centre out of contact
        (9e-4, 1e-2, -2e-2, 0.885, 0.59),  # the whole pad touches
    ],
)
def test_curved_integrals_match_a_spring_grid(
    d: float, a: float, b: float, k1: float, k2: float
) -> None:
    from teleosand.removal.tilt import _curved_contact

    c = _curved_contact(SMALL, d, a, b, k1, k2, "flag", "force", 0.0)
    coarse = _grid_curved(d, a, b, k1, k2, 300)
    fine = _grid_curved(d, a, b, k1, k2, 600)
    ref = [(4 * f - g) / 3 for f, g in zip(fine, coarse, strict=True)]
    s = SMALL.stiffness
    assert c.force == pytest.approx(s * ref[0], rel=1e-4)
    scale = s * ref[0] * SMALL.pad_radius
    assert c.moment_x == pytest.approx(s * ref[1], abs=1e-4 * scale)
    assert c.moment_y == pytest.approx(s * ref[2], abs=1e-4 * scale)


def test_ellipse_centre_is_the_peak() -> None:
    from teleosand.removal.tilt import ellipse_centre

    d, a, b, k1, k2 = 1e-4, 4e-3, -2e-3, 3.0, 1.2
    x0, y0, peak = ellipse_centre(d, a, b, k1, k2)
    res = optimize.minimize(
        lambda p: -(d + a * p[0] + b * p[1] - 0.5 * (k2 * p[0] ** 2 + k1 * p[1] ** 2)) * 1e6,
        np.zeros(2),
        method="BFGS",
        options={"gtol": 1e-12},
    )
    assert res.x == pytest.approx([x0, y0], abs=1e-8)
    assert -res.fun / 1e6 == pytest.approx(peak, rel=1e-9)


def test_curved_level_is_the_law() -> None:
    from teleosand.removal import contact_for_force, force_for_depth
    from teleosand.removal.tilt import contact_on_curved, depth_on_curved, force_on_curved

    for k1, k2, F in ((2.0, 1.33, 5.0), (0.885, 0.59, 26.0), (0.885, 0.59, 120.0)):
        c = contact_on_curved(F, k1, k2, sander=SMALL, beyond_model="flag")
        law = contact_for_force(F, k1, k2, sander=SMALL)
        assert c.offset == pytest.approx(law.offset, rel=1e-11)
        assert c.area == pytest.approx(law.area, rel=1e-10)
        assert c.compression == pytest.approx(law.compression, rel=1e-11)
        for heading in (0.0, 0.7, math.pi / 2):
            r = depth_on_curved(F, 0.1, k1, k2, heading, sander=SMALL, preston=KP,
                                beyond_model="flag")  # fmt: skip
            level = depth_for_force(F, 0.1, k1, k2, heading, sander=SMALL, preston=KP,
                                    beyond_model="flag")  # fmt: skip
            assert r.depth == pytest.approx(level.depth, rel=1e-10)
            assert r.width == pytest.approx(level.width, rel=1e-10)
    inverse = force_on_curved(10e-6, 0.1, 2.0, 1.33, 0.4, sander=SMALL, preston=KP)
    level_f = force_for_depth(10e-6, 0.1, 2.0, 1.33, 0.4, sander=SMALL, preston=KP)
    assert inverse.contact.force == pytest.approx(level_f.force, rel=1e-9)


@pytest.mark.parametrize(
    ("F", "mx", "my", "k1", "k2"),
    [(20.0, 0.05, -0.08, 2.0, 1.33), (30.0, -0.15, 0.1, 0.885, 0.59), (10.0, 0.1, 0.0, 5.0, 3.0)],
)
def test_curved_moments_match_the_direct_solve(
    F: float, mx: float, my: float, k1: float, k2: float
) -> None:
    from teleosand.removal.tilt import contact_on_curved

    c = contact_on_curved(F, k1, k2, moments=(mx, my), sander=SMALL, beyond_model="flag")
    assert c.force == pytest.approx(F, rel=1e-10)
    assert (c.moment_x, c.moment_y) == pytest.approx((mx, my), rel=1e-8, abs=1e-10)
    # the spring grid's energy minimum, with the part's curvature in the compression
    planes = []
    for n in (200, 400):
        x, y, area = _round_grid(SMALL.pad_radius, n)
        z = 0.5 * (k2 * x * x + k1 * y * y)
        planes.append(_grid_plane_curved(x, y, z, area, SMALL.stiffness, F, mx, my))
    ref = (4 * planes[1] - planes[0]) / 3
    R = SMALL.pad_radius
    got = np.array([c.offset, c.slope_x * R, c.slope_y * R])
    want = np.array([ref[0], ref[1] * R, ref[2] * R])
    assert np.max(np.abs(got - want)) <= 1e-4 * np.max(np.abs(want))


def _grid_plane_curved(
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    area: np.ndarray,
    s: float,
    F: float,
    mx: float,
    my: float,
) -> np.ndarray:
    target = np.array([F, -my, mx])
    basis = np.stack([np.ones_like(x), x, y])
    z0 = F / (s * area.sum())
    R = math.sqrt(area.sum() / math.pi)
    scale = np.array([z0, z0 / R, z0 / R])

    def parts(u: np.ndarray) -> np.ndarray:
        w = u * scale
        return w[0] + w[1] * x + w[2] * y - z

    def energy(u: np.ndarray) -> float:
        return float(0.5 * s * np.sum(area * np.maximum(parts(u), 0) ** 2) - target @ (u * scale))

    def gradient(u: np.ndarray) -> np.ndarray:
        p = s * np.maximum(parts(u), 0.0) * area
        return (basis @ p - target) * scale

    def hessian(u: np.ndarray) -> np.ndarray:
        w = s * area * (parts(u) > 0.0)
        return (basis * w) @ basis.T * np.outer(scale, scale)

    res = optimize.minimize(
        lambda u: energy(u) / (F * z0),
        np.array([1.0, 0.0, 0.0]),
        jac=lambda u: gradient(u) / (F * z0),
        hess=lambda u: hessian(u) / (F * z0),
        method="trust-exact",
        options={"gtol": 1e-13, "maxiter": 500},
    )
    return res.x * scale


def test_curved_width_against_a_grid_and_the_inverse() -> None:
    from teleosand.removal.tilt import contact_on_curved, depth_on_curved, force_on_curved

    c = contact_on_curved(15.0, 2.0, 1.33, tilt=(0.004, -0.01), sander=SMALL)
    x0, y0 = c.slope_x / c.k2, c.slope_y / c.k1
    assert math.hypot(x0, y0) > 0.005  # the ellipse is well off the pad centre
    assert c.lift_line is None
    n = 3001
    g = np.linspace(-SMALL.pad_radius, SMALL.pad_radius, n)
    xx, yy = np.meshgrid(g, g, indexing="ij")
    wet = c.pressure(xx, yy) > 0.0
    for heading in (0.0, 0.9, 2.0):
        r = depth_on_curved(15.0, 0.1, 2.0, 1.33, heading, tilt=(0.004, -0.01), sander=SMALL,
                            preston=KP)  # fmt: skip
        across = -math.sin(heading) * xx + math.cos(heading) * yy
        extent = across[wet].max() - across[wet].min()
        assert r.width == pytest.approx(extent, abs=2 * (g[1] - g[0]))
        back = force_on_curved(r.depth, 0.1, 2.0, 1.33, heading, tilt=(0.004, -0.01),
                               sander=SMALL, preston=KP)  # fmt: skip
        assert back.contact.force == pytest.approx(15.0, rel=1e-9)
    with pytest.raises(ParameterOutOfRangeError, match="doubly convex"):
        contact_on_curved(10.0, 2.0, 0.0, tilt=(0.0, 0.001), sander=SMALL)


@pytest.mark.parametrize(
    ("depth", "heading", "mx", "my", "k1", "k2"),
    [
        (10e-6, 1.2, 0.05, -0.03, 2.0, 1.33),  # the ellipse onto the rim
        (6e-6, 0.3, -0.08, 0.0, 5.0, 3.0),  # smaller ellipse, moment about the k2 axis
        (20e-6, 2.5, 0.02, 0.1, 0.885, 0.59),  # larger force, the whole pad nearly touches
    ],
)
def test_curved_inverse_at_fixed_moments_against_a_spring_grid(
    depth: float, heading: float, mx: float, my: float, k1: float, k2: float
) -> None:
    from teleosand.removal.tilt import depth_on_curved, force_on_curved

    r = force_on_curved(depth, 0.1, k1, k2, heading, moments=(mx, my), sander=SMALL,
                        preston=KP)  # fmt: skip
    F = r.contact.force
    assert r.solutions == 2
    # the spring grid's plane at that force and those moments, on the curved part
    planes = []
    for n in (200, 400):
        x, y, area = _round_grid(SMALL.pad_radius, n)
        z = 0.5 * (k2 * x * x + k1 * y * y)
        planes.append(_grid_plane_curved(x, y, z, area, SMALL.stiffness, F, mx, my))
    d, a, b = (4 * planes[1] - planes[0]) / 3
    # its contact's extent across the travel on a fine Cartesian grid, and Preston's depth
    R = SMALL.pad_radius
    g = np.linspace(-R, R, 4001)
    xx, yy = np.meshgrid(g, g, indexing="ij")
    wet = (d + a * xx + b * yy - 0.5 * (k2 * xx**2 + k1 * yy**2) > 0.0) & (xx**2 + yy**2 <= R * R)
    across = -math.sin(heading) * xx + math.cos(heading) * yy
    extent = across[wet].max() - across[wet].min() + (g[1] - g[0])
    want = KP * SMALL.eccentricity * SMALL.orbital_speed * F / (0.1 * extent)
    assert want == pytest.approx(depth, rel=2e-3)
    # the rising branch: a little more force removes more
    more = depth_on_curved(1.01 * F, 0.1, k1, k2, heading, moments=(mx, my), sander=SMALL,
                           preston=KP)  # fmt: skip
    assert more.depth > depth


def test_curved_inverse_refuses_a_depth_below_the_least_at_the_moments() -> None:
    from teleosand.removal.tilt import depth_on_curved, force_on_curved

    with pytest.raises(ParameterOutOfRangeError, match="least average depth") as err:
        force_on_curved(1e-7, 0.1, 2.0, 1.33, 1.2, moments=(0.05, -0.03), sander=SMALL,
                        preston=KP)  # fmt: skip
    least = float(str(err.value).split(">= ")[1].split(" m")[0])
    f_min = float(str(err.value).split("(at ")[1].split(" N")[0])
    # no force on a scan from the tipping force up removes less than the least depth
    tip = math.hypot(0.05, -0.03) / SMALL.pad_radius
    for f in tip * np.geomspace(1.001, 30.0, 40):
        r = depth_on_curved(float(f), 0.1, 2.0, 1.33, 1.2, moments=(0.05, -0.03), sander=SMALL,
                            preston=KP, beyond_model="flag")  # fmt: skip
        assert r.depth >= least * (1 - 1e-6)
    # and just above the least force the depth is on the rising branch
    r = force_on_curved(1.5 * least, 0.1, 2.0, 1.33, 1.2, moments=(0.05, -0.03), sander=SMALL,
                        preston=KP, beyond_model="flag")  # fmt: skip
    assert r.contact.force > f_min
