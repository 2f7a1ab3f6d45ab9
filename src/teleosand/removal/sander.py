"""Physical parameters of the sander and of the material being sanded, in SI units."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..checks import positive
from ..errors import ParameterOutOfRangeError

__all__ = ["Preston", "Sander"]


@dataclass(frozen=True, slots=True)
class Sander:
    """A random orbital sander with a linear-elastic pad (thesis sec. 3.3-3.4).

    Parameters
    ----------
    pad_radius : float
        Radius R of the sanding pad, m.
    eccentricity : float
        Orbital eccentricity E, the offset of the pad centre from the motor axis, m.
    orbital_speed : float
        Rotational speed of the orbital motion omega_m, rad/s.
    pad_modulus : float
        Young's modulus of the pad (script E in the thesis), Pa.
    pad_thickness : float
        Pad thickness tau, m.
    max_compression_fraction : float
        Share of the pad thickness up to which the linear-elastic pad model is trusted,
        0 < fraction <= 1 (default 0.5). The law and the simulator refuse a force whose
        largest compression exceeds ``max_compression_fraction * pad_thickness``; the
        controller clamps its command below it.

    Notes
    -----
    The pad is modelled as a bed of independent springs (eq. 3.18): the pressure is
    ``stiffness * compression`` with ``stiffness = pad_modulus / pad_thickness``.

    That is a small-strain model, and the bound on the compression is a modelling choice, not
    a property of the thesis's pad: an elastomer foam's compressive stress-strain curve is
    close to linear up to about half its thickness (strain 0.5) and stiffens sharply beyond,
    as its cells collapse and it densifies; at the full thickness the pad's backing plate
    would touch the part. The default 0.5 keeps the model where it is close to linear and
    far from that contact; a pad measured to stay linear further may set a larger fraction.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> round(pad.stiffness / 1e6, 2)  # MPa per metre of compression
    74.67
    >>> round(pad.max_compression * 1e3, 3)  # mm: half the 9 mm pad
    4.5
    """

    pad_radius: float
    eccentricity: float
    orbital_speed: float
    pad_modulus: float
    pad_thickness: float
    max_compression_fraction: float = 0.5

    def __post_init__(self) -> None:
        for name, unit in (("pad_radius", "m"), ("eccentricity", "m"), ("orbital_speed", "rad/s")):
            object.__setattr__(self, name, positive(f"sander.{name}", getattr(self, name), unit))
        check_pad(self, "sander")

    @property
    def stiffness(self) -> float:
        """Pressure per unit compression, ``pad_modulus / pad_thickness``, Pa/m."""
        return self.pad_modulus / self.pad_thickness

    @property
    def max_compression(self) -> float:
        """Largest pad compression the model is valid for, m: fraction times thickness."""
        return self.max_compression_fraction * self.pad_thickness

    @property
    def orbit_speed(self) -> float:
        """Speed of the pad centre on its orbit, ``eccentricity * orbital_speed``, m/s (eq. 3.9)."""
        return self.eccentricity * self.orbital_speed


@dataclass(frozen=True, slots=True)
class Preston:
    """Preston's coefficient k_p of a pad-abrasive-material combination (eq. 3.1).

    Parameters
    ----------
    coefficient : float
        Removal rate per unit pressure and abrasive speed, m s^2/kg (= 1/Pa).

    Examples
    --------
    >>> Preston(1.362e-9).coefficient
    1.362e-09
    """

    coefficient: float

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "coefficient", positive("preston.coefficient", self.coefficient, "m s^2/kg")
        )


def check_pad(owner: Any, prefix: str) -> None:
    """Check and normalise ``owner``'s linear-elastic pad fields in place (a frozen
    dataclass's ``pad_modulus``, ``pad_thickness``, ``max_compression_fraction``), naming
    them ``prefix.field`` in errors."""
    for name, unit in (("pad_modulus", "Pa"), ("pad_thickness", "m")):
        object.__setattr__(owner, name, positive(f"{prefix}.{name}", getattr(owner, name), unit))
    fraction = positive(f"{prefix}.max_compression_fraction", owner.max_compression_fraction, "")
    if fraction > 1.0:
        raise ParameterOutOfRangeError(
            f"{prefix}.max_compression_fraction",
            fraction,
            "> 0 and <= 1 (a share of the pad thickness)",
        )
    object.__setattr__(owner, "max_compression_fraction", fraction)
