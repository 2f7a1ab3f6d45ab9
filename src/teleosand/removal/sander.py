"""Physical parameters of the sander and of the material being sanded, in SI units."""

from __future__ import annotations

from dataclasses import dataclass

from ..checks import positive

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

    Notes
    -----
    The pad is modelled as a bed of independent springs (eq. 3.18): the pressure is
    ``stiffness * compression`` with ``stiffness = pad_modulus / pad_thickness``.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> round(pad.stiffness / 1e6, 2)  # MPa per metre of compression
    74.67
    """

    pad_radius: float
    eccentricity: float
    orbital_speed: float
    pad_modulus: float
    pad_thickness: float

    def __post_init__(self) -> None:
        for name, unit in (
            ("pad_radius", "m"),
            ("eccentricity", "m"),
            ("orbital_speed", "rad/s"),
            ("pad_modulus", "Pa"),
            ("pad_thickness", "m"),
        ):
            object.__setattr__(self, name, positive(f"sander.{name}", getattr(self, name), unit))

    @property
    def stiffness(self) -> float:
        """Pressure per unit compression, ``pad_modulus / pad_thickness``, Pa/m."""
        return self.pad_modulus / self.pad_thickness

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
