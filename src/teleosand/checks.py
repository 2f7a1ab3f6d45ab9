"""Input checks of parameters, shared by every package (SI values, named in errors).

Each check raises the specific :mod:`~teleosand.errors` subclass, naming the parameter and
what is allowed, and returns the value as a float or a float array: :func:`finite` and
:func:`non_negative` broadcast over arrays (the law's inputs); :func:`scalar`,
:func:`at_least` and :func:`positive` take one real number (a parameter object's field);
:func:`finite_array` names the first bad element by its index.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import (
    CurvatureOrderError,
    InvalidParameterError,
    NonFiniteParameterError,
    ParameterOutOfRangeError,
)

FloatOrArray = float | NDArray[np.float64]


def _first_bad(values: NDArray[np.float64], bad: NDArray[np.bool_]) -> float:
    return float(values[np.argmax(bad)])


def finite(name: str, value: Any, unit: str) -> FloatOrArray:
    """Return ``value`` as a float (or float array) after checking it is finite."""
    if isinstance(value, float | int) and not isinstance(value, bool):
        x = float(value)
        if not math.isfinite(x):
            raise NonFiniteParameterError(name, x, f"a finite number in {unit}")
        return x
    arr = np.asarray(value, dtype=np.float64)
    bad = ~np.isfinite(arr)
    if bad.any():
        raise NonFiniteParameterError(name, _first_bad(arr, bad), f"a finite number in {unit}")
    return arr if arr.ndim else float(arr)


def non_negative(name: str, value: Any, unit: str) -> FloatOrArray:
    """Return ``value`` after checking it is finite and ``>= 0``."""
    x = finite(name, value, unit)
    if isinstance(x, float):
        if x < 0.0:
            raise ParameterOutOfRangeError(name, x, f"finite and >= 0 {unit}")
        return x
    bad = x < 0.0
    if bad.any():
        raise ParameterOutOfRangeError(name, _first_bad(x, bad), f"finite and >= 0 {unit}")
    return x


def scalar(name: str, value: Any, unit: str) -> float:
    """``value`` as a float, after checking it is one finite real number."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ParameterOutOfRangeError(name, value, f"a single finite number in {unit}")
    x = float(value)
    if not math.isfinite(x):
        raise NonFiniteParameterError(name, x, f"a finite number in {unit}")
    return x


def at_least(
    name: str,
    value: Any,
    unit: str,
    low: float = 0.0,
    *,
    strict: bool = False,
    infinite: bool = False,
    error: type[InvalidParameterError] | None = None,
) -> float:
    """``value`` as a float, after checking it is ``>= low`` (``> low`` if ``strict``).

    ``infinite`` admits +inf (an unlimited rate, say); ``error`` replaces the error class (a
    package's own subclass of :class:`~teleosand.errors.InvalidParameterError`).
    """
    rel = ">" if strict else ">="
    allowed = f"{'' if infinite else 'finite and '}{rel} {low:g} {unit}"
    try:
        x = scalar(name, value, unit) if not infinite or value != math.inf else math.inf
    except InvalidParameterError:
        if error is None:
            raise
        raise error(name, value, allowed) from None
    if x < low or (strict and x == low):
        raise (error or ParameterOutOfRangeError)(name, x, allowed)
    return x


def positive(name: str, value: Any, unit: str) -> float:
    """``value`` as a float, after checking it is one finite number ``> 0``."""
    return at_least(name, value, unit, 0.0, strict=True)


def finite_array(name: str, value: Any, unit: str) -> NDArray[np.float64]:
    """``value`` as a float array, after checking every element is finite."""
    arr = np.asarray(value, dtype=np.float64)
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.argmax(bad.ravel()))
        raise NonFiniteParameterError(
            f"{name}[{i}]", float(arr.ravel()[i]), f"a finite number in {unit}"
        )
    return arr


#: Curvatures smaller in magnitude than this (1/m; a radius beyond 1000 km) are taken as zero:
#: under any pad they bend the part by less than a picometre, and below it the closed forms
#: would divide by numbers that underflow.
CURVATURE_FLOOR = 1e-9


def _snap(k: FloatOrArray) -> FloatOrArray:
    if isinstance(k, float):
        return 0.0 if abs(k) < CURVATURE_FLOOR else k
    return np.where(np.abs(k) < CURVATURE_FLOOR, 0.0, k)


def curvature_pair(k1: Any, k2: Any) -> tuple[FloatOrArray, FloatOrArray]:
    """Return the principal curvatures after checking they are finite and ``k1 >= k2``.

    Magnitudes below :data:`CURVATURE_FLOOR` come back as exactly zero.
    """
    c1 = finite("k1", k1, "1/m")
    c2 = finite("k2", k2, "1/m")
    if isinstance(c1, float) and isinstance(c2, float):
        if c1 < c2:
            raise CurvatureOrderError(
                "k1", c1, f">= k2 = {c2!r} 1/m (k1 is the larger principal curvature)"
            )
        return _snap(c1), _snap(c2)
    a1, a2 = np.broadcast_arrays(np.asarray(c1), np.asarray(c2))
    bad = a1 < a2
    if bad.any():
        i = np.argmax(bad)
        raise CurvatureOrderError(
            "k1",
            float(a1.flat[i]),
            f">= k2 = {float(a2.flat[i])!r} 1/m (k1 is the larger principal curvature)",
        )
    return _snap(c1), _snap(c2)
