"""Sandpaper wear: the removal efficiency of a sheet falls as its abrasive dulls.

A fresh sheet removes at Preston's rate (thesis eq. 3.1); a used one removes a share
``eta <= 1`` of it. The thesis names this as future work (sec. 8.2.5): the efficiency of a
sheet is estimated from how much it has been used, and depth control asks for ``depth /
eta``. Two forms of the literature are modelled, each an exponential decay to a floor:

- by the volume the sheet has removed, :class:`VolumeWear`:
  ``eta(V) = floor + (1 - floor) exp(-V / volume_scale)``;
- by the time the sheet has been sanding (in contact), :class:`TimeWear`:
  ``eta(t) = floor + (1 - floor) exp(-t / time_constant)``.

The sheet's state ``used`` is the volume it has removed (m^3) for the first and its sanding
time (s) for the second. With Preston's law the volume rate of a sheet is
``dV/dt = eta(V) k_p F v`` (``F`` the force on the part, ``v`` the mean abrasive speed), the
same ``eta`` scaling every point under the pad: a worn sheet removes ``eta`` times the
depth of a fresh one everywhere (removal is linear in ``k_p``).

:func:`paper_history` integrates the state over a history of steps with ``k_p F v`` held over
each, exactly: for the volume form, with ``u = exp(V / V0)`` the ODE is linear,
``du/dt = (r / V0) (a u + 1 - a)`` (``a`` the floor, ``r = k_p F v``), whose solution over a
step of duration ``dt``, written so that it neither overflows nor cancels, is::

    dV = a r dt + V0 log1p((1 - a) exp(-V / V0) g),   g = (1 - exp(-s)) / a,  s = a r dt / V0

(``g = r dt / V0`` at ``a = 0``). The time form's state advances by ``dt`` in contact, and
its mean efficiency over the step is the exponential's mean.

Examples
--------
>>> w = VolumeWear(floor=0.4, volume_scale=10e-6)  # 10 cm^3
>>> round(efficiency(w, 0.0), 3), round(efficiency(w, 10e-6), 3), efficiency(w, 1.0)
(1.0, 0.621, 0.4)
>>> h = paper_history(w, [5e-6, 5e-6], [60.0, 60.0])  # a fresh sheet: 5 cm^3 a minute
>>> [round(v * 1e6, 3) for v in h.used.tolist()], round(h.removed * 1e6, 3)
([4.405, 8.018], 8.018)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import at_least, finite_array, positive, scalar
from ..errors import InvalidParameterError, ParameterOutOfRangeError

__all__ = ["PaperHistory", "TimeWear", "VolumeWear", "WearModel", "efficiency", "paper_history"]

Array = NDArray[np.float64]


_FLOOR = "a number >= 0 and <= 1 (the worn sheet's share of a fresh one's removal)"


def _floor(owner: Any) -> None:
    try:
        floor = scalar("wear.floor", owner.floor, "")
    except InvalidParameterError as err:  # the whole range, not the check's "finite number"
        raise type(err)("wear.floor", owner.floor, _FLOOR) from None
    if not 0.0 <= floor <= 1.0:
        raise ParameterOutOfRangeError("wear.floor", floor, _FLOOR)
    object.__setattr__(owner, "floor", floor)


@dataclass(frozen=True, slots=True)
class VolumeWear:
    """Efficiency falling with the volume the sheet has removed.

    Parameters
    ----------
    floor : float
        Efficiency of a fully worn sheet, ``eta_inf``, 0 to 1 (1: no wear).
    volume_scale : float
        The volume ``V0`` over which the excess ``1 - floor`` falls by ``e``, m^3.

    Examples
    --------
    >>> VolumeWear(0.4, 10e-6).label
    'wear to 0.4 over 10 cm^3 removed'
    """

    floor: float
    volume_scale: float

    def __post_init__(self) -> None:
        _floor(self)
        object.__setattr__(
            self, "volume_scale", positive("wear.volume_scale", self.volume_scale, "m^3")
        )

    @property
    def unit(self) -> str:
        """The unit of the sheet's state: ``"m^3"`` (the volume it has removed)."""
        return "m^3"

    @property
    def label(self) -> str:
        """A short description for tables and titles."""
        return f"wear to {self.floor:g} over {self.volume_scale * 1e6:.4g} cm^3 removed"


@dataclass(frozen=True, slots=True)
class TimeWear:
    """Efficiency falling with the time the sheet has been sanding (in contact).

    Parameters
    ----------
    floor : float
        Efficiency of a fully worn sheet, ``eta_inf``, 0 to 1 (1: no wear).
    time_constant : float
        The sanding time over which the excess ``1 - floor`` falls by ``e``, s.

    Examples
    --------
    >>> round(efficiency(TimeWear(0.5, 600.0), 600.0), 4)
    0.6839
    """

    floor: float
    time_constant: float

    def __post_init__(self) -> None:
        _floor(self)
        object.__setattr__(
            self, "time_constant", positive("wear.time_constant", self.time_constant, "s")
        )

    @property
    def unit(self) -> str:
        """The unit of the sheet's state: ``"s"`` (its sanding time)."""
        return "s"

    @property
    def label(self) -> str:
        """A short description for tables and titles."""
        return f"wear to {self.floor:g} over {self.time_constant:g} s of sanding"


WearModel = VolumeWear | TimeWear


def _scale(model: WearModel) -> float:
    if isinstance(model, VolumeWear):
        return model.volume_scale
    if isinstance(model, TimeWear):
        return model.time_constant
    raise InvalidParameterError("wear", repr(model), "a VolumeWear or a TimeWear")


def check_used(model: WearModel, used: Any) -> float:
    """The sheet's state ``used`` as a float, checked finite and ``>= 0`` in its unit."""
    _scale(model)
    return at_least("paper_used", used, model.unit)


def efficiency(model: WearModel, used: float) -> float:
    """The sheet's removal efficiency, 0 to 1, after ``used``.

    Parameters
    ----------
    model : VolumeWear or TimeWear
    used : float
        The volume the sheet has removed (m^3, :class:`VolumeWear`) or its sanding time
        (s, :class:`TimeWear`).

    Returns
    -------
    float
        ``floor + (1 - floor) exp(-used / scale)``.

    Examples
    --------
    >>> round(efficiency(VolumeWear(0.4, 10e-6), 20e-6), 4)
    0.4812
    """
    scale = _scale(model)
    u = check_used(model, used)
    a = model.floor
    return a + (1.0 - a) * math.exp(-u / scale)


@dataclass(frozen=True, eq=False)
class PaperHistory:
    """The sheet over a history of steps.

    Attributes
    ----------
    efficiency : ndarray
        The mean efficiency over each step: what scales that step's removal (the
        efficiency at the step's start where nothing is removed).
    used : ndarray
        The sheet's state at the end of each step (m^3 or s, as the model's ``unit``).
    start : float
        The state before the first step.
    removed : float
        The volume the sheet removed over the history, m^3: the fresh volumes times the
        efficiencies.
    """

    efficiency: Array
    used: Array
    start: float
    removed: float

    @property
    def end(self) -> float:
        """The sheet's state after the last step (``start`` if there is none)."""
        return float(self.used[-1]) if self.used.size else self.start


def paper_history(
    model: WearModel, fresh_volume: ArrayLike, duration: ArrayLike, used: float = 0.0
) -> PaperHistory:
    """Integrate the sheet's state over steps with the fresh removal rate held over each.

    Parameters
    ----------
    model : VolumeWear or TimeWear
    fresh_volume : array_like
        The volume a fresh sheet would remove in each step, ``k_p F v dt``, m^3 (>= 0). A
        step with none is out of contact: a :class:`TimeWear` sheet does not age in it.
    duration : array_like
        Each step's duration, s (>= 0), as many as ``fresh_volume``.
    used : float
        The sheet's state before the first step (m^3 or s, as the model's ``unit``), so that
        a session can be continued.

    Returns
    -------
    PaperHistory

    Notes
    -----
    Exact for ``k_p F v`` constant over each step (the closed form of the module's
    docstring), so a history of any step length carries no integration error; the tests
    check it against :func:`scipy.integrate.solve_ivp`.

    Examples
    --------
    >>> h = paper_history(TimeWear(0.5, 10.0), [1e-9, 0.0, 1e-9], [10.0, 5.0, 10.0])
    >>> h.used.tolist(), [round(e, 4) for e in h.efficiency.tolist()]
    ([10.0, 10.0, 20.0], [0.8161, 0.6839, 0.6163])
    """
    scale = _scale(model)
    state = check_used(model, used)
    fresh = finite_array("fresh_volume", fresh_volume, "m^3").ravel()
    dt = finite_array("duration", duration, "s").ravel()
    if fresh.size != dt.size:
        raise InvalidParameterError(
            "duration", f"{dt.size} values", f"one per step ({fresh.size} fresh volumes)"
        )
    for name, x, unit in (("fresh_volume", fresh, "m^3"), ("duration", dt, "s")):
        if x.size and x.min() < 0.0:
            raise ParameterOutOfRangeError(name, float(x.min()), f"finite and >= 0 {unit}")
    a = model.floor
    eta = np.empty(fresh.size)
    after = np.empty(fresh.size)
    by_volume = isinstance(model, VolumeWear)
    removed = 0.0
    for k in range(fresh.size):
        f = float(fresh[k])
        decay = math.exp(-state / scale)
        now = a + (1.0 - a) * decay
        if f <= 0.0:
            eta[k] = now
        elif by_volume:
            s = a * f / scale
            g = -math.expm1(-s) / a if a > 0.0 else f / scale
            gained = a * f + scale * math.log1p((1.0 - a) * decay * g)
            eta[k] = gained / f
            state += gained
        else:
            tau = float(dt[k])
            if tau > 0.0:
                eta[k] = a + (1.0 - a) * decay * (-math.expm1(-tau / scale)) * scale / tau
            else:
                eta[k] = now
            state += tau
        removed += float(eta[k]) * f
        after[k] = state
    return PaperHistory(eta, after, check_used(model, used), removed)
