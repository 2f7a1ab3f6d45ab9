"""The force-for-depth law for any :class:`~.tool.Tool`: pad shape x kind x surface.

Preston's law integrated over one pass of the tool gives the average depth over the removal
width ``w`` (eq. 3.15 generalised)::

    h = k_p * c * S_n(d) / (w(d) * v_l),   S_n(d) = integral over the pad of p r^n dA

with ``p = s * max(0, d - q)`` the pad pressure at offset ``d`` (eq. 3.19), ``q`` the part's
quadric in the pad frame and ``c r^n`` the abrasive speed at distance r from the pad's centre:
``n = 0`` and ``c`` the (constant) abrasive speed for an orbital palm sander or a belt;
``n = 1`` and ``c = omega`` for a rotary tool. Where the speed is constant ``S_0`` is the
force F, and the law is ``h = k_p v F / (v_l w)``; in general ``c S_n / F`` is the
pressure-weighted mean abrasive speed v-bar of the contact and ``h = k_p v-bar F / (v_l w)``.

Closed forms: a flat part (``d M_n / w`` with ``M_n`` the pad's moment of ``r^n``, so
``F = h v_l w / (k_p v-bar)``, ``v-bar = c M_n / A_pad``), the whole pad in contact (``S_n``
linear in ``d``) and, for a constant speed, the pressure ellipse inside the pad (eq. 3.47 in
the pad frame). Elsewhere the offset is a bracketed root (Brent); on saddles and concave parts,
where the contact can split and the depth need not rise with the force, a scan of the offset
brackets the **first** crossing, as the round law does.

A round orbital tool is the round law itself (:class:`~.law.BoundLaw`), bit for bit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..checks import FloatOrArray
from ..errors import InvalidParameterError, ParameterOutOfRangeError
from . import _tool_kernels as _tk
from .contact import ContactCase
from .law import (
    BoundLaw,
    LawResult,
    WidthModel,
    _broadcast_inputs,
    _depth,
    _preston,
    _scalar_inputs,
)
from .sander import Preston
from .speed import mean_circle_speed
from .tool import BeltMotion, OrbitalMotion, RotaryMotion, RoundPad, Tool
from .validity import BeyondModel, check_beyond_model, within_model

__all__ = ["ToolLaw", "tool_depth_for_force", "tool_force_for_depth"]

_CASES = tuple(sorted(ContactCase, key=int))


class ToolLaw:
    """The law bound once to a tool and a Preston coefficient.

    Parameters
    ----------
    tool : Tool
    preston : Preston or float
        Preston coefficient, m s^2/kg.
    width : {"exact", "thesis"}
        ``"thesis"`` only for a round orbital tool (the thesis's width of a disk).
    beyond_model : {"raise", "flag"}
        As in :func:`~teleosand.removal.force_for_depth`.

    Examples
    --------
    >>> from teleosand.removal import OrbitalMotion, RectangularPad, Tool
    >>> palm = Tool(RectangularPad(0.114, 0.102), OrbitalMotion(0.0012, 1200.0), 672e3, 0.009)
    >>> law = ToolLaw(palm, 1.362e-9)
    >>> r = law.force_for_depth(1e-6, 0.1, 0.0, 0.0)  # flat part, length along the travel
    >>> round(r.force, 2), r.case.name, round(r.width, 3)  # h v_l w / (k_p E omega_m)
    (5.2, 'FLAT', 0.102)
    """

    __slots__ = ("_a", "_alpha", "_b", "_beyond", "_kp", "_n", "_round", "_s", "_shape", "tool")

    def __init__(
        self,
        tool: Tool,
        preston: Preston | float,
        *,
        width: WidthModel = "exact",
        beyond_model: BeyondModel = "raise",
    ) -> None:
        if not isinstance(tool, Tool):
            raise InvalidParameterError("tool", tool, "a Tool")
        self.tool = tool
        self._kp = _preston(preston)
        self._beyond = check_beyond_model(beyond_model)
        self._round: BoundLaw | None = None
        if tool.is_round_orbital:
            assert isinstance(tool.kind, OrbitalMotion)
            self._round = BoundLaw(
                tool.as_sander(),
                self._kp,
                speed_model=tool.kind.speed_model,
                width=width,
                beyond_model=beyond_model,
            )
        elif width != "exact":
            raise InvalidParameterError(
                "width", width, "'exact' (the thesis's width is that of a round pad)"
            )
        shape = tool.shape
        if isinstance(shape, RoundPad):
            self._shape, self._a, self._b, self._alpha = _tk.ROUND, shape.radius, shape.radius, 0.0
        else:
            self._shape, self._a, self._b = _tk.RECT, 0.5 * shape.length, 0.5 * shape.width
            self._alpha = shape.angle
        self._n = 1 if isinstance(tool.kind, RotaryMotion) else 0
        self._s = tool.stiffness

    def __repr__(self) -> str:
        return f"ToolLaw({self.tool!r}, {self._kp!r}, beyond_model={self._beyond!r})"

    def speed_factor(self, travel_speed: Any) -> FloatOrArray:
        """``c``: the abrasive speed (m/s), or for a rotary tool the spindle speed (rad/s),
        that multiplies ``r^n`` at travel speed ``travel_speed`` (m/s)."""
        kind = self.tool.kind
        if isinstance(kind, RotaryMotion):
            return _like(kind.spindle_speed, travel_speed)
        if isinstance(kind, BeltMotion):
            v_b, v_l = kind.belt_speed, np.asarray(travel_speed, dtype=np.float64)
            cos_a = math.cos(self._alpha)
            sq = np.sqrt(np.maximum(v_b * v_b + v_l * v_l + 2.0 * v_b * v_l * cos_a, 0.0))
            return float(sq) if sq.ndim == 0 else sq
        orbit = kind.eccentricity * kind.orbital_speed
        if kind.travel:
            return mean_circle_speed(orbit, travel_speed)
        return _like(orbit, travel_speed)

    def force_for_depth(
        self, depth: Any, speed: Any, k1: Any, k2: Any, heading: Any = math.pi / 2
    ) -> LawResult:
        """Contact force that removes average depth ``depth`` (m) in one pass at ``speed`` (m/s).

        The arguments are those of :func:`~teleosand.removal.force_for_depth`: curvatures
        1/m (``k1 >= k2``), heading rad from the k2 direction to the travel.
        """
        if self._round is not None:
            return self._round.force_for_depth(depth, speed, k1, k2, heading)
        return self._solve(depth, speed, k1, k2, heading, "depth")

    def depth_for_force(
        self, force: Any, speed: Any, k1: Any, k2: Any, heading: Any = math.pi / 2
    ) -> LawResult:
        """Average depth one pass at ``speed`` (m/s) removes with contact force ``force`` (N)."""
        if self._round is not None:
            return self._round.depth_for_force(force, speed, k1, k2, heading)
        return self._solve(force, speed, k1, k2, heading, "force")

    def _solve(
        self, value: Any, speed: Any, k1: Any, k2: Any, heading: Any, given: str
    ) -> LawResult:
        unit = "m" if given == "depth" else "N"
        from_force = given == "force"
        kp, shape, a, b, s, n, alpha = (
            self._kp, self._shape, self._a, self._b, self._s, self._n, self._alpha
        )  # fmt: skip
        if _scalar(value, speed, k1, k2, heading):
            x, v_l, c1, c2, psi = _scalar_inputs(value, speed, k1, k2, heading, given, unit)
            c = float(self.speed_factor(v_l))
            arg = x if from_force else self._target(x * v_l, c, x)
            f, comp, g, w, case, count = _tk.law(arg, from_force, shape, a, b, c1, c2, s, n, psi,
                                                 alpha)  # fmt: skip
            depth = _depth(kp * c * g, v_l) if from_force else x
            result = LawResult(f, depth, comp, w, _CASES[case], solutions=count)
        else:
            xa, v_la, c1a, c2a, psia = _broadcast_inputs(
                value, speed, k1, k2, heading, name=given, unit=unit
            )
            ca = np.broadcast_to(np.asarray(self.speed_factor(v_la), dtype=np.float64), xa.shape)
            if from_force:
                arg_a = xa
            else:
                if np.any((ca <= 0.0) & (xa * v_la > 0.0)):
                    self._target(1.0, 0.0, float(xa[np.argmax((ca <= 0.0) & (xa * v_la > 0.0))]))
                with np.errstate(divide="ignore", invalid="ignore"):
                    arg_a = np.where(xa * v_la > 0.0, xa * v_la / (kp * ca), 0.0)
            out = _tk.law_many(
                np.ascontiguousarray(arg_a).ravel(), from_force, shape, a, b,
                c1a.ravel(), c2a.ravel(), s, n, psia.ravel(), alpha,
            )  # fmt: skip
            f_a, comp_a, g_a, w_a, case_a, count_a = (o.reshape(xa.shape) for o in out)
            if from_force:
                removal = kp * ca * g_a
                with np.errstate(divide="ignore", invalid="ignore"):
                    depth_a = np.where(
                        removal > 0.0, np.where(v_la > 0.0, removal / v_la, math.inf), 0.0
                    )
            else:
                depth_a = xa
            result = LawResult(f_a, depth_a, comp_a, w_a, case_a, solutions=count_a)
        return self._bounded(result, given)

    def _target(self, removal: float, c: float, depth: float) -> float:
        """The speed-weighted force per width that removes ``removal`` (m^2/s)."""
        if removal <= 0.0:
            return 0.0
        if c <= 0.0:
            raise ParameterOutOfRangeError(
                "depth", depth, "0 where the abrasive does not move over the part "
                "(a belt running backwards at the travel speed)",
            )  # fmt: skip
        return removal / (self._kp * c)

    def _bounded(self, result: LawResult, given: str) -> LawResult:
        comp = result.compression
        if isinstance(comp, float) and comp <= self.tool.max_compression:
            return result
        value = result.depth if given == "depth" else result.force
        ok = within_model(
            comp,
            value,
            sander=self.tool,
            name=given,
            beyond_model=self._beyond,
            unit="m" if given == "depth" else "N",
        )
        return result._replace(within_model=ok)


def tool_force_for_depth(
    depth: Any,
    speed: Any,
    k1: Any,
    k2: Any,
    heading: Any = math.pi / 2,
    *,
    tool: Tool,
    preston: Preston | float,
    width: WidthModel = "exact",
    beyond_model: BeyondModel = "raise",
) -> LawResult:
    """Contact force that removes average depth ``depth`` in one pass of ``tool`` at ``speed``.

    Parameters
    ----------
    depth : float or array_like
        Target average depth over the removal width, m, >= 0.
    speed : float or array_like
        Travel speed v_l, m/s, >= 0.
    k1, k2 : float or array_like
        Principal curvatures at the tool, 1/m, ``k1 >= k2``, positive where convex.
    heading : float or array_like
        Angle from the k2 principal direction to the travel, rad (default pi/2).
    tool : Tool
    preston : Preston or float
        Preston coefficient, m s^2/kg.
    width : {"exact", "thesis"}
        ``"thesis"`` only for a round orbital tool.
    beyond_model : {"raise", "flag"}
        What to do beyond ``tool.max_compression``.

    Returns
    -------
    LawResult
        As :func:`~teleosand.removal.force_for_depth`: the smallest force that removes the
        depth, ``solutions`` counting them; ``width`` the exact removal width of the pad's
        contact region perpendicular to travel.

    Notes
    -----
    See the module's docstring for the law. A round orbital tool calls the round law with the
    tool's :class:`~teleosand.removal.Sander` and the speed model of its motion, and gives
    its results exactly.

    Examples
    --------
    >>> from teleosand.removal import BeltMotion, RectangularPad, Tool
    >>> belt = Tool(RectangularPad(0.15, 0.075), BeltMotion(5.0), 672e3, 0.009)
    >>> r = tool_force_for_depth(2e-6, 0.05, 2.0, 0.0, 0.0, tool=belt, preston=1.362e-9)
    >>> r.case.name, round(r.force, 3), round(r.width * 1e3, 2)  # a cylinder, along its axis
    ('PARTIALLY_CONSTRAINED', 0.041, 2.79)
    """
    law = ToolLaw(tool, preston, width=width, beyond_model=beyond_model)
    return law.force_for_depth(depth, speed, k1, k2, heading)


def tool_depth_for_force(
    force: Any,
    speed: Any,
    k1: Any,
    k2: Any,
    heading: Any = math.pi / 2,
    *,
    tool: Tool,
    preston: Preston | float,
    width: WidthModel = "exact",
    beyond_model: BeyondModel = "raise",
) -> LawResult:
    """Average depth one pass of ``tool`` at ``speed`` removes with contact force ``force``.

    The parameters are those of :func:`tool_force_for_depth`, with ``force`` (N, >= 0) in
    place of ``depth``; a stationary tool under load removes without bound (``inf``).

    Examples
    --------
    >>> from teleosand.removal import RotaryMotion, RoundPad, Tool
    >>> disk = Tool(RoundPad(0.0635), RotaryMotion(250.0), 672e3, 0.009)
    >>> r = tool_depth_for_force(20.0, 0.1, 0.0, 0.0, tool=disk, preston=1.362e-9)
    >>> round(r.depth * 1e6, 2)  # um: k_p (2/3 omega R) F / (v_l 2 R) on a flat part
    22.7
    """
    law = ToolLaw(tool, preston, width=width, beyond_model=beyond_model)
    return law.depth_for_force(force, speed, k1, k2, heading)


def _like(value: float, like: Any) -> FloatOrArray:
    if isinstance(like, float | int):
        return value
    return np.full(np.shape(like), value)


def _scalar(*values: Any) -> bool:
    return all(isinstance(v, float | int) and not isinstance(v, bool) for v in values)
