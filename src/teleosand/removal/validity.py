"""Where the linear-elastic pad model holds: the bound on the pad's compression.

The pad is a bed of independent linear springs (eq. 3.18), a model that holds only while its
largest compression stays below :attr:`Sander.max_compression <.sander.Sander.max_compression>`
(a stated share of the pad thickness). The compression grows with the force alone, whatever
the speed, heading or width model, so the bound is one largest force per curvature.
"""

from __future__ import annotations

from typing import Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from ..checks import FloatOrArray, curvature_pair
from ..errors import InvalidParameterError, ModelValidityError
from . import _kernels
from .sander import Sander

__all__ = ["BeyondModel", "max_force_within_model", "within_model"]

#: What the law does with a result beyond the bound: refuse it, or flag it in the result.
BeyondModel = Literal["raise", "flag"]


class PadBound(Protocol):
    """Anything that states the bound of its pad model: a :class:`Sander` or a ``Tool``."""

    @property
    def max_compression(self) -> float: ...


# Relative slack for rounding: a force at the bound computed from the bound's own offset
# must count as within it.
_SLACK = 1e-9


def max_force_within_model(k1: float, k2: float, sander: Sander) -> float:
    """Largest contact force whose pad compression stays within the model's bound, N.

    Parameters
    ----------
    k1, k2 : float
        Principal curvatures at the tool, 1/m, ``k1 >= k2``.
    sander : Sander

    Notes
    -----
    The largest compression is the offset less the lowest point of the part under the pad
    (the rim on saddles and concave parts), so the bound is the force at the offset
    ``max_compression + min(0, k2) R^2 / 2``.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> round(max_force_within_model(0.0, 0.0, pad), 1)  # flat: s * 4.5 mm * pi R^2
    857.4
    """
    c1, c2 = curvature_pair(k1, k2)
    R = sander.pad_radius
    d = sander.max_compression + _kernels.min_offset(float(c2), R)
    return float(_kernels.force_and_area(d, float(c1), float(c2), R, sander.stiffness)[0])


def within_model(
    compression: FloatOrArray,
    value: FloatOrArray,
    *,
    sander: PadBound,
    name: str,
    beyond_model: BeyondModel,
    unit: str = "",
) -> bool | NDArray[np.bool_]:
    """Whether each compression (m) is within the bound; with ``"raise"``, refuse any beyond.

    ``value`` is the input that asked for the compression (the depth or the force, broadcast
    to the compression's shape, in ``unit``), named ``name`` in the error; for arrays the
    error names the first element beyond the bound by its index.
    """
    limit = sander.max_compression
    comp = np.asarray(compression)
    ok = comp <= limit * (1.0 + _SLACK)
    if beyond_model == "raise" and not ok.all():
        if comp.ndim == 0:
            where, bad = name, float(comp)
            shown = _with_unit(float(np.asarray(value)), unit)
        else:
            i = np.unravel_index(int(np.argmax(~ok)), comp.shape)
            where = f"{name}[{', '.join(str(int(j)) for j in i)}]"
            bad, shown = float(comp[i]), _with_unit(float(np.asarray(value)[i]), unit)
        raise ModelValidityError(where, shown, compression=bad, limit=limit)
    return bool(ok) if comp.ndim == 0 else ok


def _with_unit(value: float, unit: str) -> float | str:
    return f"{value:.6g} {unit}" if unit else value


def check_beyond_model(beyond_model: object) -> BeyondModel:
    """``beyond_model`` after checking it is ``"raise"`` or ``"flag"``."""
    if beyond_model == "raise":
        return "raise"
    if beyond_model == "flag":
        return "flag"
    raise InvalidParameterError("beyond_model", beyond_model, "'raise' or 'flag'")
