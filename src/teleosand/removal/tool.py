"""Abrasive tools beyond the round random-orbital sander: pad shapes and tool kinds.

A :class:`Tool` is a pad *shape* (:class:`RoundPad`, :class:`RectangularPad`, a square being a
rectangle with equal sides), a *kind* that says how the abrasive moves over the pad
(:class:`OrbitalMotion`, :class:`RotaryMotion`, :class:`BeltMotion`) and the pad's
linear-elastic constants (eq. 3.18). :func:`~teleosand.removal.tool_law.tool_force_for_depth`
applies the force-for-depth law to any of them; a round orbital tool gives the results of the
:class:`~teleosand.removal.Sander` path.

Angles: the law's ``heading`` is the angle from the k2 principal direction to the direction of
travel, as everywhere; a rectangular pad's ``angle`` is the angle from the direction of travel
to the pad's length axis, counter-clockwise seen from the tool (0: the length along the
travel, the usual way to hold a palm or belt sander). The pad's length axis thus lies at
``heading + angle`` from the k2 direction.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..checks import non_negative, positive, scalar
from ..errors import InvalidParameterError, ParameterOutOfRangeError
from .sander import Sander, check_pad
from .speed import EllipticSpeed, OrbitSpeed, PadRotationSpeed, SpeedModel

__all__ = [
    "BeltMotion",
    "OrbitalMotion",
    "PadShape",
    "RectangularPad",
    "RotaryMotion",
    "RoundPad",
    "Tool",
    "ToolKind",
]


@dataclass(frozen=True, slots=True)
class RoundPad:
    """A round pad (disk) of radius ``radius``, m."""

    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", positive("pad.radius", self.radius, "m"))

    @property
    def area(self) -> float:
        """Pad area, m^2."""
        return 3.141592653589793 * self.radius * self.radius


@dataclass(frozen=True, slots=True)
class RectangularPad:
    """A rectangular pad: palm and finishing sanders, and a belt sander's platen.

    Parameters
    ----------
    length : float
        Side along the pad's length axis, m (for a belt, along the belt's motion).
    width : float
        Side across it, m.
    angle : float
        Angle from the direction of travel to the pad's length axis, rad (0: the length
        along the travel). Counter-clockwise seen from the tool.

    Examples
    --------
    >>> RectangularPad(0.114, 0.102).area
    0.011628
    >>> RectangularPad.square(0.1).width
    0.1
    """

    length: float
    width: float
    angle: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "length", positive("pad.length", self.length, "m"))
        object.__setattr__(self, "width", positive("pad.width", self.width, "m"))
        object.__setattr__(self, "angle", scalar("pad.angle", self.angle, "rad"))

    @classmethod
    def square(cls, side: float, angle: float = 0.0) -> RectangularPad:
        """A square pad of side ``side`` (m) at ``angle`` (rad) to the travel."""
        return cls(side, side, angle)

    @property
    def area(self) -> float:
        """Pad area, m^2."""
        return self.length * self.width


PadShape = RoundPad | RectangularPad


@dataclass(frozen=True, slots=True)
class OrbitalMotion:
    """An orbital sander: the pad's centre runs on a circle of radius ``eccentricity``.

    Parameters
    ----------
    eccentricity : float
        Orbit radius E, m.
    orbital_speed : float
        Orbital speed omega_m, rad/s.
    pad_speed : float
        Free rotation of a round random-orbital pad omega_p, rad/s (eq. 3.8); 0 (the default)
        for a pad that does not turn. A rectangular (palm) sander's pad does not turn: every
        point of it moves on the orbit circle, so the speed is the same all over the pad.
    travel : bool
        Whether the travel speed enters the mean abrasive speed: False (the default) takes
        ``E omega_m``, eq. 3.9; True the mean over one orbit of ``|E omega_m e^(i phi) + v_l|``,
        eqs. 3.12-3.13, the exact time average for a pad that travels at ``v_l`` while it
        orbits. With pad rotation the travel is neglected (as in :class:`PadRotationSpeed`).
    """

    eccentricity: float
    orbital_speed: float
    pad_speed: float = 0.0
    travel: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "eccentricity", positive("kind.eccentricity", self.eccentricity, "m")
        )
        object.__setattr__(
            self, "orbital_speed", positive("kind.orbital_speed", self.orbital_speed, "rad/s")
        )
        object.__setattr__(
            self, "pad_speed", float(non_negative("kind.pad_speed", self.pad_speed, "rad/s"))
        )
        if not isinstance(self.travel, bool):
            raise InvalidParameterError("kind.travel", self.travel, "True or False")
        if self.pad_speed > 0.0 and self.travel:
            raise InvalidParameterError(
                "kind.travel", True, "False when pad_speed > 0 (the rotating pad's model "
                "neglects travel)",
            )  # fmt: skip

    @property
    def speed_model(self) -> SpeedModel:
        """The :class:`SpeedModel` of the round-pad law for this motion."""
        if self.pad_speed > 0.0:
            return PadRotationSpeed(self.pad_speed)
        return EllipticSpeed() if self.travel else OrbitSpeed()


@dataclass(frozen=True, slots=True)
class RotaryMotion:
    """A rotary tool (disk sander, polisher): the pad spins about its centre at ``spindle_speed``.

    The abrasive at distance r from the spindle axis moves at ``omega r``; the removal rate
    integrates ``p omega r`` over the contact. The travel is neglected, as eq. 3.9 neglects it
    for the orbital: the time-invariant speed at a point is ``|omega z x r + v_l|``, whose mean
    over the directions of ``r`` differs from ``omega r`` by a relative ``(v_l / omega r)^2 / 4``
    to leading order (1e-6 at 2 cm from the axis, 0.1 m/s and 2500 rad/s; the first order cancels
    between r and -r, where the pressure is the same); only the few
    millimetres about the axis, where little is removed, see more.

    Parameters
    ----------
    spindle_speed : float
        Rotational speed omega, rad/s.
    """

    spindle_speed: float

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "spindle_speed", positive("kind.spindle_speed", self.spindle_speed, "rad/s")
        )


@dataclass(frozen=True, slots=True)
class BeltMotion:
    """A belt sander: the belt runs over a rectangular platen at ``belt_speed`` along the pad's
    length axis.

    Every point of the contact moves at the same velocity relative to the part: the belt's
    velocity relative to the tool plus the tool's travel, so the abrasive speed is
    ``|v_b b + v_l t| = sqrt(v_b^2 + v_l^2 + 2 v_b v_l cos(angle))`` with ``b`` the belt's
    direction (the pad's length axis), ``t`` the travel's and ``angle`` the pad's angle to the
    travel: faster when the belt runs with the travel than against it.

    Parameters
    ----------
    belt_speed : float
        Belt speed over the platen v_b, m/s; negative runs the belt the other way.
    """

    belt_speed: float

    def __post_init__(self) -> None:
        v = scalar("kind.belt_speed", self.belt_speed, "m/s")
        if v == 0.0:
            raise ParameterOutOfRangeError("kind.belt_speed", v, "a non-zero speed in m/s")
        object.__setattr__(self, "belt_speed", v)


ToolKind = OrbitalMotion | RotaryMotion | BeltMotion


@dataclass(frozen=True, slots=True)
class Tool:
    """One abrasive tool: pad shape, kind of motion and linear-elastic pad.

    Parameters
    ----------
    shape : RoundPad or RectangularPad
    kind : OrbitalMotion, RotaryMotion or BeltMotion
    pad_modulus : float
        Young's modulus of the pad, Pa.
    pad_thickness : float
        Pad thickness, m.
    max_compression_fraction : float
        Share of the thickness up to which the linear-elastic pad is trusted, as in
        :class:`Sander` (default 0.5).

    Notes
    -----
    A belt needs a rectangular platen; a random-orbital pad's rotation (``pad_speed``) needs a
    round pad. Everything else combines.

    Examples
    --------
    >>> palm = Tool(RectangularPad(0.114, 0.102), OrbitalMotion(0.0012, 1200.0), 672e3, 0.009)
    >>> round(palm.stiffness / 1e6, 2)
    74.67
    >>> Tool.from_sander(Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)).shape
    RoundPad(radius=0.0285)
    """

    shape: PadShape
    kind: ToolKind
    pad_modulus: float
    pad_thickness: float
    max_compression_fraction: float = 0.5

    def __post_init__(self) -> None:
        if not isinstance(self.shape, RoundPad | RectangularPad):
            raise InvalidParameterError("tool.shape", self.shape, "a RoundPad or RectangularPad")
        if not isinstance(self.kind, OrbitalMotion | RotaryMotion | BeltMotion):
            raise InvalidParameterError(
                "tool.kind", self.kind, "an OrbitalMotion, RotaryMotion or BeltMotion"
            )
        if isinstance(self.kind, BeltMotion) and not isinstance(self.shape, RectangularPad):
            raise InvalidParameterError(
                "tool.shape", self.shape, "a RectangularPad (a belt runs over a rectangular platen)"
            )
        if (
            isinstance(self.kind, OrbitalMotion)
            and self.kind.pad_speed > 0.0
            and not isinstance(self.shape, RoundPad)
        ):
            raise InvalidParameterError(
                "tool.kind.pad_speed",
                self.kind.pad_speed,
                "0 for a rectangular pad (a palm sander's pad does not turn)",
            )
        check_pad(self, "tool")

    @classmethod
    def from_sander(cls, sander: Sander, *, pad_speed: float = 0.0, travel: bool = False) -> Tool:
        """The round orbital tool of a :class:`Sander`."""
        return cls(
            RoundPad(sander.pad_radius),
            OrbitalMotion(sander.eccentricity, sander.orbital_speed, pad_speed, travel),
            sander.pad_modulus,
            sander.pad_thickness,
            sander.max_compression_fraction,
        )

    @property
    def is_round_orbital(self) -> bool:
        """Whether this is the round (random-)orbital sander of :class:`Sander`."""
        return isinstance(self.shape, RoundPad) and isinstance(self.kind, OrbitalMotion)

    def as_sander(self) -> Sander:
        """The :class:`Sander` of a round orbital tool, for the round-pad law."""
        if not (isinstance(self.shape, RoundPad) and isinstance(self.kind, OrbitalMotion)):
            raise InvalidParameterError("tool", self, "a round orbital tool")
        return Sander(
            self.shape.radius,
            self.kind.eccentricity,
            self.kind.orbital_speed,
            self.pad_modulus,
            self.pad_thickness,
            self.max_compression_fraction,
        )

    @property
    def stiffness(self) -> float:
        """Pressure per unit compression, Pa/m."""
        return self.pad_modulus / self.pad_thickness

    @property
    def max_compression(self) -> float:
        """Largest compression the pad model is trusted for, m."""
        return self.max_compression_fraction * self.pad_thickness
