"""Invariants of the law, searched by hypothesis over every surface shape and heading."""

from __future__ import annotations

import math
from functools import partial

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from teleosand.checks import curvature_pair
from teleosand.removal import ContactCase, Sander, _kernels, depth_for_force, force_for_depth

# These tests check the model's mathematics over its whole domain, within the pad model's
# compression bound or beyond it (tests/removal/test_validity.py checks the bound): flag
# results beyond it, never refuse them.
force_for_depth = partial(force_for_depth, beyond_model="flag")
depth_for_force = partial(depth_for_force, beyond_model="flag")

PADS = [Sander(0.0285, 0.0047, 350.0, 672e3, 0.009), Sander(0.044, 0.0047, 350.0, 672e3, 0.009)]
KP = 1.362e-9

curvature = st.one_of(
    st.floats(-20.0, 20.0),
    st.floats(0.01, 20.0).map(lambda k: k),
    st.floats(-20.0, -0.01),
    st.just(0.0),
)
curvatures = st.tuples(curvature, curvature).map(lambda ks: (max(ks), min(ks)))
depths = st.floats(1e-6, 20e-6)
speeds = st.floats(0.01, 0.3)
headings = st.floats(0.0, 2 * math.pi)
pads = st.sampled_from(PADS)


@settings(max_examples=400, deadline=None)
@given(depths, speeds, curvatures, headings, pads)
def test_inverse_round_trips(
    h: float, v: float, ks: tuple[float, float], phi: float, pad: Sander
) -> None:
    k1, k2 = ks
    r = force_for_depth(h, v, k1, k2, phi, sander=pad, preston=KP)
    back = depth_for_force(r.force, v, k1, k2, phi, sander=pad, preston=KP)
    assert abs(back.depth - h) <= 1e-10 * h
    assert back.case == r.case
    assert r.force > 0
    assert r.width > 0
    assert r.compression > 0


@settings(max_examples=200, deadline=None)
@given(depths, speeds, curvatures, headings, pads)
def test_heading_plus_pi_is_the_same(
    h: float, v: float, ks: tuple[float, float], phi: float, pad: Sander
) -> None:
    a = force_for_depth(h, v, *ks, phi, sander=pad, preston=KP)
    b = force_for_depth(h, v, *ks, phi + math.pi, sander=pad, preston=KP)
    assert abs(a.force - b.force) <= 1e-10 * a.force
    assert a.case == b.case


def _one_region(h: float, v: float, k1: float, k2: float, phi: float, pad: Sander) -> bool:
    """Whether the law's contact for depth ``h`` is one region above every split contact:
    convex parts and cylinders always; a saddle or concave part once the offset is above the
    range where the contact can split (there the depth rises with the force)."""
    if k2 >= 0.0:
        return True
    R = pad.pad_radius
    c1, c2 = (float(k) for k in curvature_pair(k1, k2))
    f = force_for_depth(h, v, k1, k2, phi, sander=pad, preston=KP).force
    return _kernels.offset_for_force(f, c1, c2, R, pad.stiffness) > _kernels.split_end(c1, c2, R)


@settings(max_examples=300, deadline=None)
@given(depths, depths, speeds, speeds, curvatures, headings, pads)
def test_force_increases_with_depth_and_speed(
    h1: float, h2: float, v1: float, v2: float, ks: tuple[float, float], phi: float, pad: Sander
) -> None:
    """Where the contact is one region: a deeper target or a faster pass needs more force."""
    lo_h, hi_h = sorted((h1, h2))
    lo_v, hi_v = sorted((v1, v2))
    if not _one_region(lo_h, lo_v, *ks, phi, pad):
        return
    f = [
        force_for_depth(h, v, *ks, phi, sander=pad, preston=KP).force
        for h, v in ((lo_h, lo_v), (hi_h, lo_v), (lo_h, hi_v))
    ]
    if hi_h > lo_h * (1 + 1e-9):
        assert f[1] > f[0]
    if hi_v > lo_v * (1 + 1e-9):
        assert f[2] > f[0]


@settings(max_examples=300, deadline=None)
@given(depths, depths, speeds, curvatures, headings, pads)
def test_smallest_force_never_falls_with_depth(
    h1: float, h2: float, v: float, ks: tuple[float, float], phi: float, pad: Sander
) -> None:
    """Everywhere, split contact included: the smallest force for a deeper target is not
    smaller (a smaller force for it would have crossed the shallower target first)."""
    lo_h, hi_h = sorted((h1, h2))
    a = force_for_depth(lo_h, v, *ks, phi, sander=pad, preston=KP)
    b = force_for_depth(hi_h, v, *ks, phi, sander=pad, preston=KP)
    assert b.force >= a.force * (1 - 1e-12)
    if ks[1] >= 0.0:
        assert a.solutions == b.solutions == 1


def test_one_region_filter_is_not_vacuous() -> None:
    """Saddles and concave parts do enter the monotonicity test above, and the example saddle
    at a split-contact depth does not."""
    assert _one_region(10e-6, 0.1, 2.0, -0.5, 0.3, PADS[0])
    assert _one_region(20e-6, 0.1, -1.0, -2.0, 0.3, PADS[1])
    assert not _one_region(2.2e-6, 0.2499, 5.392, -0.654, 1.340, PADS[1])


@settings(max_examples=200, deadline=None)
# Forces of 0 or at least a picoNewton: subnormal forces underflow to zero depth, as they should.
@given(st.one_of(st.just(0.0), st.floats(1e-12, 500.0)), speeds, curvatures, headings, pads)
def test_depth_is_non_negative_and_finite(
    f: float, v: float, ks: tuple[float, float], phi: float, pad: Sander
) -> None:
    r = depth_for_force(f, v, *ks, phi, sander=pad, preston=KP)
    assert r.depth >= 0.0
    assert math.isfinite(r.depth)
    assert (r.depth > 0.0) == (f > 0.0)


def _boundary_depths(k1: float, k2: float, phi: float, v: float, pad: Sander) -> list[float]:
    """Depths at which the contact case changes, found from the force-to-offset kernel."""
    R, s = pad.pad_radius, pad.stiffness
    k1, k2 = (float(k) for k in curvature_pair(k1, k2))  # the law's view of tiny curvatures
    out = []
    for d in (k2 * R * R / 2 if k2 > 0 else None, max(0.0, k1) * R * R / 2):
        if d is None or d <= _kernels.min_offset(k2, R):
            continue
        f, _ = _kernels.force_and_area(d, k1, k2, R, s)
        out.append(depth_for_force(f, v, k1, k2, phi, sander=pad, preston=KP).depth)
    return out


@settings(max_examples=200, deadline=None)
@given(curvatures, headings, speeds, pads)
def test_force_is_continuous_across_case_boundaries(
    ks: tuple[float, float], phi: float, v: float, pad: Sander
) -> None:
    k1, k2 = ks
    for h in _boundary_depths(k1, k2, phi, v, pad):
        below = force_for_depth(h * (1 - 1e-12), v, k1, k2, phi, sander=pad, preston=KP)
        above = force_for_depth(h * (1 + 1e-12), v, k1, k2, phi, sander=pad, preston=KP)
        assert abs(above.force - below.force) <= 1e-9 * below.force


def test_case_boundaries_are_visited() -> None:
    """The continuity test above is not vacuous: the cases on either side differ."""
    pad = PADS[0]
    h = _boundary_depths(1.328, 0.855, math.pi / 2, 0.1, pad)
    cases = {
        force_for_depth(x * f, 0.1, 1.328, 0.855, sander=pad, preston=KP).case
        for x in h
        for f in (1 - 1e-9, 1 + 1e-9)
    }
    assert cases == {
        ContactCase.UNCONSTRAINED,
        ContactCase.PARTIALLY_CONSTRAINED,
        ContactCase.FULLY_CONSTRAINED,
    }


def test_arrays_match_scalars() -> None:
    rng = np.random.default_rng(5)
    n = 500
    k = np.sort(rng.uniform(-10, 10, (n, 2)), axis=1)[:, ::-1]
    h, v, phi = rng.uniform(1e-6, 2e-5, n), rng.uniform(0.01, 0.3, n), rng.uniform(0, 7, n)
    pad = PADS[0]
    batch = force_for_depth(h, v, k[:, 0], k[:, 1], phi, sander=pad, preston=KP)
    for i in range(0, n, 17):
        one = force_for_depth(
            float(h[i]),
            float(v[i]),
            float(k[i, 0]),
            float(k[i, 1]),
            float(phi[i]),
            sander=pad,
            preston=KP,
        )
        assert batch.force[i] == one.force
        assert batch.case[i] == one.case
    back = depth_for_force(batch.force, v, k[:, 0], k[:, 1], phi, sander=pad, preston=KP)
    np.testing.assert_allclose(back.depth, h, rtol=1e-10)
