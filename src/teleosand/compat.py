"""The interface of the thesis's ``OrbitalDepthControl`` (Appendix E) over teleosand's law.

Code written against the thesis switches by changing one import::

    from teleosand.compat import OrbitalDepthControl

The attributes and ``calculate(**kwargs) -> (force, case)`` behave as documented there, with
the thesis's case numbers (0 flat, 1 unconstrained, 2 fully constrained, 3 partially
constrained). Differences, all deliberate: the partially constrained force is exact (a
bracketed root, not a bounded minimisation of the error) and uses the exact removal width
unless ``width="thesis"``; any surface shape is accepted, not only flat and doubly convex
ones; bad input raises :class:`~teleosand.removal.InvalidParameterError`.
"""

from __future__ import annotations

import math
from typing import Any

from .errors import InvalidParameterError, ParameterOutOfRangeError
from .removal import ContactCase, Preston, Sander, WidthModel, force_for_depth

__all__ = ["OrbitalDepthControl"]

# Sander() wants a modulus and a thickness; the thesis's class takes only their ratio.
_UNIT_THICKNESS = 1.0


class OrbitalDepthControl:
    """Force for a desired average depth, with the attributes of the thesis's class.

    Attributes (SI units, as in the thesis): ``kp`` Preston coefficient, ``R`` pad radius,
    ``E`` eccentricity, ``stiffness`` pad modulus over thickness, ``hbar`` desired average
    depth, ``omega_m`` orbital speed, ``k1`` >= ``k2`` principal curvatures, ``vl`` travel
    speed, ``phi`` angle between travel and the k2 principal direction (see DESIGN notes:
    the thesis's docstring names the other axis, its formula uses this one).

    Examples
    --------
    >>> odc = OrbitalDepthControl(R=0.0285, E=0.0047, stiffness=672e3 / 0.009,
    ...                           omega_m=350.0, hbar=10e-6, k1=2.0, k2=1.33)
    >>> force, case = odc.calculate(vl=0.1)
    >>> round(force, 3), case
    (21.532, 1)
    """

    def __init__(self, *, width: WidthModel = "exact", **kwargs: float) -> None:
        self.kp = 1.362e-9
        self.R = 44.5 / 1000
        self.E = 4.8 / 1000  # the thesis's code default (its text uses 4.7 mm)
        self.stiffness = 0.0
        self.hbar = 0.0
        self.omega_m = 0.0
        self.k1 = 0.0
        self.k2 = 0.0
        self.vl = 0.0
        self.phi = math.pi / 2
        self.width: WidthModel = width
        self._set_vars(kwargs)

    def _set_vars(self, values: dict[str, Any]) -> None:
        for name, value in values.items():
            if name not in _ATTRIBUTES:
                raise InvalidParameterError(name, value, f"one of {', '.join(_ATTRIBUTES)}")
            setattr(self, name, value)

    def calculate(self, **kwargs: float) -> tuple[float, int]:
        """Force (N) for ``hbar`` at the current state, and the thesis's contact-case number."""
        self._set_vars(kwargs)
        self.vl = abs(self.vl)
        if not self.stiffness > 0.0 and not (self.k1 == 0.0 and self.k2 == 0.0):
            raise ParameterOutOfRangeError("stiffness", self.stiffness, "> 0 Pa/m")
        sander = Sander(
            pad_radius=self.R,
            eccentricity=self.E,
            orbital_speed=self.omega_m,
            pad_modulus=(self.stiffness if self.stiffness > 0.0 else 1.0) * _UNIT_THICKNESS,
            pad_thickness=_UNIT_THICKNESS,
        )
        result = force_for_depth(
            float(self.hbar),
            float(self.vl),
            float(self.k1),
            float(self.k2),
            float(self.phi),
            sander=sander,
            preston=Preston(self.kp),
            width=self.width,
        )
        return float(result.force), ContactCase(int(result.case)).thesis_code


_ATTRIBUTES = ("kp", "R", "E", "stiffness", "hbar", "omega_m", "k1", "k2", "vl", "phi", "width")
