"""The force-for-depth law: the contact force that removes a chosen average depth.

Preston's law averaged over the removal width (eq. 3.15) links the average depth ``h`` removed
by one pass of the pad to the contact force ``f``::

    h = k_p * v * f / (w * v_l)

with ``v`` the mean abrasive speed, ``v_l`` the travel speed and ``w`` the removal width
perpendicular to travel, which depends on the contact and hence on ``f``. The thesis inverts it
case by case (eqs. 3.46-3.49); here the width is exact for every contact region, every surface
shape and every heading, and the one case without a closed form is solved by a bracketed root.
"""

from __future__ import annotations

import contextlib
import functools
import math
from collections.abc import Callable
from functools import partial
from typing import Any, Literal, NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq, minimize_scalar

from ..checks import CURVATURE_FLOOR, FloatOrArray, curvature_pair, finite, non_negative
from ..errors import InvalidParameterError
from . import _kernels
from .contact import ContactCase
from .sander import Preston, Sander
from .speed import OrbitSpeed, SpeedModel
from .validity import BeyondModel, check_beyond_model, within_model

__all__ = ["BoundLaw", "LawResult", "WidthModel", "depth_for_force", "force_for_depth"]

WidthModel = Literal["exact", "thesis"]
_WIDTH_CODES = {"exact": _kernels.WIDTH_EXACT, "thesis": _kernels.WIDTH_THESIS}
_DEFAULT_SPEED = OrbitSpeed()
_CASES = tuple(sorted(ContactCase, key=int))
_FLOOR = CURVATURE_FLOOR
# value, speed, k1, k2, heading, kp * v, pad radius, stiffness; width mode; curvature floor;
# whether the value is a force
_FAST_TYPES = (*(numba.float64,) * 8, numba.int64, numba.float64, numba.boolean)
_PARALLEL_FROM = 20_000  # points; below this the threads' start-up outweighs the gain


class LawResult(NamedTuple):
    """Force, depth and contact of one application of the law: an immutable named tuple.

    For array inputs every attribute is an array of the broadcast shape and ``case`` holds
    the :class:`ContactCase` values as small integers (``ContactCase(result.case[i])``).

    Attributes
    ----------
    force : float or ndarray
        Contact force, N.
    depth : float or ndarray
        Average depth removed over the removal width in one pass, m (eq. 3.5).
    compression : float or ndarray
        Maximum pad compression, m.
    width : float or ndarray
        Removal width perpendicular to travel, m.
    case : ContactCase or ndarray
    solutions : int or ndarray
        How many contact forces remove this depth (0 where none does). More than 1 only on
        saddle and concave parts, where the contact can split into two lobes: there the depth
        need not rise with the force, and :func:`force_for_depth` returns the smallest force.
    within_model : bool or ndarray
        Whether the compression is within the pad model's bound,
        :attr:`Sander.max_compression <teleosand.removal.Sander.max_compression>`; False only
        where the law was called with ``beyond_model="flag"``.

    Notes
    -----
    The depth is *multivalued in the force* where ``solutions > 1``: while two lobes of the
    contact grow towards each other the removal width can grow faster than the force, so the
    depth falls as the force rises, then rises again once the lobes have merged. The inverse
    is then defined as the least force that removes the depth, the safe choice on a robot.
    The count is read off the same scan that brackets that force.
    """

    force: FloatOrArray
    depth: FloatOrArray
    compression: FloatOrArray
    width: FloatOrArray
    case: ContactCase | NDArray[np.int8]
    solutions: int | NDArray[np.int32]
    within_model: bool | NDArray[np.bool_] = True


_new_tuple = tuple.__new__


def _scalar_result(
    force: float, depth: float, comp: float, width: float, case: ContactCase, count: int
) -> LawResult:
    """``LawResult(force, depth, comp, width, case, count)`` without the keyword handling of
    the named tuple's constructor, which on the control tick costs a third of the law."""
    return _new_tuple(LawResult, (force, depth, comp, width, case, count, True))


def _bounded(result: LawResult, sander: Sander, beyond_model: BeyondModel, given: str) -> LawResult:
    """``result`` checked against the pad model's bound: refused, or flagged."""
    comp = result.compression
    if isinstance(comp, float) and comp <= sander.max_compression:
        return result  # the common scalar case: within_model is already True
    value = result.depth if given == "depth" else result.force
    ok = within_model(
        result.compression,
        value,
        sander=sander,
        name=given,
        beyond_model=beyond_model,
        unit="m" if given == "depth" else "N",
    )
    return result._replace(within_model=ok)


def _preston(preston: Preston | float) -> float:
    if isinstance(preston, Preston):
        return preston.coefficient
    return Preston(preston).coefficient


@functools.cache
def _fast_paths() -> tuple[Any, Any]:
    """The compiled fast paths, for a speed constant over the pad and for one that varies,
    looked up once per process."""
    return (
        _kernels.entry_point(_kernels.bound_point, *_FAST_TYPES),
        _kernels.entry_point(_kernels.weighted_bound_point, numba.float64[::1], *_FAST_TYPES),
    )


def _all_scalar(*values: Any) -> bool:
    return all(isinstance(v, float | int) and not isinstance(v, bool) for v in values)


class BoundLaw:
    """The law bound once to a sander, a Preston coefficient and the models: the fast path.

    Everything fixed for a sander is validated here, once; each call checks only what can
    change from one control tick to the next (the inputs are finite and in range, and
    ``k1 >= k2``) and, for Python floats, goes straight to the compiled kernels. The results
    and the errors are those of :func:`force_for_depth` and :func:`depth_for_force`, which
    build one of these per call.

    Parameters
    ----------
    sander : Sander
    preston : Preston or float
        Preston coefficient, m s^2/kg.
    speed_model : SpeedModel
        Mean abrasive speed; the thesis's ``E * omega_m`` by default.
    width : {"exact", "thesis"}
        As in :func:`force_for_depth`; ``"thesis"`` refuses ``k2 < 0`` per call.
    beyond_model : {"raise", "flag"}
        What to do beyond ``sander.max_compression``, as in :func:`force_for_depth`.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> law = BoundLaw(pad, 1.362e-9)
    >>> r = law.force_for_depth(10e-6, 0.1, 2.0, 1.33)
    >>> round(r.force, 3), r.case.name
    (21.532, 'UNCONSTRAINED')
    >>> r == force_for_depth(10e-6, 0.1, 2.0, 1.33, sander=pad, preston=1.362e-9)
    True
    """

    __slots__ = (
        "_R",
        "_beyond",
        "_centre_speed",
        "_exact",
        "_fast",
        "_kp",
        "_kpv",
        "_limit",
        "_mode",
        "_s",
        "_speed_model",
        "_weights",
        "sander",
    )

    def __init__(
        self,
        sander: Sander,
        preston: Preston | float,
        *,
        speed_model: SpeedModel = _DEFAULT_SPEED,
        width: WidthModel = "exact",
        beyond_model: BeyondModel = "raise",
    ) -> None:
        try:
            mode = _WIDTH_CODES[width]
        except (KeyError, TypeError):
            raise InvalidParameterError("width", width, "'exact' or 'thesis'") from None
        self._kp = _preston(preston)
        self._beyond = check_beyond_model(beyond_model)
        if not isinstance(sander, Sander):
            raise InvalidParameterError("sander", sander, "a Sander")
        if not isinstance(speed_model, SpeedModel):
            raise InvalidParameterError("speed_model", speed_model, "a SpeedModel")
        self.sander = sander
        self._speed_model = speed_model
        self._mode = mode
        self._exact = mode == _kernels.WIDTH_EXACT
        self._R = sander.pad_radius
        self._s = sander.stiffness
        self._limit = sander.max_compression
        # The compiled kernels take the abrasive speed as a reference speed times a radial
        # polynomial: the reference is the model's mean speed (a function of the travel speed)
        # and no polynomial where the speed is constant over the pad; the speed at the pad's
        # centre and the model's polynomial where it varies, or no kernels at all (None).
        self._weights: NDArray[np.float64] | None = _kernels.NO_WEIGHTS
        self._centre_speed: float | None = None
        if speed_model.varies_over_pad:
            radial = speed_model.radial_weights(sander)
            self._weights = None if radial is None else radial[1]
            self._centre_speed = None if radial is None else radial[0]
        elif type(speed_model) is OrbitSpeed:
            self._centre_speed = sander.orbit_speed
        # The fast path, for one point given as numbers, where the abrasive speed does not
        # depend on the travel speed; kp * v is then the same float the general path forms.
        self._kpv = self._kp * (self._centre_speed or 0.0)
        self._fast: Callable[..., tuple[float, float, float, float, int, int]] | None = None
        if self._centre_speed is not None and self._weights is not None:
            plain, weighted = _fast_paths()
            self._fast = plain if self._weights.size == 0 else partial(weighted, self._weights)

    def __repr__(self) -> str:
        return (
            f"BoundLaw({self.sander!r}, {self._kp!r}, speed_model={self._speed_model!r}, "
            f"width={'exact' if self._exact else 'thesis'!r}, beyond_model={self._beyond!r})"
        )

    def force_for_depth(
        self, depth: Any, speed: Any, k1: Any, k2: Any, heading: Any = math.pi / 2
    ) -> LawResult:
        """Contact force that removes average depth ``depth`` (m) at ``speed`` (m/s).

        The arguments are those of :func:`force_for_depth` (curvatures 1/m, heading rad).
        """
        fast = self._fast
        if fast is not None:
            try:
                f, h, w, comp, case, count = fast(
                    depth, speed, k1, k2, heading, self._kpv, self._R, self._s, self._mode, _FLOOR,
                    False,
                )  # fmt: skip
            except (TypeError, OverflowError):  # not a number numba converts: the general path
                case = -1
            if case >= 0:
                result = _scalar_result(f, h, comp, w, _CASES[case], count)
                if comp <= self._limit:
                    return result
                return _bounded(result, self.sander, self._beyond, "depth")
        return self._force_for_depth(depth, speed, k1, k2, heading)

    def depth_for_force(
        self, force: Any, speed: Any, k1: Any, k2: Any, heading: Any = math.pi / 2
    ) -> LawResult:
        """Average depth one pass at ``speed`` (m/s) removes with contact force ``force`` (N).

        The arguments are those of :func:`depth_for_force` (curvatures 1/m, heading rad).
        """
        fast = self._fast
        if fast is not None:
            try:
                f, h, w, comp, case, count = fast(
                    force, speed, k1, k2, heading, self._kpv, self._R, self._s, self._mode, _FLOOR,
                    True,
                )  # fmt: skip
            except (TypeError, OverflowError):
                case = -1
            if case >= 0:
                result = _scalar_result(f, h, comp, w, _CASES[case], count)
                if comp <= self._limit:
                    return result
                return _bounded(result, self.sander, self._beyond, "force")
        return self._depth_for_force(force, speed, k1, k2, heading)

    def _reference_speed(self, travel_speed: Any) -> FloatOrArray:
        """The abrasive speed the kernels' radial polynomial multiplies, m/s."""
        if self._centre_speed is not None:
            return self._centre_speed
        return self._speed_model.mean_speed(self.sander, travel_speed)

    def _check_width(self, k2: Any) -> None:
        if not self._exact and np.any(np.asarray(k2) < 0.0):
            raise InvalidParameterError(
                "width", "thesis", "'exact' when k2 < 0 (the thesis's width needs a convex part)"
            )

    def _force_for_depth(self, depth: Any, speed: Any, k1: Any, k2: Any, heading: Any) -> LawResult:
        """The general path: any numbers or arrays, any speed model."""
        self._check_width(k2)
        sander, kp, mode, weights = self.sander, self._kp, self._mode, self._weights
        if _all_scalar(depth, speed, k1, k2, heading) and weights is not None:
            h, v_l, c1, c2, psi = _scalar_inputs(depth, speed, k1, k2, heading, "depth", "m")
            g = h * v_l / (kp * float(self._reference_speed(v_l)))
            f, w, comp, case, count = _kernels.law_from_ratio(
                g, c1, c2, sander.pad_radius, sander.stiffness, psi, mode, weights
            )
            result = LawResult(f, h, comp, w, ContactCase(case), solutions=count)
        else:
            result = self._many(depth, speed, k1, k2, heading, "depth")
        return _bounded(result, sander, self._beyond, "depth")

    def _depth_for_force(self, force: Any, speed: Any, k1: Any, k2: Any, heading: Any) -> LawResult:
        """The general path: any numbers or arrays, any speed model."""
        self._check_width(k2)
        sander, kp, mode, weights = self.sander, self._kp, self._mode, self._weights
        if _all_scalar(force, speed, k1, k2, heading) and weights is not None:
            f, v_l, c1, c2, psi = _scalar_inputs(force, speed, k1, k2, heading, "force", "N")
            ratio, w, comp, case, count = _kernels.law_from_force(
                f, c1, c2, sander.pad_radius, sander.stiffness, psi, mode, weights
            )
            v = float(self._reference_speed(v_l))
            depth = _depth(kp * v * ratio, v_l)
            result = LawResult(f, depth, comp, w, ContactCase(case), solutions=count)
        else:
            result = self._many(force, speed, k1, k2, heading, "force")
        return _bounded(result, sander, self._beyond, "force")

    def _many(
        self, value: Any, speed: Any, k1: Any, k2: Any, heading: Any, given: str
    ) -> LawResult:
        """The law over broadcast arrays, from a depth or a force (``given``)."""
        unit = "m" if given == "depth" else "N"
        x, v_l, c1, c2, psi = _broadcast_inputs(
            value, speed, k1, k2, heading, name=given, unit=unit
        )
        sander, kp, mode, weights = self.sander, self._kp, self._mode, self._weights
        if weights is None:
            return _solve_weighted(x, v_l, c1, c2, psi, sander, kp, self._speed_model, mode, given)
        v = np.asarray(self._reference_speed(v_l))
        if given == "depth":
            g = x * v_l / (kp * v)
            f, w, comp, case, count = _law_many(g, c1, c2, psi, sander, mode, weights, False)
            return LawResult(f, x, comp, w, case, solutions=count)
        ratio, w, comp, case, count = _law_many(x, c1, c2, psi, sander, mode, weights, True)
        removal = kp * v * ratio
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = np.where(removal > 0.0, removal / v_l, 0.0)
        return LawResult(x, depth, comp, w, case, solutions=count)


def force_for_depth(
    depth: Any,
    speed: Any,
    k1: Any,
    k2: Any,
    heading: Any = math.pi / 2,
    *,
    sander: Sander,
    preston: Preston | float,
    speed_model: SpeedModel = _DEFAULT_SPEED,
    width: WidthModel = "exact",
    beyond_model: BeyondModel = "raise",
) -> LawResult:
    """Contact force that removes average depth ``depth`` in one pass at ``speed``.

    Parameters
    ----------
    depth : float or array_like
        Target average depth h-bar, m, >= 0.
    speed : float or array_like
        Travel speed of the sander over the part v_l, m/s, >= 0.
    k1, k2 : float or array_like
        Principal curvatures at the tool, 1/m, ``k1 >= k2``, positive where convex.
    heading : float or array_like
        Angle between the direction of travel and the principal direction of ``k2``, rad:
        0 travels along the flatter direction, pi/2 (the default) along the more curved one.
    sander : Sander
    preston : Preston or float
        Preston coefficient, m s^2/kg.
    speed_model : SpeedModel
        Mean abrasive speed; the thesis's ``E * omega_m`` by default.
    width : {"exact", "thesis"}
        ``"exact"`` measures the width of the true contact region; ``"thesis"`` uses the
        thesis's ``min(2R, sqrt(d) w_s)`` in the partially constrained case, which is exact
        only at headings 0 and pi/2.
    beyond_model : {"raise", "flag"}
        What to do where the contact compresses the pad beyond ``sander.max_compression``,
        the bound of the linear-elastic pad model: ``"raise"`` (the default) refuses it with
        :class:`~teleosand.errors.ModelValidityError`, naming the first such element of an
        array; ``"flag"`` returns it with ``within_model`` False there.

    Returns
    -------
    LawResult
        Inputs broadcast together; arrays in, arrays out. ``solutions`` counts the forces
        that remove the depth; the force returned is the smallest of them.

    Notes
    -----
    Flat parts use eq. 3.46; fully constrained contact eqs. 3.46 and 3.48; unconstrained
    contact eqs. 3.47 and 3.30. The partially constrained case (and every non-convex surface)
    has no closed form: the centre offset is found by Brent's bracketed root of
    ``f(d) / w(d) = h v_l / (k_p v)`` between the unconstrained and fully constrained limits,
    to about 1e-13 relative. Zero speed or zero depth gives zero force, and the case is the
    one the contact tends to as the force goes to zero.

    On saddle and concave parts (``k2 < 0``) the contact can split into two lobes and the
    depth is then not monotonic in the force: one depth can be removed by two or three
    forces. The law returns the **smallest** of them. It scans the offset upward from the
    onset of contact over the range where the contact can split (samples on every smooth
    piece between the width's kinks, local extrema refined), so that the first crossing of
    the target is bracketed before Brent's method runs; a later root is never returned.
    Convex parts and cylinders, where the depth rises with the force, take the direct path.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> r = force_for_depth(10e-6, 0.1, 2.0, 1.33, sander=pad, preston=1.362e-9)
    >>> round(r.force, 3), r.case.name
    (21.532, 'UNCONSTRAINED')
    """
    law = BoundLaw(sander, preston, speed_model=speed_model, width=width, beyond_model=beyond_model)
    return law.force_for_depth(depth, speed, k1, k2, heading)


def depth_for_force(
    force: Any,
    speed: Any,
    k1: Any,
    k2: Any,
    heading: Any = math.pi / 2,
    *,
    sander: Sander,
    preston: Preston | float,
    speed_model: SpeedModel = _DEFAULT_SPEED,
    width: WidthModel = "exact",
    beyond_model: BeyondModel = "raise",
) -> LawResult:
    """Average depth one pass at ``speed`` removes with contact force ``force``.

    The parameters are those of :func:`force_for_depth`, with ``force`` (N, >= 0) in place of
    ``depth``; a force that compresses the pad beyond ``sander.max_compression`` is refused
    (or flagged) as there. A stationary sander (``speed = 0``) with a positive force removes without
    bound: the depth is ``inf``.

    Examples
    --------
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> r = depth_for_force(18.5, 0.1, 2.0, 1.33, sander=pad, preston=1.362e-9)
    >>> round(r.depth * 1e6, 2), r.case.name  # um
    (8.92, 'UNCONSTRAINED')
    """
    law = BoundLaw(sander, preston, speed_model=speed_model, width=width, beyond_model=beyond_model)
    return law.depth_for_force(force, speed, k1, k2, heading)


def _law_many(
    value: NDArray[np.float64],
    k1: NDArray[np.float64],
    k2: NDArray[np.float64],
    heading: NDArray[np.float64],
    sander: Sander,
    mode: int,
    weights: NDArray[np.float64],
    from_force: bool,
) -> tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.int8],
    NDArray[np.int32],
]:
    """The compiled law over broadcast arrays, results in their shape; large batches on all
    of numba's threads (``numba.set_num_threads``), with the same results bit for bit."""
    many = _kernels.law_many_parallel if value.size >= _PARALLEL_FROM else _kernels.law_many
    out = many(
        value.ravel(),
        k1.ravel(),
        k2.ravel(),
        heading.ravel(),
        sander.pad_radius,
        sander.stiffness,
        mode,
        weights,
        from_force,
    )
    first, w, comp, case, count = (a.reshape(value.shape) for a in out)
    return first, w, comp, case, count


def _depth(removal_per_time: float, v_l: float) -> float:
    """Depth from removal rate per width (m^2/s) and travel speed; inf for a stationary pad."""
    if removal_per_time <= 0.0:
        return 0.0
    if v_l == 0.0:
        return math.inf
    return removal_per_time / v_l


def _scalar_inputs(
    value: Any, speed: Any, k1: Any, k2: Any, heading: Any, name: str, unit: str
) -> tuple[float, float, float, float, float]:
    c1, c2 = curvature_pair(k1, k2)
    return (
        float(non_negative(name, value, unit)),
        float(non_negative("speed", speed, "m/s")),
        float(c1),
        float(c2),
        float(finite("heading", heading, "rad")),
    )


def _broadcast_inputs(
    value: Any, speed: Any, k1: Any, k2: Any, heading: Any, *, name: str, unit: str
) -> tuple[NDArray[np.float64], ...]:
    """The inputs as float arrays of one shape, checked, the curvatures snapped to zero below
    the floor. Valid arrays are checked in one compiled pass; anything else by the checks
    that name what is wrong."""
    arrays: tuple[NDArray[np.float64], ...] = ()
    # not numbers, or shapes that do not broadcast: the checks below say so
    with contextlib.suppress(TypeError, ValueError):
        arrays = np.broadcast_arrays(
            *(np.asarray(a, dtype=np.float64) for a in (value, speed, k1, k2, heading))
        )
    if arrays and arrays[0].ndim:
        x, v_l, c1, c2, psi = (np.ascontiguousarray(a) for a in arrays)
        ok, s1, s2 = _kernels.checked_curvatures(
            x.ravel(), v_l.ravel(), c1.ravel(), c2.ravel(), psi.ravel(), CURVATURE_FLOOR
        )
        if ok:
            return x, v_l, s1.reshape(x.shape), s2.reshape(x.shape), psi
    return _checked_inputs(value, speed, k1, k2, heading, name=name, unit=unit)


def _checked_inputs(
    value: Any, speed: Any, k1: Any, k2: Any, heading: Any, *, name: str, unit: str
) -> tuple[NDArray[np.float64], ...]:
    arrays = (
        np.asarray(non_negative(name, value, unit)),
        np.asarray(non_negative("speed", speed, "m/s")),
        *(np.asarray(c) for c in curvature_pair(k1, k2)),
        np.asarray(finite("heading", heading, "rad")),
    )
    # np.asarray, not np.ascontiguousarray, which would make a 0-d array 1-d
    return tuple(np.asarray(a, dtype=np.float64, order="C") for a in np.broadcast_arrays(*arrays))


def _solve_weighted(
    value: NDArray[np.float64],
    v_l: NDArray[np.float64],
    k1: NDArray[np.float64],
    k2: NDArray[np.float64],
    heading: NDArray[np.float64],
    sander: Sander,
    kp: float,
    model: SpeedModel,
    mode: int,
    given: str,
) -> LawResult:
    """The law for a speed model that varies over the pad: one root per point, in Python."""
    R, s = sander.pad_radius, sander.stiffness
    force = np.empty(value.shape)
    depth = np.empty(value.shape)
    comp = np.empty(value.shape)
    w = np.empty(value.shape)
    case = np.empty(value.shape, dtype=np.int8)
    count = np.ones(value.shape, dtype=np.int32)
    for i in np.ndindex(value.shape):
        c1, c2, psi, v = float(k1[i]), float(k2[i]), float(heading[i]), float(v_l[i])

        def removal_rate(
            d: float, c1: float = c1, c2: float = c2, psi: float = psi, v: float = v
        ) -> float:
            """k_p * (integral of p * speed) / w: removal rate per unit width, m^2/s."""
            width_d = _kernels.width(d, c1, c2, R, psi, mode)
            if width_d <= 0.0:
                return 0.0
            f_d, _ = _kernels.force_and_area(d, c1, c2, R, s)
            return kp * f_d * model.contact_weighted_speed(sander, v, c1, c2, d) / width_d

        if given == "force":
            d = _kernels.offset_for_force(float(value[i]), c1, c2, R, s)
            force[i] = value[i]
            rate = removal_rate(d)
            depth[i] = _depth(rate, v)
            if c2 < 0.0 and rate > 0.0:
                count[i] = _first_root(removal_rate, rate, c1, c2, psi, R)[1]
        else:
            target = float(value[i]) * v
            d = _kernels.min_offset(c2, R)
            if target > 0.0:
                d, count[i] = _first_root(removal_rate, target, c1, c2, psi, R)
            force[i] = _kernels.force_and_area(d, c1, c2, R, s)[0] if target > 0.0 else 0.0
            depth[i] = value[i]
        comp[i] = _kernels.max_compression(d, c2, R)
        w[i] = _kernels.width(d, c1, c2, R, psi, mode)
        case[i] = _kernels.classify(d, c1, c2, R)
    if value.ndim == 0:
        return LawResult(
            float(force),
            float(depth),
            float(comp),
            float(w),
            ContactCase(int(case)),
            solutions=int(count),
        )
    return LawResult(force, depth, comp, w, case, solutions=count)


def _first_root(
    rate: Callable[[float], float], target: float, k1: float, k2: float, heading: float, R: float
) -> tuple[float, int]:
    """(smallest offset where ``rate(d) == target``, number of such offsets), for a rate that
    rises with the offset except where the contact can split: the scan of
    :func:`_kernels.first_offset_for_ratio`, here for a rate computed in Python."""
    lo = _kernels.min_offset(k2, R)
    if k2 >= 0.0:
        hi = max(_kernels.full_offset(k1, R), abs(lo), 1e-6)
        while rate(hi) < target:
            hi *= 2.0
        return brentq(lambda x: rate(x) - target, lo, hi, xtol=1e-15, rtol=1e-13), 1
    xs = [float(x) for x in _kernels.split_samples(k1, k2, R, heading)]
    rs = [-target] + [rate(x) - target for x in xs[1:]]
    xe, re = list(xs), list(rs)
    for i in range(1, len(xs) - 1):
        rise_in, rise_out = rs[i] - rs[i - 1], rs[i + 1] - rs[i]
        if rise_in * rise_out < 0.0:
            sign = 1.0 if rise_in > 0.0 else -1.0
            opt = minimize_scalar(
                lambda x, sign=sign: -sign * rate(x),
                bounds=(xs[i - 1], xs[i + 1]),
                method="bounded",
                options={"xatol": 1e-15},
            )
            r_opt = rate(float(opt.x)) - target
            if sign * r_opt > sign * rs[i]:
                xe[i], re[i] = float(opt.x), r_opt
    for i in range(1, len(xe)):
        xe[i] = max(xe[i], xe[i - 1])
    first: float | None = None
    n = 0
    for i in range(1, len(xe)):
        if (re[i - 1] < 0.0) != (re[i] < 0.0):
            n += 1
            if first is None:
                first = (
                    xe[i]
                    if re[i] == 0.0
                    else brentq(
                        lambda x: rate(x) - target, xe[i - 1], xe[i], xtol=1e-15, rtol=1e-13
                    )
                )
    if re[-1] < 0.0:  # above the split range the rate rises: one more root
        n += 1
        if first is None:
            a = xs[-1]
            hi = max(_kernels.full_offset(k1, R), abs(lo), 1e-6)
            while rate(hi) < target:
                hi *= 2.0
            first = brentq(lambda x: rate(x) - target, a, hi, xtol=1e-15, rtol=1e-13)
    assert first is not None
    return first, n
