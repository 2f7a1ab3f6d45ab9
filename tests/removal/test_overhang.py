"""The pad over an edge of the part: the cut contact and the law against a brute-force grid.

``edgecheck`` sums the pressure of thesis eq. 3.19 over a fine grid of cells on the part of the
pad that is on the part; the law, given a force, must promise the depth and width the grid
finds, and the contact the grid's offset, area and compression.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import pytest

from teleosand.errors import InvalidParameterError, ParameterOutOfRangeError
from teleosand.removal import (
    Edge,
    Sander,
    contact_at_edge,
    contact_for_force,
    contact_for_force_at_edge,
    depth_for_force,
    depth_for_force_at_edge,
    force_for_depth,
    force_for_depth_at_edge,
    overhang_share,
)

try:  # tests/ may or may not become a package
    from . import edgecheck
except ImportError:
    import edgecheck

KP = 1.362e-9
PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
R = PAD.pad_radius
at_force = partial(depth_for_force_at_edge, sander=PAD, preston=KP, beyond_model="flag")
CELLS = 1500
RTOL = 2e-3  # the grid's error is about its spacing over the radius; the model's ~1e-9
HALF_PI = 0.5 * math.pi

# (name, k1, k2, heading, force): every convex contact case, cylinders both ways
SURFACES = [
    ("flat", 0.0, 0.0, HALF_PI, 18.5),
    ("unconstrained", 2.0, 1.33, HALF_PI, 18.5),
    ("unconstrained-along-k2", 2.0, 1.33, 0.0, 12.0),
    ("partial", 0.885, 0.59, HALF_PI, 26.0),
    ("partial-oblique", 3.0, 0.5, 0.7, 20.0),
    ("full", 0.885, 0.59, 1.1, 60.0),
    ("cylinder-across", 4.0, 0.0, HALF_PI, 18.5),
    ("cylinder-along", 4.0, 0.0, 0.0, 18.5),
]
# edge distance in pad radii, and the normal against travel: an end met head on, or askew
EDGES = [(0.8, 0.0), (0.4, 0.0), (0.0, 0.0), (-0.4, 0.0), (0.3, 0.6)]


@pytest.mark.parametrize(("name", "k1", "k2", "heading", "force"), SURFACES)
@pytest.mark.parametrize(("distance", "skew"), EDGES)
def test_law_at_edge_matches_brute_force_grid(
    name: str, k1: float, k2: float, heading: float, force: float, distance: float, skew: float
) -> None:
    edge = Edge(distance * R, heading + skew)
    grid = edgecheck.EdgeGrid(k1, k2, heading, edge.distance, edge.angle, sander=PAD, cells=CELLS)
    ref = grid.at_force(force, 0.1, KP)
    law = at_force(force, 0.1, k1, k2, heading, edge)
    contact = contact_for_force_at_edge(force, k1, k2, edge, sander=PAD)
    where = f"{name} edge={distance}R skew={skew}"
    assert law.depth == pytest.approx(ref.depth, rel=RTOL), where
    assert law.width == pytest.approx(ref.width, abs=2.0 * grid.h), where
    assert law.compression == pytest.approx(ref.compression, rel=RTOL), where
    assert contact.offset == pytest.approx(ref.offset, rel=RTOL, abs=1e-9), where
    assert contact.area == pytest.approx(ref.area, rel=RTOL), where


@pytest.mark.parametrize(
    ("k1", "k2"), [(3.0, -2.0), (-1.0, -2.5), (0.0, -3.0)], ids=["saddle", "concave", "concave-cyl"]
)
@pytest.mark.parametrize("distance", [0.5, 0.0, -0.5])
def test_non_convex_contact_at_edge_matches_brute_force_grid(
    k1: float, k2: float, distance: float
) -> None:
    """The simulator's part of the model, force to offset, holds on every surface."""
    edge = Edge(distance * R, 0.4)
    grid = edgecheck.EdgeGrid(k1, k2, 0.0, edge.distance, edge.angle, sander=PAD, cells=CELLS)
    ref = grid.at_force(15.0, 0.1, KP)
    contact = contact_for_force_at_edge(15.0, k1, k2, edge, sander=PAD)
    assert contact.force == pytest.approx(15.0, rel=1e-12)
    assert contact.offset == pytest.approx(ref.offset, rel=RTOL, abs=2e-3 * abs(k2) * R * R)
    assert contact.compression == pytest.approx(ref.compression, rel=RTOL)
    assert contact.area == pytest.approx(ref.area, rel=RTOL)


def test_flat_pad_cut_by_a_diameter_carries_the_force_on_half_its_area() -> None:
    full = contact_for_force(18.5, 0.0, 0.0, sander=PAD)
    half = contact_for_force_at_edge(18.5, 0.0, 0.0, Edge(0.0, 0.3), sander=PAD)
    assert half.area == pytest.approx(0.5 * math.pi * R * R, rel=1e-13)
    assert half.offset == pytest.approx(2.0 * full.offset, rel=1e-13)


@pytest.mark.parametrize(("name", "k1", "k2", "heading", "force"), SURFACES)
def test_edge_beyond_the_pad_gives_the_uncut_law(
    name: str, k1: float, k2: float, heading: float, force: float
) -> None:
    uncut = depth_for_force(force, 0.1, k1, k2, heading, sander=PAD, preston=KP)
    assert at_force(force, 0.1, k1, k2, heading, Edge(R, heading)) == uncut
    # and the cut model tends to it as the edge reaches the rim
    near = at_force(force, 0.1, k1, k2, heading, Edge(R * (1.0 - 1e-10), heading))
    assert near.depth == pytest.approx(uncut.depth, rel=1e-8)
    assert near.width == pytest.approx(uncut.width, rel=1e-8)


@pytest.mark.parametrize(("name", "k1", "k2", "heading", "force"), SURFACES)
@pytest.mark.parametrize(("distance", "skew"), EDGES)
def test_force_for_depth_at_edge_inverts_depth_for_force(
    name: str, k1: float, k2: float, heading: float, force: float, distance: float, skew: float
) -> None:
    edge = Edge(distance * R, heading + skew)
    depth = at_force(force, 0.1, k1, k2, heading, edge).depth
    back = force_for_depth_at_edge(
        depth, 0.1, k1, k2, heading, edge, sander=PAD, preston=KP, beyond_model="flag"
    )
    assert back.force == pytest.approx(force, rel=1e-9)


def test_more_overhang_needs_a_different_force_and_more_depth_needs_more() -> None:
    forces = []
    for distance in np.linspace(R, -0.6 * R, 17):
        edge = Edge(float(distance), HALF_PI)
        r = [
            force_for_depth_at_edge(h, 0.1, 2.0, 1.33, HALF_PI, edge, sander=PAD, preston=KP).force
            for h in (2e-6, 4e-6, 6e-6)
        ]
        assert r[0] < r[1] < r[2]
        forces.append(r[1])
    assert all(np.isfinite(forces))
    assert min(forces) > 0.0


def test_overhang_share_of_the_thesis() -> None:
    assert overhang_share(R, R) == 0.0
    assert overhang_share(0.4 * R, R) == 0.3
    assert overhang_share(-R, R) == 1.0
    assert overhang_share(-5 * R, R) == 1.0


def test_law_at_edge_refuses_what_it_does_not_model() -> None:
    with pytest.raises(InvalidParameterError, match="k2"):
        force_for_depth_at_edge(5e-6, 0.1, 3.0, -2.0, 0.0, Edge(0.0), sander=PAD, preston=KP)
    with pytest.raises(ParameterOutOfRangeError, match=r"edge\.distance"):
        force_for_depth_at_edge(5e-6, 0.1, 0.0, 0.0, 0.0, Edge(-R), sander=PAD, preston=KP)
    with pytest.raises(ParameterOutOfRangeError, match=r"edge\.distance"):
        contact_for_force_at_edge(5.0, 0.0, 0.0, Edge(-1.01 * R), sander=PAD)
    with pytest.raises(InvalidParameterError, match="edge"):
        contact_at_edge(1e-4, 0.0, 0.0, 0.01, sander=PAD)  # type: ignore[arg-type]
    # a pad wholly off the part carries nothing
    assert contact_at_edge(1e-4, 0.0, 0.0, Edge(-R), sander=PAD).force == 0.0
    # beyond the pad model's bound: refused unless flagged
    big = force_for_depth(20e-6, 0.1, 0.0, 0.0, sander=PAD, preston=KP).force
    with pytest.raises(InvalidParameterError, match="compress"):
        depth_for_force_at_edge(
            50 * big, 0.1, 0.0, 0.0, 0.0, Edge(-0.5 * R), sander=PAD, preston=KP
        )


@pytest.mark.parametrize(("name", "k1", "k2", "heading", "force"), SURFACES)
def test_the_law_is_continuous_as_the_pad_leaves_the_part(
    name: str, k1: float, k2: float, heading: float, force: float
) -> None:
    """No jump where the edge meets the pressure region's boundary or the rim."""
    distances = np.linspace(1.05 * R, -0.5 * R, 311)
    depth = 4e-6
    forces = np.array([
        force_for_depth_at_edge(depth, 0.1, k1, k2, heading, Edge(float(e), heading),
                                sander=PAD, preston=KP, beyond_model="flag").force
        for e in distances
    ])  # fmt: skip
    steps = np.abs(np.diff(forces)) / forces[:-1]
    assert steps.max() < 0.02, name  # 0.5 % of R a step: smooth changes only
    assert np.all(np.isfinite(forces))
