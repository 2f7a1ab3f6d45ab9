"""Input checks of the simulator's parameter objects (SI floats, named in errors)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..removal import NonFiniteParameterError, ParameterOutOfRangeError


def finite(name: str, value: Any, unit: str) -> float:
    """``value`` as a float, after checking it is a finite real number."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ParameterOutOfRangeError(name, value, f"a finite number in {unit}")
    x = float(value)
    if not math.isfinite(x):
        raise NonFiniteParameterError(name, x, f"a finite number in {unit}")
    return x


def positive(name: str, value: Any, unit: str) -> float:
    """``value`` as a float, after checking it is finite and ``> 0``."""
    x = finite(name, value, unit)
    if x <= 0.0:
        raise ParameterOutOfRangeError(name, x, f"finite and > 0 {unit}")
    return x


def non_negative(name: str, value: Any, unit: str) -> float:
    """``value`` as a float, after checking it is finite and ``>= 0``."""
    x = finite(name, value, unit)
    if x < 0.0:
        raise ParameterOutOfRangeError(name, x, f"finite and >= 0 {unit}")
    return x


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
