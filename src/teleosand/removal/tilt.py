"""A rigid pad under a force and two moments: the tilted pressure plane and its lift-off.

The level law (:mod:`.law`) holds the pad parallel to the part. A pad pressed with moments
about its face centre, or held tilted, compresses its springs (the Winkler bed of eq. 3.18)
along a plane instead (thesis sec. 8.2.8 names other tools and loads as future work)::

    delta(x, y) = d + a x + b y,        p = s * max(delta, 0)   over the pad face

with ``s`` the pad stiffness. Where the plane would pull, the pad lifts: the contact region
is the part of the face where ``delta > 0``, a disk or a rectangle cut by a line.

Conventions
-----------
Right-handed pad frame at the centre of the pad face: x and y in the face (on curved parts x
along the k2 principal direction, as in :mod:`.contact`), **z out of the part into the
tool**. The moments are those of the contact pressure *on the pad* about the face centre,
the part's push on the tool as a force-torque sensor at the face would read it::

    F = int p dA,    M_x = int y p dA,    M_y = -int x p dA

so the centre of pressure is ``(-M_y / F, M_x / F)``. A tilt is the pad's rotation relative
to the part's tangent plane, ``tilt_x`` about x and ``tilt_y`` about y (right-handed): the
slopes are ``a = tan(tilt_y)``, ``b = -tan(tilt_x)`` (exact for a tilt about one axis, first
order for both; the face is taken as its projection, an error of order tilt^2). A tilted pad
feels the moment that turns it back: ``tilt_x > 0`` gives ``M_x < 0``.

The pad's face is round (the sander's ``pad_radius``) or, with ``rectangle=(length, width)``,
a rectangle ``length`` along x by ``width`` along y; the sander still gives the stiffness
and the compression bound. :class:`PadFace` is that description.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq, minimize_scalar

from ..checks import FloatOrArray, non_negative, positive, scalar
from ..errors import InvalidParameterError, ParameterOutOfRangeError, SolverError
from . import _tilt_kernels as _k
from .law import _preston
from .sander import Preston, Sander
from .speed import OrbitSpeed, SpeedModel
from .validity import BeyondModel, check_beyond_model, within_model

__all__ = [
    "PadFace",
    "PadLoad",
    "TiltedContact",
    "TiltedRemoval",
    "contact_for_moments",
    "contact_for_tilt",
    "contact_on_curved",
    "depth_for_force_tilted",
    "depth_on_curved",
    "depth_profile",
    "ellipse_centre",
    "force_for_depth_tilted",
    "force_on_curved",
    "pad_load_from_wrench",
    "slopes_for_tilt",
    "tipping_force",
]

_DEFAULT_SPEED = OrbitSpeed()
_new_tuple = tuple.__new__
# Share of a rectangular face's half-extent from its edge inside which a sliver of contact
# may not resolve (Newton's steps stall at the rounding floor within about 5e-4).
_EDGE_MARGIN = 1e-3


class PadFace(NamedTuple):
    """The pad face the tilted contact is computed on.

    Attributes
    ----------
    kind : {"round", "rectangle"}
    length : float
        Extent along x, m (the diameter of a round face).
    width : float
        Extent along y, m (the diameter of a round face).
    """

    kind: Literal["round", "rectangle"]
    length: float
    width: float

    @property
    def area(self) -> float:
        """Face area, m^2."""
        return _k.pad_area(self._code, *self._dims)

    @property
    def _code(self) -> int:
        return _k.ROUND if self.kind == "round" else _k.RECTANGLE

    @property
    def _dims(self) -> tuple[float, float]:
        if self.kind == "round":
            return 0.5 * self.length, 0.0
        return self.length, self.width


def _face(sander: Sander, rectangle: Sequence[float] | None) -> PadFace:
    if not isinstance(sander, Sander):
        raise InvalidParameterError("sander", sander, "a Sander")
    if rectangle is None:
        return _round_face(sander.pad_radius)
    try:
        length, width = rectangle
    except (TypeError, ValueError):
        raise InvalidParameterError(
            "rectangle", rectangle, "None (a round pad) or (length, width) in m"
        ) from None
    try:
        return _rectangle_face(length, width)
    except TypeError:  # not hashable: checked without the cache
        return _rectangle_face.__wrapped__(length, width)


@functools.lru_cache(maxsize=16)
def _round_face(radius: float) -> PadFace:
    return PadFace("round", 2.0 * radius, 2.0 * radius)


@functools.lru_cache(maxsize=64)
def _rectangle_face(length: Any, width: Any) -> PadFace:
    return PadFace(
        "rectangle",
        positive("rectangle length", length, "m"),
        positive("rectangle width", width, "m"),
    )


class TiltedContact(NamedTuple):
    """The contact of a rigid pad pressed by a force and two moments (or held tilted).

    Attributes
    ----------
    force : float
        Contact force, N.
    moment_x, moment_y : float
        Moments of the contact pressure on the pad about the face centre, N m.
    offset : float
        Compression ``d`` at the face centre, m (negative where the centre has lifted).
    slope_x, slope_y : float
        Slopes ``a``, ``b`` of the compression plane ``d + a x + b y`` (m/m).
    area : float
        Contact area, m^2.
    contact_share : float
        Share of the pad face in contact, 0 to 1.
    max_pressure : float
        Largest pressure over the face, Pa.
    compression : float
        Largest compression over the face, m.
    full_contact : bool
        Whether the whole face touches (no lift-off).
    within_model : bool
        Whether ``compression`` is within ``sander.max_compression``; False only where the
        call had ``beyond_model="flag"``.
    face : PadFace
    k1, k2 : float
        Principal curvatures of the part, 1/m (0 on flat parts).
    """

    force: float
    moment_x: float
    moment_y: float
    offset: float
    slope_x: float
    slope_y: float
    area: float
    contact_share: float
    max_pressure: float
    compression: float
    full_contact: bool
    within_model: bool
    face: PadFace
    k1: float = 0.0
    k2: float = 0.0

    @property
    def centre_of_pressure(self) -> tuple[float, float]:
        """``(x, y)`` of the resultant, m: ``(-M_y / F, M_x / F)`` (the centre at no force)."""
        if self.force <= 0.0:
            return 0.0, 0.0
        return -self.moment_y / self.force, self.moment_x / self.force

    @property
    def lift_line(self) -> tuple[float, float] | None:
        """The line where a flat part's contact ends, or None where the whole face touches.

        Returns ``(angle, distance)``: the contact is the side of the line
        ``x cos(angle) + y sin(angle) > -distance`` — ``angle`` (rad) is the direction in
        which the compression rises, ``distance`` (m) how far the line lies from the centre
        against it (negative once the centre has lifted). None on curved parts too, where
        the contact ends on an ellipse (:func:`ellipse_centre`).
        """
        g = math.hypot(self.slope_x, self.slope_y)
        if self.full_contact or g == 0.0 or self.k1 != 0.0 or self.k2 != 0.0:
            return None
        return math.atan2(self.slope_y, self.slope_x), self.offset / g

    def pressure(self, x: Any, y: Any) -> NDArray[np.float64]:
        """Pressure (Pa) at points ``(x, y)`` of the pad frame (m); zero off the face."""
        xa = np.asarray(x, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        delta = self.offset + self.slope_x * xa + self.slope_y * ya
        delta = delta - 0.5 * (self.k2 * xa * xa + self.k1 * ya * ya)
        p = (self.max_pressure / self.compression if self.compression > 0.0 else 0.0) * delta
        if self.face.kind == "round":
            inside = xa * xa + ya * ya <= (0.5 * self.face.length) ** 2
        else:
            inside = (np.abs(xa) <= 0.5 * self.face.length) & (np.abs(ya) <= 0.5 * self.face.width)
        return np.where(inside & (delta > 0.0), p, 0.0)


def slopes_for_tilt(tilt_x: float, tilt_y: float) -> tuple[float, float]:
    """The compression plane's slopes ``(a, b)`` of a pad tilted by ``tilt_x``, ``tilt_y`` (rad).

    ``a = tan(tilt_y)``, ``b = -tan(tilt_x)``: turning the pad about +x lifts its +y side.

    Examples
    --------
    >>> a, b = slopes_for_tilt(0.01, 0.0)
    >>> a, round(b, 6)
    (0.0, -0.01)
    """
    tx = scalar("tilt_x", tilt_x, "rad")
    ty = scalar("tilt_y", tilt_y, "rad")
    for name, t in (("tilt_x", tx), ("tilt_y", ty)):
        if abs(t) >= 0.5 * math.pi:
            raise ParameterOutOfRangeError(name, t, "between -pi/2 and pi/2 rad (a small tilt)")
    return math.tan(ty), -math.tan(tx)


def _contact(
    face: PadFace,
    sander: Sander,
    d: float,
    a: float,
    b: float,
    beyond_model: BeyondModel,
    given: str,
    value: float,
) -> TiltedContact:
    """The named contact of the plane ``(d, a, b)`` on a flat part, from the closed forms."""
    code, (p1, p2) = face._code, face._dims
    s = sander.stiffness
    A, load, gx, gy, comp, full, share = _k.summary(code, p1, p2, d, a, b)
    force, gx, gy = s * load, s * gx, s * gy  # gx, gy: int p x, int p y
    ok = True
    if comp > sander.max_compression:
        unit = "N" if given == "force" else "rad"
        ok = bool(
            within_model(
                comp, value, sander=sander, name=given, beyond_model=beyond_model, unit=unit
            )
        )
    return _new_tuple(
        TiltedContact,
        (force, gy, -gx, d, a, b, A, share, s * comp, comp, full, ok, face, 0.0, 0.0),
    )


def _check_tip(face: PadFace, force: float, mx: float, my: float) -> tuple[float, float]:
    """The centre of pressure (m), after checking it lies inside the face."""
    if force <= 0.0:
        if mx != 0.0 or my != 0.0:
            raise ParameterOutOfRangeError(
                "force", force, "> 0 N where the moments are not zero (no contact carries them)"
            )
        return 0.0, 0.0
    ex, ey = -my / force, mx / force
    if face.kind == "round":
        R = 0.5 * face.length
        inside = math.hypot(ex, ey) < R
        where = f"within the pad radius {R * 1e3:.4g} mm of the centre"
    else:
        inside = abs(ex) < 0.5 * face.length and abs(ey) < 0.5 * face.width
        where = f"inside the {face.length * 1e3:.4g} mm x {face.width * 1e3:.4g} mm face"
    if not inside:
        raise ParameterOutOfRangeError(
            "moments",
            (mx, my),
            f"moments whose centre of pressure (-M_y/F, M_x/F) = ({ex * 1e3:.4g}, "
            f"{ey * 1e3:.4g}) mm lies {where}; beyond it no contact carries them and the "
            f"tool tips over (force {force:.6g} N)",
        )
    return ex, ey


def _tipping(face: PadFace, mx: float, my: float) -> float:
    if mx == 0.0 and my == 0.0:
        return 0.0
    if face.kind == "round":
        return math.hypot(mx, my) / (0.5 * face.length)
    return max(abs(my) / (0.5 * face.length), abs(mx) / (0.5 * face.width))


def tipping_force(
    moment_x: float,
    moment_y: float,
    *,
    sander: Sander,
    rectangle: Sequence[float] | None = None,
) -> float:
    """The force (N) at and below which no contact carries the moments: the tool tips over.

    The centre of pressure ``(-M_y/F, M_x/F)`` reaches the face's rim at this force: ``|M| / R``
    for a round face, ``max(|M_y| / (L/2), |M_x| / (W/2))`` for a rectangle ``L`` x ``W``.
    Parameters as in :func:`contact_for_moments`; 0 without moments.

    Examples
    --------
    >>> pad = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
    >>> round(tipping_force(0.0, -1.0, sander=pad), 4)  # N: 1 N m over a 44 mm radius
    22.7273
    """
    face = _face(sander, rectangle)
    return _tipping(face, scalar("moment_x", moment_x, "N m"), scalar("moment_y", moment_y, "N m"))


def contact_for_moments(
    force: float,
    moment_x: float,
    moment_y: float,
    *,
    sander: Sander,
    rectangle: Sequence[float] | None = None,
    beyond_model: BeyondModel = "raise",
) -> TiltedContact:
    """The contact of a rigid pad on a flat part pressed by a force and two moments.

    Parameters
    ----------
    force : float
        Contact force F, N, >= 0.
    moment_x, moment_y : float
        Moments of the contact pressure on the pad about the face centre, N m (module
        conventions: z out of the part into the tool).
    sander : Sander
        Gives the stiffness, the compression bound and (without ``rectangle``) the radius.
    rectangle : (float, float), optional
        A rectangular face ``(length along x, width along y)``, m, instead of the round pad.
    beyond_model : {"raise", "flag"}
        Refuse, or flag, a contact that compresses the pad beyond ``sander.max_compression``.

    Returns
    -------
    TiltedContact

    Raises
    ------
    ParameterOutOfRangeError
        Where the centre of pressure ``(-M_y/F, M_x/F)`` is not inside the face: no contact
        can carry such moments, and the tool tips over.

    Notes
    -----
    The plane ``(d, a, b)`` minimises the pad's potential energy
    ``s/2 int max(delta, 0)^2 dA - F d - (-M_y) a - M_x b``, a convex function whose gradient
    is zero exactly where the pressure's resultant is ``(F, M_x, M_y)``. Its Hessian is the
    matrix of the contact region's moments (of 1, x, y, x^2, xy, y^2), closed forms over a
    circular segment and a clipped rectangle; Newton's method on it solves, at each step, the
    linear system of the current contact region, damped until the energy falls. While the
    centre of pressure stays inside the face's kern (R/4 from a round pad's centre) the
    whole face touches and one step is exact.

    Examples
    --------
    >>> pad = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
    >>> c = contact_for_moments(50.0, 0.0, -1.0, sander=pad)  # centre of pressure 20 mm along x
    >>> round(c.contact_share, 4), c.full_contact, round(c.centre_of_pressure[0] * 1e3, 6)
    (0.7231, False, 20.0)
    """
    face = _face(sander, rectangle)
    f = float(non_negative("force", force, "N"))
    mx = scalar("moment_x", moment_x, "N m")
    my = scalar("moment_y", moment_y, "N m")
    beyond = check_beyond_model(beyond_model)
    ex, ey = _check_tip(face, f, mx, my)
    code, (p1, p2) = face._code, face._dims
    if f == 0.0:
        return _contact(face, sander, 0.0, 0.0, 0.0, beyond, "force", f)
    d, a, b, _, status = _k.solve_wrench(code, p1, p2, ex, ey)
    if status != _k.OK and face.kind == "rectangle":
        margin = min(1.0 - abs(ex) / (0.5 * p1), 1.0 - abs(ey) / (0.5 * p2))
        if margin < _EDGE_MARGIN:
            raise ParameterOutOfRangeError(
                "moments",
                (mx, my),
                f"moments whose centre of pressure lies at least {_EDGE_MARGIN:.0e} of the "
                f"half-extent inside the face's edge; at {margin:.2g} the contact is a sliver "
                "whose plane rounding leaves unresolved (the tool is about to tip over)",
            )
    if status != _k.OK:
        raise SolverError(
            f"the tilted contact did not converge for force {f!r} N, moments ({mx!r}, {my!r}) "
            f"N m on the {face.kind} face {face.length!r} x {face.width!r} m"
        )
    scale = f / sander.stiffness
    return _contact(face, sander, d * scale, a * scale, b * scale, beyond, "force", f)


def contact_for_tilt(
    force: float,
    tilt_x: float,
    tilt_y: float,
    *,
    sander: Sander,
    rectangle: Sequence[float] | None = None,
    beyond_model: BeyondModel = "raise",
) -> TiltedContact:
    """The contact of a pad held tilted by ``tilt_x``, ``tilt_y`` (rad) on a flat part at ``force``.

    The slopes are fixed by the tilt (:func:`slopes_for_tilt`); only the offset is solved,
    and the moments the tilt makes follow. Parameters as in :func:`contact_for_moments`.

    Examples
    --------
    >>> pad = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
    >>> c = contact_for_tilt(50.0, 0.0005, 0.0, sander=pad)
    >>> c.full_contact, round(c.moment_x, 4)  # N m: the moment that turns the pad back
    (True, -0.1099)
    """
    face = _face(sander, rectangle)
    f = float(non_negative("force", force, "N"))
    a, b = slopes_for_tilt(tilt_x, tilt_y)
    beyond = check_beyond_model(beyond_model)
    code, (p1, p2) = face._code, face._dims
    d, _, status = _k.solve_offset(code, p1, p2, f / sander.stiffness, a, b)
    if status != _k.OK:
        raise SolverError(f"the offset for force {f!r} N at tilt ({tilt_x!r}, {tilt_y!r}) rad")
    return _contact(face, sander, d, a, b, beyond, "force", f)


# ------------------------------------------------------------------------------ removal


class TiltedRemoval(NamedTuple):
    """One pass of a tilted (or moment-loaded) pad over a flat part.

    Attributes
    ----------
    contact : TiltedContact
    depth : float
        Average depth over the removal width, m (eq. 3.5).
    width : float
        Removal width: extent of the contact region perpendicular to travel, m.
    abrasive_speed : float
        Mean abrasive speed of the speed model, m/s.
    solutions : int
        How many forces remove this depth at these moments (:func:`force_for_depth_tilted`);
        1 where the depth was computed from a force.
    """

    contact: TiltedContact
    depth: float
    width: float
    abrasive_speed: float
    solutions: int = 1


def _speed(speed_model: SpeedModel, sander: Sander, travel: float) -> float:
    if not isinstance(speed_model, SpeedModel):
        raise InvalidParameterError("speed_model", speed_model, "a SpeedModel")
    if speed_model.varies_over_pad:
        raise InvalidParameterError(
            "speed_model",
            speed_model,
            "a speed constant over the pad (OrbitSpeed, EllipticSpeed) for a tilted pad",
        )
    return float(speed_model.mean_speed(sander, travel))


def _removal_width(contact: TiltedContact, heading: float) -> float:
    face = contact.face
    code, (p1, p2) = face._code, face._dims
    mx, my = -math.sin(heading), math.cos(heading)
    return _k.width(code, p1, p2, contact.offset, contact.slope_x, contact.slope_y, mx, my)


def _average_depth(force: float, width: float, kp: float, v: float, travel: float) -> float:
    if force <= 0.0 or width <= 0.0:
        return 0.0
    across = travel * width  # m^2/s; zero too where a subnormal speed underflows
    if across == 0.0:
        return math.inf
    return kp * v * force / across


def _load(
    moments: Sequence[float] | None, tilt: Sequence[float] | None
) -> tuple[str, float, float]:
    if moments is not None and tilt is not None:
        raise InvalidParameterError("tilt", tilt, "None where moments are given (one or the other)")
    given, pair = ("tilt", tilt) if tilt is not None else ("moments", moments or (0.0, 0.0))
    try:
        first, second = pair
    except (TypeError, ValueError):
        raise InvalidParameterError(given, pair, "a pair of numbers (about x, about y)") from None
    unit = "rad" if given == "tilt" else "N m"
    return given, scalar(f"{given}[0]", first, unit), scalar(f"{given}[1]", second, unit)


def depth_for_force_tilted(
    force: float,
    speed: float,
    heading: float = 0.0,
    *,
    moments: Sequence[float] | None = None,
    tilt: Sequence[float] | None = None,
    sander: Sander,
    preston: Preston | float,
    speed_model: SpeedModel = _DEFAULT_SPEED,
    rectangle: Sequence[float] | None = None,
    beyond_model: BeyondModel = "raise",
) -> TiltedRemoval:
    """Average depth one pass removes on a flat part, pressed by a force and moments or tilted.

    Parameters
    ----------
    force : float
        Contact force, N.
    speed : float
        Travel speed v_l, m/s.
    heading : float
        Direction of travel, rad from the pad's x axis.
    moments : (float, float), optional
        ``(M_x, M_y)``, N m (module conventions); zero (a level pad) by default.
    tilt : (float, float), optional
        ``(tilt_x, tilt_y)``, rad, in place of the moments.
    sander, preston, speed_model, rectangle, beyond_model
        As in :func:`contact_for_moments`; ``speed_model`` must be constant over the pad.

    Notes
    -----
    Preston's law integrated over a pass gives ``h(w) = k_p v / v_l * int p ds`` along the
    line of travel at lateral position ``w`` (:func:`depth_profile`); its average over the
    removal width ``w_r`` is ``k_p v F / (v_l w_r)`` (eq. 3.15), ``w_r`` the extent of the
    contact region perpendicular to travel.

    Examples
    --------
    >>> pad = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
    >>> level = depth_for_force_tilted(40.0, 0.1, sander=pad, preston=1.362e-9)
    >>> tilted = depth_for_force_tilted(40.0, 0.1, moments=(0.5, 0.0), sander=pad,
    ...                                 preston=1.362e-9)
    >>> round(level.depth * 1e6, 4), round(tilted.depth * 1e6, 4)  # um
    (10.184, 10.8673)
    >>> round(tilted.width * 1e3, 3)  # mm: the contact's width across the travel
    82.467
    """
    kp = _preston(preston)
    v_l = float(non_negative("speed", speed, "m/s"))
    psi = scalar("heading", heading, "rad")
    v = _speed(speed_model, sander, v_l)
    given, first, second = _load(moments, tilt)
    if given == "tilt":
        contact = contact_for_tilt(
            force, first, second, sander=sander, rectangle=rectangle, beyond_model=beyond_model
        )
    else:
        contact = contact_for_moments(
            force, first, second, sander=sander, rectangle=rectangle, beyond_model=beyond_model
        )
    w = _removal_width(contact, psi)
    return TiltedRemoval(contact, _average_depth(contact.force, w, kp, v, v_l), w, v)


def depth_profile(
    contact: TiltedContact,
    lateral: Any,
    speed: float,
    heading: float = 0.0,
    *,
    sander: Sander,
    preston: Preston | float,
    speed_model: SpeedModel = _DEFAULT_SPEED,
) -> FloatOrArray:
    """Depth (m) one pass of a flat part's ``contact`` removes at lateral positions ``lateral``.

    ``lateral`` (m) is measured across the travel, along ``(-sin heading, cos heading)`` from
    the line the pad centre follows. The orbit's own blur (radius E) is not included, as in
    the law. Broadcasts over ``lateral``.
    """
    if contact.k1 != 0.0 or contact.k2 != 0.0:
        raise InvalidParameterError("contact", "a curved part's", "the contact on a flat part")
    kp = _preston(preston)
    v_l = float(non_negative("speed", speed, "m/s"))
    psi = scalar("heading", heading, "rad")
    v = _speed(speed_model, sander, v_l)
    w = np.asarray(lateral, dtype=np.float64)
    tx, ty = math.cos(psi), math.sin(psi)
    mx, my = -ty, tx
    d, a, b = contact.offset, contact.slope_x, contact.slope_y
    alpha = d + w * (a * mx + b * my)  # compression where the line of travel crosses w
    beta = a * tx + b * ty  # its rise along the line
    face = contact.face
    if face.kind == "round":
        R = 0.5 * face.length
        half = np.sqrt(np.maximum(R * R - w * w, 0.0))
        lo, hi = -half, half
    else:
        lo, hi = _slab(w, mx, my, tx, ty, 0.5 * face.length, 0.5 * face.width)
    if beta > 0.0:
        lo = np.maximum(lo, -alpha / beta)
    elif beta < 0.0:
        hi = np.minimum(hi, -alpha / beta)
    else:
        hi = np.where(alpha > 0.0, hi, lo)
    span = np.maximum(hi - lo, 0.0)
    integral = alpha * span + 0.5 * beta * (hi + lo) * span
    if v_l == 0.0:
        out = np.where(integral > 0.0, np.inf, 0.0)
    else:
        out = kp * v * sander.stiffness * np.maximum(integral, 0.0) / v_l
    return float(out) if out.ndim == 0 else out


def _slab(
    w: NDArray[np.float64], mx: float, my: float, tx: float, ty: float, hx: float, hy: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The interval of ``sigma`` where ``w m + sigma t`` lies in ``|x| <= hx, |y| <= hy``."""
    lo = np.full(w.shape, -np.inf)
    hi = np.full(w.shape, np.inf)
    for base, t, h in ((w * mx, tx, hx), (w * my, ty, hy)):
        if abs(t) > 1e-15:
            s1, s2 = (-h - base) / t, (h - base) / t
            lo = np.maximum(lo, np.minimum(s1, s2))
            hi = np.minimum(hi, np.maximum(s1, s2))
        else:
            outside = np.abs(base) > h
            hi = np.where(outside, -np.inf, hi)
    hi = np.where(np.isfinite(hi), hi, lo)
    return np.where(np.isfinite(lo), lo, 0.0), np.where(np.isfinite(hi), hi, 0.0)


def force_for_depth_tilted(
    depth: float,
    speed: float,
    heading: float = 0.0,
    *,
    moments: Sequence[float] | None = None,
    tilt: Sequence[float] | None = None,
    sander: Sander,
    preston: Preston | float,
    speed_model: SpeedModel = _DEFAULT_SPEED,
    rectangle: Sequence[float] | None = None,
    beyond_model: BeyondModel = "raise",
) -> TiltedRemoval:
    """Contact force that removes average depth ``depth`` (m) on a flat part at given moments
    or tilt: the inverse of :func:`depth_for_force_tilted`, by a bracketed root.

    Notes
    -----
    At a fixed tilt the depth rises with the force, from zero. At fixed moments it does not:
    as the force falls towards the tipping force ``|M| / R`` the contact narrows to a sliver
    and the average depth over its width grows without bound, and it has a least value at
    some force ``F*`` in between. The force returned is the one on the rising branch above
    ``F*`` (more force, more depth, the whole face in contact at large forces), with
    ``solutions`` = 2 counting the one below; a depth under the least value cannot be removed
    at these moments and is refused.

    Examples
    --------
    >>> pad = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
    >>> r = force_for_depth_tilted(12e-6, 0.1, moments=(0.5, 0.0), sander=pad, preston=1.362e-9)
    >>> round(r.contact.force, 3), r.solutions
    (47.133, 2)
    """
    h = float(non_negative("depth", depth, "m"))
    kp = _preston(preston)
    v_l = float(non_negative("speed", speed, "m/s"))
    psi = scalar("heading", heading, "rad")
    v = _speed(speed_model, sander, v_l)
    face = _face(sander, rectangle)
    beyond = check_beyond_model(beyond_model)
    given, first, second = _load(moments, tilt)
    code, (p1, p2) = face._code, face._dims
    s = sander.stiffness

    if given == "tilt":
        a, b = slopes_for_tilt(first, second)
        reach = _k.pad_reach(code, p1, p2, a, b)

        def from_offset(d: float) -> TiltedContact:
            return _contact(face, sander, d, a, b, "flag", "depth", h)

        def excess(d: float) -> float:
            c = from_offset(d)
            return _average_depth(c.force, _removal_width(c, psi), kp, v, v_l) - h

        lo = -reach
        if h == 0.0 or v_l == 0.0:
            contact = from_offset(lo)
        else:
            hi = max(reach, 1e-9)
            while excess(hi) < 0.0:
                hi *= 2.0
            contact = from_offset(brentq(excess, lo, hi, xtol=1e-16, rtol=1e-13))
        result = _finish(contact, sander, beyond, h, psi, kp, v, v_l, 1)
        return result

    mx, my = first, second
    tip = _tipping(face, mx, my)

    def at(force: float) -> TiltedContact:
        return contact_for_moments(
            force, mx, my, sander=sander, rectangle=rectangle, beyond_model="flag"
        )

    def depth_at(force: float) -> float:
        c = at(force)
        return _average_depth(c.force, _removal_width(c, psi), kp, v, v_l)

    if h == 0.0 or v_l == 0.0:
        if tip > 0.0:
            raise ParameterOutOfRangeError(
                "depth", h, "> 0 m at a travel speed > 0 where moments are applied"
            )
        return _finish(at(0.0), sander, beyond, h, psi, kp, v, v_l, 1)
    # least depth: the whole face touches above the kern's force, and there depth ~ force
    if tip == 0.0:
        f_min, solutions = 0.0, 1
    else:
        if face.kind == "round":
            full = 4.0 * math.hypot(mx, my) / (0.5 * face.length)
        else:
            full = 6.0 * abs(my) / face.length + 6.0 * abs(mx) / face.width
        # just above tipping; a rectangle's sliver within _EDGE_MARGIN does not resolve
        low = tip * (1.0 + 1e-6) if face.kind == "round" else tip / (1.0 - 2.0 * _EDGE_MARGIN)
        opt = minimize_scalar(
            lambda t: depth_at(low + (full - low) * t * t),
            bounds=(0.0, 1.0),
            method="bounded",
            options={"xatol": 1e-10},
        )
        f_min = low + (full - low) * float(opt.x) ** 2
        least = depth_at(f_min)
        if h < least:
            raise ParameterOutOfRangeError(
                "depth",
                h,
                f">= {least:.6g} m, the least average depth a pass at {v_l:.6g} m/s removes "
                f"under moments ({mx:.6g}, {my:.6g}) N m (at {f_min:.6g} N)",
            )
        solutions = 2
    hi = max(2.0 * f_min, s * face.area * 1e-6)
    while depth_at(hi) < h:
        hi *= 2.0
    force = brentq(lambda f: depth_at(f) - h, f_min, hi, xtol=1e-14, rtol=1e-13)
    return _finish(at(force), sander, beyond, h, psi, kp, v, v_l, solutions)


def _finish(
    contact: TiltedContact,
    sander: Sander,
    beyond: BeyondModel,
    h: float,
    psi: float,
    kp: float,
    v: float,
    v_l: float,
    solutions: int,
) -> TiltedRemoval:
    ok = bool(
        within_model(
            contact.compression, h, sander=sander, name="depth", beyond_model=beyond, unit="m"
        )
    )
    contact = contact._replace(within_model=ok)
    w = _removal_width(contact, psi)
    return TiltedRemoval(contact, h, w, v, solutions)


# -------------------------------------------------------------------- controller input


class PadLoad(NamedTuple):
    """The load on the pad face: the normal force and the moments this module takes.

    Attributes
    ----------
    force : float
        Normal contact force, N (the wrench's z force in the module's frame).
    moment_x, moment_y : float
        Moments about the pad face centre, N m.
    """

    force: float
    moment_x: float
    moment_y: float


def pad_load_from_wrench(
    force: Sequence[float],
    torque: Sequence[float],
    *,
    sensor_to_pad: Sequence[float] = (0.0, 0.0, 0.0),
    z_into_part: bool = False,
) -> PadLoad:
    """The pad load from a measured wrench, moved from the sensor to the pad face centre.

    Parameters
    ----------
    force : (float, float, float)
        Force the part exerts on the tool, N, in the tool frame (``wrench.force`` of a
        ``geometry_msgs/WrenchStamped`` after gravity compensation).
    torque : (float, float, float)
        Torque of that wrench about the sensor origin, N m (``wrench.torque``).
    sensor_to_pad : (float, float, float)
        Position r of the pad face centre relative to the sensor origin, m, in the same frame
        (a sensor 80 mm above the face in a frame with z out of the part: ``(0, 0, -0.08)``).
    z_into_part : bool
        True where the frame's z points from the tool into the part (most robots' tool
        frames): the wrench is turned by pi about x (y and z flip) into this module's frame.

    Returns
    -------
    PadLoad

    Notes
    -----
    A torque measured about the sensor is moved to the face by ``M_pad = M_sensor - r x F``.
    The shear forces then make no moment about the face centre. If the sensor reports the
    tool's push on the part instead, negate both force and torque first.

    Examples
    --------
    >>> load = pad_load_from_wrench((2.0, 0.0, 30.0), (0.0, -0.16, 0.0),
    ...                             sensor_to_pad=(0.0, 0.0, -0.08))
    >>> load.force, load.moment_x, round(load.moment_y, 12)  # shear's lever arm removed
    (30.0, 0.0, 0.0)
    """
    f = np.array([scalar(f"force[{i}]", c, "N") for i, c in enumerate(_triple("force", force))])
    m = np.array(
        [scalar(f"torque[{i}]", c, "N m") for i, c in enumerate(_triple("torque", torque))]
    )
    r = np.array(
        [
            scalar(f"sensor_to_pad[{i}]", c, "m")
            for i, c in enumerate(_triple("sensor_to_pad", sensor_to_pad))
        ]
    )
    if z_into_part:  # a turn by pi about x
        flip = np.array([1.0, -1.0, -1.0])
        f, m, r = f * flip, m * flip, r * flip
    pad = m - np.cross(r, f)
    return PadLoad(float(f[2]), float(pad[0]), float(pad[1]))


def _triple(name: str, value: Sequence[float]) -> Sequence[float]:
    try:
        n = len(value)
    except TypeError:
        n = -1
    if n != 3:
        raise InvalidParameterError(name, value, "three numbers (x, y, z)")
    return value


# ------------------------------------------------------------------------- curved parts

# Gauss-Legendre nodes: 6 radial points integrate the radial polynomials (degree <= 5)
# exactly; the angle takes 32 points on each piece between the contact's breakpoints.
_RADIAL = np.polynomial.legendre.leggauss(6)
_ANGULAR = np.polynomial.legendre.leggauss(32)
_EIGHTHS = tuple(i * math.pi / 4 for i in range(8))


def ellipse_centre(
    offset: float, slope_x: float, slope_y: float, k1: float, k2: float
) -> tuple[float, float, float]:
    """Centre ``(x0, y0)`` (m) and peak compression ``d'`` (m) of a tilted pad's contact ellipse.

    On the convex quadric ``z = (k2 x^2 + k1 y^2) / 2`` (x along k2) the compression
    ``d + a x + b y - (k2 x^2 + k1 y^2) / 2`` equals
    ``d' - (k2 (x - x0)^2 + k1 (y - y0)^2) / 2`` with ``x0 = a / k2``, ``y0 = b / k1`` and
    ``d' = d + a^2 / (2 k2) + b^2 / (2 k1)``: a tilt moves the ellipse, unchanged in shape,
    off the pad centre.

    Examples
    --------
    >>> x0, y0, peak = ellipse_centre(1e-4, 1e-3, 0.0, 2.0, 1.33)
    >>> round(x0 * 1e3, 4), y0, round(peak * 1e6, 4)  # mm, m, um
    (0.7519, 0.0, 100.3759)
    """
    c1, c2 = _convex(k1, k2)
    d = scalar("offset", offset, "m")
    a = scalar("slope_x", slope_x, "")
    b = scalar("slope_y", slope_y, "")
    return a / c2, b / c1, d + a * a / (2.0 * c2) + b * b / (2.0 * c1)


def _convex(k1: float, k2: float) -> tuple[float, float]:
    c1 = scalar("k1", k1, "1/m")
    c2 = scalar("k2", k2, "1/m")
    if c1 < c2:
        raise ParameterOutOfRangeError("k1", c1, f">= k2 = {c2!r} 1/m")
    if not c2 > 0.0:
        raise ParameterOutOfRangeError(
            "k2", c2, "> 0 1/m for a tilted pad on a curved part (a doubly convex part)"
        )
    return c1, c2


def _trig_roots(c0: float, c1: float, s1: float, c2: float, s2: float) -> list[float]:
    """Angles in [0, 2 pi) where ``c0 + c1 cos t + s1 sin t + c2 cos 2t + s2 sin 2t`` vanishes.

    The roots of the quartic in ``z = e^(it)``; near-unit roots are kept generously, since a
    spare breakpoint only splits a piece of the quadrature.
    """
    coeffs = np.array(
        [(c2 - 1j * s2) / 2, (c1 - 1j * s1) / 2, c0, (c1 + 1j * s1) / 2, (c2 + 1j * s2) / 2]
    )
    big = np.max(np.abs(coeffs))
    if big == 0.0:
        return []
    nz = np.nonzero(np.abs(coeffs) > 1e-14 * big)[0]
    z = np.roots(coeffs[nz[0] : nz[-1] + 1])
    keep = z[np.abs(np.abs(z) - 1.0) < 1e-3]
    return sorted(float(t) for t in np.mod(np.angle(keep), 2 * math.pi))


class _CurvedSums(NamedTuple):
    moments: NDArray[np.float64]  # A, Sx, Sy, Sxx, Sxy, Syy of the contact region
    load: NDArray[np.float64]  # int delta (1, x, y) over the contact, per unit stiffness
    square: float  # int delta^2 over the contact
    rim: list[float]  # angles where the ellipse crosses the rim


def _curved_sums(d: float, a: float, b: float, k1: float, k2: float, R: float) -> _CurvedSums:
    """Integrals over ``{delta > 0} ∩ disk`` by polar quadrature.

    Along each ray the compression is a quadratic in r whose positive stretch is known in
    closed form and integrated exactly; the angle is split where the ellipse crosses the rim
    and where rays become tangent to it, and each piece is integrated by Gauss-Legendre after
    the map ``t = (1 - cos(pi u)) / 2``, which smooths the square-root ends at tangent rays.
    """
    dk = k1 - k2
    rim = _trig_roots(d - R * R * (k1 + k2) / 4, R * a, R * b, R * R * dk / 4, 0.0)
    tangent = (
        _trig_roots(
            (a * a + b * b) / 2 + d * (k1 + k2), 0.0, 0.0, (a * a - b * b) / 2 - d * dk, a * b
        )
        if d < 0.0
        else []
    )
    # eighths of the turn too: the map's crowding at the ends costs less on short pieces
    cuts = np.array([*sorted({*_EIGHTHS, *rim, *tangent}), 2 * math.pi])
    lo_t, hi_t = cuts[:-1], cuts[1:]
    keep = hi_t - lo_t > 1e-15
    lo_t, hi_t = lo_t[keep], hi_t[keep]
    u, wu = _ANGULAR
    u = 0.5 * (u + 1.0)
    shape = 0.5 * (1.0 - np.cos(np.pi * u))
    jac = 0.5 * np.pi * np.sin(np.pi * u) * 0.5 * wu
    span = (hi_t - lo_t)[:, None]
    theta = (lo_t[:, None] + span * shape[None, :]).ravel()
    w_theta = (span * jac[None, :]).ravel()
    ct, st = np.cos(theta), np.sin(theta)
    p = a * ct + b * st
    q = k2 * ct * ct + k1 * st * st
    disc = p * p + 2.0 * q * d
    root = np.sqrt(np.maximum(disc, 0.0))
    r_lo = np.clip((p - root) / q, 0.0, R)
    r_hi = np.clip((p + root) / q, 0.0, R)
    r_hi = np.where(disc > 0.0, r_hi, r_lo)
    v, wv = _RADIAL
    half = 0.5 * (r_hi - r_lo)
    r = r_lo[:, None] + half[:, None] * (v[None, :] + 1.0)
    w = (half * w_theta)[:, None] * wv[None, :] * r  # r dr dtheta
    x = r * ct[:, None]
    y = r * st[:, None]
    delta = np.maximum(d + a * x + b * y - 0.5 * (k2 * x * x + k1 * y * y), 0.0)
    moments = np.array(
        [w.sum(), (w * x).sum(), (w * y).sum(), (w * x * x).sum(), (w * x * y).sum(),
         (w * y * y).sum()]
    )  # fmt: skip
    wd = w * delta
    load = np.array([wd.sum(), (wd * x).sum(), (wd * y).sum()])
    return _CurvedSums(moments, load, float((wd * delta).sum()), rim)


def _curved_contact(
    sander: Sander,
    d: float,
    a: float,
    b: float,
    k1: float,
    k2: float,
    beyond: BeyondModel,
    given: str,
    value: float,
    sums: _CurvedSums | None = None,
) -> TiltedContact:
    R, s = sander.pad_radius, sander.stiffness
    sums = sums if sums is not None else _curved_sums(d, a, b, k1, k2, R)
    x0, y0, peak = a / k2, b / k1, d + a * a / (2 * k2) + b * b / (2 * k1)
    if x0 * x0 + y0 * y0 <= R * R:
        comp = peak
    else:  # the most compressed point is on the rim
        dk = k1 - k2
        crit = _trig_roots(0.0, R * b, -R * a, 0.0, -R * R * dk / 2)
        t = np.array([*crit, *np.linspace(0.0, 2 * math.pi, 64, endpoint=False)])
        rim = (
            d
            + R * (a * np.cos(t) + b * np.sin(t))
            - 0.5 * R * R * (k2 * np.cos(t) ** 2 + k1 * np.sin(t) ** 2)
        )
        comp = float(rim.max())
    comp = max(comp, 0.0)
    area = float(sums.moments[0])
    pad = math.pi * R * R
    force, gx, gy = (float(v) for v in s * sums.load)
    ok = True
    if comp > sander.max_compression:
        unit = "N" if given == "force" else "m"
        ok = bool(
            within_model(comp, value, sander=sander, name=given, beyond_model=beyond, unit=unit)
        )
    # the whole pad touches where its lowest rim point is compressed
    lowest = _rim_lowest(d, a, b, k1, k2, R)
    face = PadFace("round", 2 * R, 2 * R)
    return TiltedContact(
        force, gy, -gx, d, a, b, area, min(area / pad, 1.0), s * comp, comp, lowest >= 0.0, ok,
        face, k1, k2,
    )  # fmt: skip


def _rim_lowest(d: float, a: float, b: float, k1: float, k2: float, R: float) -> float:
    crit = _trig_roots(0.0, R * b, -R * a, 0.0, -R * R * (k1 - k2) / 2)
    t = np.array([*crit, 0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi])
    rim = (
        d
        + R * (a * np.cos(t) + b * np.sin(t))
        - 0.5 * R * R * (k2 * np.cos(t) ** 2 + k1 * np.sin(t) ** 2)
    )
    return float(rim.min())


def contact_on_curved(
    force: float,
    k1: float,
    k2: float,
    *,
    moments: Sequence[float] | None = None,
    tilt: Sequence[float] | None = None,
    sander: Sander,
    beyond_model: BeyondModel = "raise",
) -> TiltedContact:
    """The contact of the round pad on a doubly convex part, pressed by moments or tilted.

    Parameters
    ----------
    force : float
        Contact force, N.
    k1, k2 : float
        Principal curvatures, 1/m, ``k1 >= k2 > 0``; x runs along k2.
    moments, tilt : (float, float), optional
        As in :func:`depth_for_force_tilted`; neither is a level pad.
    sander : Sander
    beyond_model : {"raise", "flag"}

    Notes
    -----
    The compression ``d + a x + b y - (k2 x^2 + k1 y^2) / 2`` is positive inside an ellipse
    centred at :func:`ellipse_centre`, off the pad centre, cut by the pad's rim. The force,
    the moments and the removal width are integrals over that region, computed by the
    quadrature of ``_curved_sums`` (exact along each ray, Gauss-Legendre over the angle
    between its breakpoints); the level law's kernels, which assume a centred ellipse, are
    not used. At a given tilt the offset is the bracketed root of the force; at given moments
    the plane minimises the pad's potential energy as on flat parts, by damped Newton steps
    whose Hessian is the contact region's matrix of moments.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> c = contact_on_curved(20.0, 2.0, 1.33, tilt=(0.0, 0.002), sander=pad)
    >>> round(c.force, 9), round(c.centre_of_pressure[0] * 1e3, 3)  # N, mm
    (20.0, 1.504)
    """
    c1, c2 = _convex(k1, k2)
    f = float(non_negative("force", force, "N"))
    beyond = check_beyond_model(beyond_model)
    given, first, second = _load(moments, tilt)
    R, s = sander.pad_radius, sander.stiffness
    if given == "tilt":
        a, b = slopes_for_tilt(first, second)
        d = _curved_offset(f / s, a, b, c1, c2, R)
        return _curved_contact(sander, d, a, b, c1, c2, beyond, "force", f)
    mx, my = first, second
    face = PadFace("round", 2 * R, 2 * R)
    ex, ey = _check_tip(face, f, mx, my)
    if f == 0.0:
        d = _curved_offset(0.0, 0.0, 0.0, c1, c2, R)
        return _curved_contact(sander, d, 0.0, 0.0, c1, c2, beyond, "force", f)
    d, a, b, sums = _curved_wrench(f / s, ex, ey, c1, c2, R)
    return _curved_contact(sander, d, a, b, c1, c2, beyond, "force", f, sums)


def _curved_offset(load: float, a: float, b: float, k1: float, k2: float, R: float) -> float:
    """Offset (m) whose ``int max(delta, 0) dA`` is ``load`` (m^3), the slopes fixed."""
    low = _rim_lowest(0.0, a, b, k1, k2, R)  # delta at d = 0 on the rim, lowest
    peak = a * a / (2 * k2) + b * b / (2 * k1)  # the ellipse's peak at d = 0
    lo = -peak
    if load <= 0.0:
        return lo
    hi = max(load / (math.pi * R * R) - low, 1e-12)
    while _curved_sums(hi, a, b, k1, k2, R).load[0] < load:
        hi *= 2.0
    return float(
        brentq(
            lambda d: _curved_sums(d, a, b, k1, k2, R).load[0] - load,
            lo,
            hi,
            xtol=1e-18,
            rtol=1e-13,
        )
    )


def _curved_wrench(
    load: float, ex: float, ey: float, k1: float, k2: float, R: float
) -> tuple[float, float, float, _CurvedSums]:
    """The plane ``(d, a, b)`` carrying ``load`` (m^3) with centre of pressure ``(ex, ey)``."""
    target = np.array([load, load * ex, load * ey])
    z = np.array([_curved_offset(load, 0.0, 0.0, k1, k2, R), 0.0, 0.0])
    scale = np.array([1.0, R, R])

    def energy(z: NDArray[np.float64]) -> tuple[float, _CurvedSums]:
        sums = _curved_sums(float(z[0]), float(z[1]), float(z[2]), k1, k2, R)
        return 0.5 * sums.square - float(target @ z), sums

    e, sums = energy(z)
    for _ in range(100):
        residual = sums.load - target
        if np.max(np.abs(residual) / np.array([load, load * R, load * R])) <= 1e-12:
            return float(z[0]), float(z[1]), float(z[2]), sums
        m = sums.moments
        hess = np.array([[m[0], m[1], m[2]], [m[1], m[3], m[4]], [m[2], m[4], m[5]]])
        try:
            step = -np.linalg.solve(hess, residual)
        except np.linalg.LinAlgError:
            break
        t = 1.0
        while True:
            trial = z + t * step
            e_t, sums_t = energy(trial)
            if e_t <= e or t < 1e-4:
                break
            t *= 0.5
        if np.max(np.abs(t * step) * scale) <= 1e-16 * np.max(np.abs(z) * scale):
            z, sums = trial, sums_t
            break
        z, e, sums = trial, e_t, sums_t
    residual = sums.load - target
    if np.max(np.abs(residual) / np.array([load, load * R, load * R])) <= 1e-9:
        return float(z[0]), float(z[1]), float(z[2]), sums
    raise SolverError(
        f"the tilted contact on k1 = {k1!r}, k2 = {k2!r} 1/m did not converge for a centre "
        f"of pressure ({ex!r}, {ey!r}) m"
    )


def _curved_width(contact: TiltedContact, heading: float, R: float) -> float:
    """Extent (m) of ``{delta >= 0} ∩ disk`` perpendicular to travel: the support function
    of the intersection of two convex sets, attained at the ellipse's own extreme point,
    the disk's, or a point where the two boundaries cross."""
    d, a, b, k1, k2 = contact.offset, contact.slope_x, contact.slope_y, contact.k1, contact.k2
    x0, y0, peak = a / k2, b / k1, d + a * a / (2 * k2) + b * b / (2 * k1)
    if peak <= 0.0:
        return 0.0
    m = np.array([-math.sin(heading), math.cos(heading)])

    def delta(px: float, py: float) -> float:
        return d + a * px + b * py - 0.5 * (k2 * px * px + k1 * py * py)

    dk = k1 - k2
    rim = _trig_roots(d - R * R * (k1 + k2) / 4, R * a, R * b, R * R * dk / 4, 0.0)
    crossings = [np.array([R * math.cos(t), R * math.sin(t)]) for t in rim]
    extent = []
    for sign in (1.0, -1.0):
        u = sign * m
        best = -math.inf
        disk_point = R * u
        if delta(*disk_point) >= 0.0:
            best = max(best, float(u @ disk_point))
        inv = np.array([u[0] / k2, u[1] / k1])  # Q^-1 u with Q = diag(k2, k1)
        tip = np.array([x0, y0]) + math.sqrt(2 * peak / float(u @ inv)) * inv
        if tip @ tip <= R * R:
            best = max(best, float(u @ tip))
        for point in crossings:
            best = max(best, float(u @ point))
        extent.append(best)
    return max(extent[0] + extent[1], 0.0)


def depth_on_curved(
    force: float,
    speed: float,
    k1: float,
    k2: float,
    heading: float = math.pi / 2,
    *,
    moments: Sequence[float] | None = None,
    tilt: Sequence[float] | None = None,
    sander: Sander,
    preston: Preston | float,
    speed_model: SpeedModel = _DEFAULT_SPEED,
    beyond_model: BeyondModel = "raise",
) -> TiltedRemoval:
    """Average depth a pass removes on a doubly convex part with a tilted (or loaded) pad.

    ``heading`` is the angle of travel from the k2 direction (the project's convention); the
    rest as in :func:`contact_on_curved` and :func:`depth_for_force_tilted`.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> r = depth_on_curved(18.5, 0.1, 2.0, 1.33, sander=pad, preston=1.362e-9)
    >>> round(r.depth * 1e6, 2)  # um: the level law's 8.92
    8.92
    """
    kp = _preston(preston)
    v_l = float(non_negative("speed", speed, "m/s"))
    psi = scalar("heading", heading, "rad")
    v = _speed(speed_model, sander, v_l)
    contact = contact_on_curved(
        force, k1, k2, moments=moments, tilt=tilt, sander=sander, beyond_model=beyond_model
    )
    w = _curved_width(contact, psi, sander.pad_radius)
    return TiltedRemoval(contact, _average_depth(contact.force, w, kp, v, v_l), w, v)


def force_on_curved(
    depth: float,
    speed: float,
    k1: float,
    k2: float,
    heading: float = math.pi / 2,
    *,
    tilt: Sequence[float] | None = None,
    moments: Sequence[float] | None = None,
    sander: Sander,
    preston: Preston | float,
    speed_model: SpeedModel = _DEFAULT_SPEED,
    beyond_model: BeyondModel = "raise",
) -> TiltedRemoval:
    """Contact force that removes average depth ``depth`` (m) on a doubly convex part with
    the pad held at ``tilt`` (rad) or pressed with ``moments`` (N m); neither is level.

    Notes
    -----
    At a fixed tilt the depth rises with the offset: the bracketed root in the offset of
    :func:`depth_on_curved`. At fixed moments, as on flat parts
    (:func:`force_for_depth_tilted`), the depth grows without bound as the force falls to the
    tipping force ``|M| / R`` (the contact shrinks to a point on the rim) and rises again at
    large forces: its least value is found by a scan of the force (geometric, from just above
    the tipping force) refined by a bounded scalar minimisation, and the force returned is the
    root on the rising branch above it (``solutions`` = 2); a smaller depth is refused. Each
    evaluation solves the contact by Newton's method on the quadrature (about 10 ms here),
    so an inverse takes tenths of a second.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> r = force_on_curved(10e-6, 0.1, 2.0, 1.33, sander=pad, preston=1.362e-9)
    >>> round(r.contact.force, 3)  # N: the level law's force
    21.532
    >>> m = force_on_curved(10e-6, 0.1, 2.0, 1.33, 1.2, moments=(0.05, -0.03), sander=pad,
    ...                     preston=1.362e-9)
    >>> round(m.contact.force, 2), m.solutions  # N
    (20.9, 2)
    """
    h = float(non_negative("depth", depth, "m"))
    kp = _preston(preston)
    v_l = float(non_negative("speed", speed, "m/s"))
    psi = scalar("heading", heading, "rad")
    v = _speed(speed_model, sander, v_l)
    c1, c2 = _convex(k1, k2)
    beyond = check_beyond_model(beyond_model)
    given, first, second = _load(moments, tilt)
    R = sander.pad_radius
    if given == "moments" and (first != 0.0 or second != 0.0):
        return _force_on_curved_at_moments(
            h, v_l, psi, first, second, c1, c2, sander, kp, v, beyond
        )
    a, b = slopes_for_tilt(first, second) if given == "tilt" else (0.0, 0.0)

    def at(d: float) -> TiltedContact:
        return _curved_contact(sander, d, a, b, c1, c2, "flag", "depth", h)

    def excess(d: float) -> float:
        c = at(d)
        return _average_depth(c.force, _curved_width(c, psi, R), kp, v, v_l) - h

    lo = -(a * a / (2 * c2) + b * b / (2 * c1))
    if h == 0.0 or v_l == 0.0:
        contact = at(lo)
    else:
        hi = max(1e-9, 1e-3 * R * R * c1)
        while excess(hi) < 0.0:
            hi *= 2.0
        contact = at(float(brentq(excess, lo, hi, xtol=1e-18, rtol=1e-13)))
    ok = bool(
        within_model(
            contact.compression, h, sander=sander, name="depth", beyond_model=beyond, unit="m"
        )
    )
    contact = contact._replace(within_model=ok)
    return TiltedRemoval(contact, h, _curved_width(contact, psi, R), v)


def _force_on_curved_at_moments(
    h: float,
    v_l: float,
    psi: float,
    mx: float,
    my: float,
    k1: float,
    k2: float,
    sander: Sander,
    kp: float,
    v: float,
    beyond: BeyondModel,
) -> TiltedRemoval:
    """:func:`force_on_curved` at fixed, non-zero moments (see its Notes)."""
    R = sander.pad_radius
    tip = math.hypot(mx, my) / R
    if h == 0.0 or v_l == 0.0:
        raise ParameterOutOfRangeError(
            "depth", h, "> 0 m at a travel speed > 0 where moments are applied"
        )

    def at(force: float) -> TiltedContact:
        return contact_on_curved(
            force, k1, k2, moments=(mx, my), sander=sander, beyond_model="flag"
        )

    def depth_at(force: float) -> float:
        try:
            c = at(force)
        except SolverError:  # a sliver at the rim that Newton's steps do not resolve
            return math.inf
        return _average_depth(c.force, _curved_width(c, psi, R), kp, v, v_l)

    low = tip * (1.0 + 1e-6)
    high = max(8.0 * tip, 1e-6 * sander.stiffness * math.pi * R * R)
    forces = low * (high / low) ** np.linspace(0.0, 1.0, 25)
    depths = np.array([depth_at(float(f)) for f in forces])
    while int(np.argmin(depths)) == len(forces) - 1 and depths[-1] < h:
        forces = np.append(forces, 2.0 * forces[-1])  # still falling: the least lies above
        depths = np.append(depths, depth_at(float(forces[-1])))
    k = int(np.argmin(depths))
    lo_f, hi_f = float(forces[max(k - 1, 0)]), float(forces[min(k + 1, len(forces) - 1)])
    opt = minimize_scalar(
        depth_at, bounds=(lo_f, hi_f), method="bounded", options={"xatol": 1e-9 * hi_f}
    )
    f_min = float(opt.x) if float(opt.fun) <= depths[k] else float(forces[k])
    least = min(float(opt.fun), float(depths[k]))
    if h < least:
        raise ParameterOutOfRangeError(
            "depth",
            h,
            f">= {least:.6g} m, the least average depth a pass at {v_l:.6g} m/s removes "
            f"under moments ({mx:.6g}, {my:.6g}) N m on k1 = {k1:.6g}, k2 = {k2:.6g} 1/m "
            f"(at {f_min:.6g} N)",
        )
    hi = max(2.0 * f_min, float(forces[-1]))
    while depth_at(hi) < h:
        hi *= 2.0
    force = float(brentq(lambda f: depth_at(f) - h, f_min, hi, xtol=1e-12, rtol=1e-11))
    contact = at(force)
    ok = bool(
        within_model(
            contact.compression, h, sander=sander, name="depth", beyond_model=beyond, unit="m"
        )
    )
    contact = contact._replace(within_model=ok)
    return TiltedRemoval(contact, h, _curved_width(contact, psi, R), v, solutions=2)
