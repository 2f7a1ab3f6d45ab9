"""A pad that hangs over an edge of the part: the contact cut by the edge, and the law there.

The part ends at a straight edge (the end of a part, across its length). Points of the pad
beyond the edge press on nothing; the rest presses as everywhere else, ``p = s max(0, d - q)``
with ``q`` the part's quadric (thesis eqs. 3.17-3.19). The pad is rigid on a linear-elastic
layer, so for a given force the offset ``d`` rises as part of the pad leaves the part: the
pressure redistributes over what is left. The removal law keeps its form (eq. 3.15): the
average depth over the removal width is ``k_p v f / (w v_l)``, ``w`` the width of the *cut*
contact region perpendicular to travel.

What is modelled:

- the edge is one straight line at signed distance ``distance`` from the pad centre (positive
  while the centre is on the part) with outward normal at ``angle`` from the k2 principal
  direction; an end of the part crossed by a pass along its length has its normal along
  travel, ``angle = heading``;
- the quadric of the pad centre stands for the surface under the whole pad, as everywhere in
  the package, and the edge itself is sharp (no rounding, no chamfer); the part beyond it
  neither presses nor is sanded;
- the contact force, the contact area and the offset for a force hold on every surface shape;
  the removal width, and hence the law, on convex parts and cylinders (``k2 >= 0``): there the
  cut contact is convex. On saddles and concave parts the contact can split into lobes, and a
  cut lobe's projection is not measured: the law refuses ``k2 < 0`` where the pad overhangs.
- the abrasive speed is uniform over the pad (the thesis's ``E omega_m``, or any speed model
  that does not vary over the pad).

Where the edge does not reach the pad (``distance >= R``) every function here gives the
result of :mod:`.contact` and :mod:`.law` exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..checks import curvature_pair, finite, non_negative
from ..errors import InvalidParameterError, ParameterOutOfRangeError
from . import _kernels, _overhang
from .contact import Contact, ContactCase
from .law import LawResult, depth_for_force, force_for_depth
from .sander import Preston, Sander
from .speed import OrbitSpeed, SpeedModel
from .validity import BeyondModel, check_beyond_model, within_model

__all__ = [
    "Edge",
    "contact_at_edge",
    "contact_for_force_at_edge",
    "depth_for_force_at_edge",
    "force_for_depth_at_edge",
    "max_force_at_edge",
    "overhang_share",
]

_DEFAULT_SPEED = OrbitSpeed()


@dataclass(frozen=True, slots=True)
class Edge:
    """A straight edge of the part near the pad, in the pad's frame.

    Parameters
    ----------
    distance : float
        Signed distance from the pad centre to the edge, m: positive while the centre is on
        the part, ``>= R`` where the edge does not reach the pad.
    angle : float
        Angle from the k2 principal direction to the edge's outward normal, rad. For an end
        of the part met by a pass along it, this is the heading of travel.

    Examples
    --------
    >>> e = Edge(0.01, 1.5708)
    >>> e.distance, e.angle
    (0.01, 1.5708)
    """

    distance: float
    angle: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "distance", float(finite("edge.distance", self.distance, "m")))
        object.__setattr__(self, "angle", float(finite("edge.angle", self.angle, "rad")))


def overhang_share(distance: float, pad_radius: float) -> float:
    """Share of the pad's diameter beyond the edge, 0 (on the part) to 1 (off it).

    The thesis lets 30 % of the sander hang over the ends of the part (ch. 5): a share of
    0.3, the pad centre ``0.4 R`` inside the end.

    Examples
    --------
    >>> overhang_share(0.4 * 0.0285, 0.0285)
    0.3
    """
    share = (pad_radius - distance) / (2.0 * pad_radius)
    return round(min(1.0, max(0.0, share)), 15)


def _scalars(k1: float, k2: float, edge: Edge) -> tuple[float, float, Edge]:
    if not isinstance(edge, Edge):
        raise InvalidParameterError("edge", edge, "an Edge")
    c1, c2 = curvature_pair(k1, k2)
    return float(c1), float(c2), edge


def contact_at_edge(offset: float, k1: float, k2: float, edge: Edge, *, sander: Sander) -> Contact:
    """The contact at centre offset ``offset`` (m) of a pad cut by ``edge``.

    ``compression`` is the largest compression over the part of the pad on the part; the
    case is that of the uncut contact at the same offset.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> c = contact_at_edge(1e-4, 0.0, 0.0, Edge(0.0), sander=pad)  # half the pad on the part
    >>> round(c.force / (pad.stiffness * 1e-4 * 3.141592653589793 * 0.0285**2), 12)
    0.5
    """
    d = float(finite("offset", offset, "m"))
    c1, c2, e = _scalars(k1, k2, edge)
    R, s = sander.pad_radius, sander.stiffness
    force, area = _overhang.force_and_area(d, c1, c2, R, s, e.angle, e.distance)
    base = _overhang.min_height(c1, c2, R, e.angle, e.distance)
    return Contact(
        force=force,
        offset=max(d, base),
        compression=max(0.0, d - base),
        area=area,
        case=ContactCase(_kernels.classify(d, c1, c2, R)),
        k1=c1,
        k2=c2,
    )


def contact_for_force_at_edge(
    force: float, k1: float, k2: float, edge: Edge, *, sander: Sander
) -> Contact:
    """The contact of a pad cut by ``edge`` that carries ``force`` (N).

    A positive force needs some pad on the part (``edge.distance > -R``).

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> on = contact_for_force_at_edge(18.5, 0.0, 0.0, Edge(1.0), sander=pad)
    >>> half = contact_for_force_at_edge(18.5, 0.0, 0.0, Edge(0.0), sander=pad)
    >>> round(half.offset / on.offset, 12)  # half the area carries the force
    2.0
    """
    f = float(non_negative("force", force, "N"))
    c1, c2, e = _scalars(k1, k2, edge)
    R = sander.pad_radius
    if f > 0.0 and e.distance <= -R:
        raise ParameterOutOfRangeError(
            "edge.distance", e.distance, f"> -{R:g} m (some of the pad on the part) for a force"
        )
    d = _overhang.offset_for_force(f, c1, c2, R, sander.stiffness, e.angle, e.distance)
    return contact_at_edge(d, c1, c2, e, sander=sander)


def max_force_at_edge(k1: float, k2: float, edge: Edge, sander: Sander) -> float:
    """Largest force (N) whose cut contact stays within ``sander.max_compression``.

    The counterpart at an edge of :func:`~teleosand.removal.max_force_within_model`: less of
    the pad carries the force, so the bound falls as the pad leaves the part.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> on, half = (max_force_at_edge(0.0, 0.0, Edge(e), pad) for e in (1.0, 0.0))
    >>> round(half / on, 12)
    0.5
    """
    c1, c2, e = _scalars(k1, k2, edge)
    R = sander.pad_radius
    d = sander.max_compression + _overhang.min_height(c1, c2, R, e.angle, e.distance)
    return _overhang.force_and_area(d, c1, c2, R, sander.stiffness, e.angle, e.distance)[0]


def _check_law(k2: float, edge: Edge, sander: Sander, speed_model: SpeedModel) -> None:
    if k2 < 0.0:
        raise InvalidParameterError(
            "k2",
            k2,
            ">= 0 where the pad hangs over an edge (the removal width of a cut contact is "
            "modelled on convex parts and cylinders only)",
        )
    if edge.distance <= -sander.pad_radius:
        raise ParameterOutOfRangeError(
            "edge.distance",
            edge.distance,
            f"> -{sander.pad_radius:g} m (some of the pad on the part)",
        )
    if not isinstance(speed_model, SpeedModel):
        raise InvalidParameterError("speed_model", speed_model, "a SpeedModel")
    if speed_model.varies_over_pad:
        raise InvalidParameterError(
            "speed_model", speed_model, "a speed model uniform over the pad at an edge"
        )


def _result(
    force: float, depth: float, d: float, k1: float, k2: float, heading: float, edge: Edge,
    sander: Sander, beyond_model: BeyondModel, given: str,
) -> LawResult:  # fmt: skip
    R = sander.pad_radius
    width = _overhang.convex_width(d, k1, k2, R, heading, edge.angle, edge.distance)
    comp = max(0.0, d - _overhang.min_height(k1, k2, R, edge.angle, edge.distance))
    ok = within_model(
        comp,
        depth if given == "depth" else force,
        sander=sander,
        name=given,
        beyond_model=beyond_model,
        unit="m" if given == "depth" else "N",
    )
    return LawResult(
        force=force,
        depth=depth,
        compression=comp,
        width=width,
        case=ContactCase(_kernels.classify(d, k1, k2, R)),
        solutions=1,
        within_model=bool(ok),
    )


def _law_inputs(
    value: float, name: str, unit: str, speed: float, heading: float, k2: float, edge: Edge,
    sander: Sander, preston: Preston | float, speed_model: SpeedModel, beyond_model: BeyondModel,
) -> tuple[float, float, float, float, float, BeyondModel]:  # fmt: skip
    """The checked scalars of the law at an edge: (value, travel speed, heading, Preston
    coefficient, abrasive speed, what to do beyond the pad model)."""
    _check_law(k2, edge, sander, speed_model)
    beyond = check_beyond_model(beyond_model)
    x = float(non_negative(name, value, unit))
    v_l = float(non_negative("speed", speed, "m/s"))
    psi = float(finite("heading", heading, "rad"))
    kp = preston.coefficient if isinstance(preston, Preston) else Preston(preston).coefficient
    return x, v_l, psi, kp, float(speed_model.mean_speed(sander, v_l)), beyond


def force_for_depth_at_edge(
    depth: float,
    speed: float,
    k1: float,
    k2: float,
    heading: float,
    edge: Edge,
    *,
    sander: Sander,
    preston: Preston | float,
    speed_model: SpeedModel = _DEFAULT_SPEED,
    beyond_model: BeyondModel = "raise",
) -> LawResult:
    """Contact force that removes average depth ``depth`` (m) in one pass over an edge.

    Parameters
    ----------
    depth, speed, k1, k2, heading
        As in :func:`~teleosand.removal.force_for_depth` (m, m/s, 1/m, rad); scalars.
    edge : Edge
        The part's edge in the pad's frame; some of the pad must be on the part.
    sander, preston, speed_model, beyond_model
        As in :func:`~teleosand.removal.force_for_depth`; the width is the exact width of
        the cut contact, and the speed model must be uniform over the pad.

    Returns
    -------
    LawResult
        ``width`` is that of the cut contact; ``compression`` its largest compression.

    Notes
    -----
    The depth is eq. 3.15 with the cut contact's force and width; the ratio ``f / w`` rises
    with the offset on convex parts, and its root is bracketed and refined to about 1e-14
    relative. With ``edge.distance >= R`` this is :func:`~teleosand.removal.force_for_depth`.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> on = force_for_depth_at_edge(10e-6, 0.1, 0.0, 0.0, 1.5708, Edge(1.0, 1.5708),
    ...                              sander=pad, preston=1.362e-9)
    >>> over = force_for_depth_at_edge(10e-6, 0.1, 0.0, 0.0, 1.5708, Edge(0.0, 1.5708),
    ...                                sander=pad, preston=1.362e-9)
    >>> round(on.force, 3), round(over.force, 3)  # flat: same width, half the area
    (25.441, 25.441)
    """
    c1, c2, e = _scalars(k1, k2, edge)
    if e.distance >= sander.pad_radius:
        return force_for_depth(
            depth, speed, c1, c2, heading, sander=sander, preston=preston,
            speed_model=speed_model, beyond_model=beyond_model,
        )  # fmt: skip
    h, v_l, psi, kp, v, beyond = _law_inputs(
        depth, "depth", "m", speed, heading, c2, e, sander, preston, speed_model, beyond_model
    )
    g = h * v_l / (kp * v)
    R, s = sander.pad_radius, sander.stiffness
    d = _overhang.offset_for_ratio(g, c1, c2, R, s, psi, e.angle, e.distance)
    force = _overhang.force_and_area(d, c1, c2, R, s, e.angle, e.distance)[0] if g > 0.0 else 0.0
    return _result(force, h, d, c1, c2, psi, e, sander, beyond, "depth")


def depth_for_force_at_edge(
    force: float,
    speed: float,
    k1: float,
    k2: float,
    heading: float,
    edge: Edge,
    *,
    sander: Sander,
    preston: Preston | float,
    speed_model: SpeedModel = _DEFAULT_SPEED,
    beyond_model: BeyondModel = "raise",
) -> LawResult:
    """Average depth one pass at ``speed`` removes with contact force ``force`` over an edge.

    The parameters are those of :func:`force_for_depth_at_edge`, with ``force`` (N, >= 0) in
    place of ``depth``. A stationary pad with a positive force removes without bound (inf).

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> on = depth_for_force_at_edge(18.5, 0.1, 2.0, 1.33, 1.5708, Edge(1.0, 1.5708),
    ...                              sander=pad, preston=1.362e-9)
    >>> over = depth_for_force_at_edge(18.5, 0.1, 2.0, 1.33, 1.5708, Edge(0.0, 1.5708),
    ...                                sander=pad, preston=1.362e-9)
    >>> round(on.depth * 1e6, 2), round(over.depth * 1e6, 2)  # um: the contact widens
    (8.92, 7.5)
    """
    c1, c2, e = _scalars(k1, k2, edge)
    if e.distance >= sander.pad_radius:
        return depth_for_force(
            force, speed, c1, c2, heading, sander=sander, preston=preston,
            speed_model=speed_model, beyond_model=beyond_model,
        )  # fmt: skip
    f, v_l, psi, kp, v, beyond = _law_inputs(
        force, "force", "N", speed, heading, c2, e, sander, preston, speed_model, beyond_model
    )
    R, s = sander.pad_radius, sander.stiffness
    d = _overhang.offset_for_force(f, c1, c2, R, s, e.angle, e.distance)
    w = _overhang.convex_width(d, c1, c2, R, psi, e.angle, e.distance)
    removal = kp * v * f / w if w > 0.0 and f > 0.0 else 0.0
    depth = 0.0 if removal <= 0.0 else (math.inf if v_l == 0.0 else removal / v_l)
    return _result(f, depth, d, c1, c2, psi, e, sander, beyond, "force")
