"""Models of the mean speed of the abrasive against the part (thesis sec. 3.3).

A speed model is a strategy object passed to the law (``speed_model=EllipticSpeed()``). The
thesis uses :class:`OrbitSpeed`, ``E * omega_m`` (eq. 3.9); :class:`EllipticSpeed` is the exact
orbit-averaged speed of a pad that also translates (eqs. 3.12-3.13); :class:`PadRotationSpeed`
adds the free rotation of the pad (eq. 3.8) and averages it over the contact, weighted by the
pressure, since that is where the removal happens.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.special import ellipe

from ..checks import FloatOrArray, non_negative
from . import polar
from .sander import Sander

__all__ = [
    "EllipticSpeed",
    "OrbitSpeed",
    "PadRotationSpeed",
    "SpeedModel",
    "mean_circle_speed",
]


def mean_circle_speed(a: Any, b: Any) -> FloatOrArray:
    """Mean of ``|u + w|`` over a full turn of ``u`` relative to ``w``, ``|u| = a``, ``|w| = b``.

    Equal to ``(2 / pi) (a + b) E(4 a b / (a + b)^2)`` with E the complete elliptic integral
    of the second kind in the *parameter* convention. The thesis's eq. 3.13 is the same
    quantity written as two terms, one with a negative parameter; the imaginary-modulus
    transformation ``E(-m) = sqrt(1 + m) E(m / (1 + m))`` folds them into this one, which has
    no cancellation and no 0 * infinity at ``a = b``.
    """
    a_arr = np.asarray(a, dtype=np.float64)
    b_arr = np.asarray(b, dtype=np.float64)
    total = a_arr + b_arr
    with np.errstate(invalid="ignore", divide="ignore"):
        m = np.where(total > 0.0, 4.0 * a_arr * b_arr / (total * total), 0.0)
    out = (2.0 / math.pi) * total * ellipe(m)
    return float(out) if out.ndim == 0 else out


class SpeedModel(ABC):
    """Mean abrasive speed (m/s) that multiplies the pressure in Preston's law (eq. 3.7)."""

    #: Whether the speed varies over the pad, so that it must be averaged over the contact.
    varies_over_pad: bool = False

    @abstractmethod
    def mean_speed(self, sander: Sander, travel_speed: Any) -> FloatOrArray:
        """Mean abrasive speed, m/s, for a pad moving at ``travel_speed`` (m/s).

        For models whose speed varies over the pad this is the plain average over the pad;
        the law uses :meth:`contact_weighted_speed` instead.
        """

    def contact_weighted_speed(
        self, sander: Sander, travel_speed: float, k1: float, k2: float, offset: float
    ) -> float:
        """Pressure-weighted mean abrasive speed over the contact at ``offset`` (m), m/s."""
        return float(self.mean_speed(sander, travel_speed))

    def radial_weights(self, sander: Sander) -> tuple[float, NDArray[np.float64]] | None:
        """For a speed that varies over the pad: the speed as a polynomial, for the compiled law.

        Returns ``(v0, w)``, the speed at radius r being ``v0 * (1 + sum_n w[n-1] (r/R)^(2n))``
        to 1e-14, or None (the default) where the model has no such form: the law then
        integrates :meth:`contact_weighted_speed` in Python, point by point.
        """
        return None


@dataclass(frozen=True, slots=True)
class OrbitSpeed(SpeedModel):
    """``E * omega_m``: the orbit alone, pad rotation and travel neglected (eq. 3.9).

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> round(OrbitSpeed().mean_speed(pad, 0.1), 4)
    1.645
    """

    def mean_speed(self, sander: Sander, travel_speed: Any) -> FloatOrArray:
        v = sander.orbit_speed
        if isinstance(travel_speed, float | int):
            return v
        return np.full(np.shape(travel_speed), v)


@dataclass(frozen=True, slots=True)
class EllipticSpeed(SpeedModel):
    """Orbit-averaged speed of an orbiting pad that travels at ``v_l`` (eqs. 3.12-3.13).

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> v = EllipticSpeed().mean_speed(pad, 0.1)
    >>> round(100 * (pad.orbit_speed / v - 1), 2)  # eq. 3.9's error at 0.1 m/s, %
    -0.09
    """

    def mean_speed(self, sander: Sander, travel_speed: Any) -> FloatOrArray:
        v = non_negative("speed", travel_speed, "m/s")
        return mean_circle_speed(sander.orbit_speed, v)


@dataclass(frozen=True, slots=True)
class PadRotationSpeed(SpeedModel):
    """Orbit plus the free rotation of the pad, eq. 3.8, for a stationary pad.

    At radius r the abrasive moves at ``|E omega_m + r omega_p|`` combined over the relative
    phase; its time average is :func:`mean_circle_speed` of ``E omega_m`` and ``r omega_p``.
    Travel speed is neglected (it changes the mean by 0.1 %, sec. 3.3.2).

    Parameters
    ----------
    pad_speed : float
        Rotational speed of the free pad omega_p, rad/s (Poiree et al. measured 211 rpm
        against 5946 rpm orbital).
    """

    pad_speed: float
    varies_over_pad = True

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "pad_speed", float(non_negative("pad_speed", self.pad_speed, "rad/s"))
        )

    def speed_at_radius(self, sander: Sander, r: Any) -> FloatOrArray:
        """Orbit-averaged abrasive speed at radius ``r`` (m) from the pad centre, m/s."""
        return mean_circle_speed(sander.orbit_speed, self.pad_speed * np.asarray(r))

    def mean_speed(self, sander: Sander, travel_speed: Any) -> FloatOrArray:
        """Average over the whole pad, equally weighted (a flat part)."""
        R = sander.pad_radius
        x, w = np.polynomial.legendre.leggauss(64)
        r = 0.5 * R * (x + 1.0)
        value = float(np.dot(w, self._speed(sander, r) * r) * 0.5 * R * 2.0 / (R * R))
        if isinstance(travel_speed, float | int):
            return value
        return np.full(np.shape(travel_speed), value)

    def contact_weighted_speed(
        self, sander: Sander, travel_speed: float, k1: float, k2: float, offset: float
    ) -> float:
        R, s = sander.pad_radius, sander.stiffness
        force = polar.weighted_integral(offset, k1, k2, R, s)
        if force <= 0.0:
            return float(self._speed(sander, np.zeros(1))[0])
        return (
            polar.weighted_integral(offset, k1, k2, R, s, lambda r: self._speed(sander, r)) / force
        )

    def radial_weights(self, sander: Sander) -> tuple[float, NDArray[np.float64]] | None:
        """The orbit speed and the series of the speed in ``u = (r / R)^2`` about the centre.

        With ``q = (omega_p R / (E omega_m))^2`` the orbit-averaged speed at radius r is
        ``E omega_m * sum_n C(1/2, n)^2 (q u)^n``: the mean over the phase of
        ``|1 + t e^(i phi)|`` is the squared modulus series of the binomial ``(1 + z)^(1/2)``.
        It converges for ``q < 1`` (the rim slower than the orbit) and is cut where the
        rest is below 1e-14; a pad whose rim turns nearly as fast as the orbit gets None.
        """
        orbit = sander.orbit_speed
        q = (self.pad_speed * sander.pad_radius / orbit) ** 2 if orbit > 0.0 else math.inf
        if q == 0.0:
            return orbit, np.zeros(0)
        weights: list[float] = []
        binomial = 1.0  # C(1/2, n)
        for n in range(1, _MAX_TERMS + 1):
            binomial *= (0.5 - (n - 1)) / n
            term = binomial * binomial * q**n
            weights.append(term)
            # the terms fall faster than q^n: their rest is below term * q / (1 - q)
            if q < 1.0 and term * q / (1.0 - q) < _SERIES_TOLERANCE:
                return orbit, np.array(weights)
        return None

    def _speed(self, sander: Sander, r: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(mean_circle_speed(sander.orbit_speed, self.pad_speed * r))


# The speed series of PadRotationSpeed: at most this many terms, cut at this rest.
_MAX_TERMS = 64
_SERIES_TOLERANCE = 1e-14
