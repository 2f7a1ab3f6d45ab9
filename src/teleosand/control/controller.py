"""The real-time teleoperation controller: one tick from inputs to a force command.

Each :meth:`TeleopController.step` runs, in order:

1. **Watchdog.** A tick time that is not finite or runs backwards, any input older than
   ``max_input_age`` (stale) or stamped more than ``max_future`` ahead, each judged on its
   own stamp (:attr:`ControlInputs.stamps`), or an input holding a NaN, an infinity, a
   number too large for a float or a value out of range (invalid) give the safe state at
   once: zero force, with the reason.
2. **Hover.** A released trigger gives zero force: the force unit lifts the pad. A measured
   orbital speed below ``min_orbital_speed`` is a stalling sander: zero force too
   (``SANDER_STALLED``), where the law would ask for ever more force; above it, the law
   compensates a slower sander down to ``law_orbital_floor`` of its nominal speed only.
3. **Strategy.** Constant-force mode asks for the trigger's share of ``targets.max_force``.
   Depth mode feeds the stationary detector (thesis sec. 5.2; by default the operator's
   commands, which lead the robot, checked against the measured velocity, see
   :class:`~teleosand.control.MotionCueDetector`): while it says "stationary" (its value
   above ``stationary_threshold``) it asks for that same constant force, otherwise
   for the removal law's force for the trigger's share of ``targets.max_depth`` at the
   measured speed, curvatures and heading (eqs. 3.46-3.49).
   Where the pad hangs over the part's end (``inputs.edge_distance`` below the pad
   radius) the law is that of the contact cut by the end
   (:func:`~teleosand.removal.force_for_depth_at_edge`), and beyond ``max_overhang`` of the
   pad's diameter every mode gives the safe state (``OFF_PART``).
4. **Limits.** Contact commands are clamped to ``[min_force, max_force]``, then below the
   largest force the pad model is valid for at the measured curvature
   (:func:`~teleosand.removal.max_force_within_model`, reported as ``model_limited``), and
   their change to ``slew_rate`` times the time since the last tick, counted up to
   ``max_slew_gap``. The model's bound is hard: where the curvature lowers it faster than
   the slew rate, the command falls to it at once (the safe direction).

To-surface mode (``Mode.SURFACE``, with ``ControllerConfig.surface``) is depth control whose
depth is what remains under the pad: the excess map less the removal the controller has
tracked from its own commands (:class:`~teleosand.control.RemovalTracker`, the simulator's
kernel on the map's grid, every tick and in every mode), at most the trigger's share of
``targets.max_depth`` (:meth:`~teleosand.control.SurfaceTarget.target_depth`). The pad lifts
(``SURFACE_REACHED``) where nothing remains, and before a tick whose removal could take a cell
under the pad below the tolerance: the bound is the pad's deepest pressure over this tick's
interval and the next (at least ``max_slew_gap``). A hole in the map, the pad off it, a stale
map or no position give ``SURFACE_UNKNOWN``: the pad lifts too. :meth:`TeleopController.
rescanned` takes a new map mid-session.

With a wear model (``ControllerConfig.wear``) the controller keeps the sheet's state: each
tick with valid inputs adds what the last command, held since the last tick, removed at the
measured speed (Preston's volume, the exact step of :func:`~teleosand.removal.paper_history`),
and depth mode asks the law for the depth divided by the sheet's efficiency. Where that asks
more than the limits allow, the limits win and the command's ``detail`` says so.
:meth:`TeleopController.paper_changed` starts a new sheet.

Safe-state policy: the command drops to zero in the tick that detects the fault, not slewed.
Zero force retracts the pad, which is always safe; slewing down would keep pressing on the
part for ``force / slew_rate`` (up to 0.12 s at the defaults) on inputs known to be bad, and
the force unit's own ~6 Hz response smooths the step anyway. Touch-down after a safe state
starts at ``min_force`` and rises at ``slew_rate``. The controller recovers on the first tick
whose inputs are valid again.

A clock that steps back (a bag replayed into a running node, a clock set back) is adopted:
the tick whose time is before the last one's is the safe state (``INVALID_INPUT``), and
the controller takes its time as the new clock, so that the next tick is judged on it and
recovers if its inputs are valid. Inputs stamped on the old clock then lie in the future
and stay invalid until fresh ones arrive.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from ..checks import CURVATURE_FLOOR
from ..errors import FieldError, InvalidParameterError, TeleosandError
from ..parts import ExcessMap
from ..removal import (
    BoundLaw,
    ContactCase,
    Edge,
    LawResult,
    OrbitalMotion,
    Preston,
    RectangularPad,
    Sander,
    Tool,
    ToolLaw,
    force_for_depth_at_edge,
    max_force_at_edge,
    max_force_within_model,
    overhang_share,
)
from ..removal import tilt as _tilt
from ..removal.wear import VolumeWear, WearModel, check_used, efficiency
from .config import ControllerConfig
from .detector import MixtureTracker, MotionCueTracker
from .signals import (
    AXIS_TOLERANCE,
    CommandReason,
    ControlInputs,
    ForceCommand,
    Mode,
    axis_reading,
)
from .surface import RemovalFit, RemovalTracker, SurfaceDemand, SurfaceTarget, fit_removal_factor

__all__ = ["TeleopController", "heading_between"]

_HALF_PI = 0.5 * math.pi
# What the tilted law's numerics may raise on inputs at their edges (a curvature or a speed
# that underflows): the level law serves instead, or the safe state where a load is checked.
_NUMERIC_ERRORS = (TeleosandError, ArithmeticError, ValueError, RuntimeError, IndexError)
_UNIT_TOLERANCE = 1e-3  # a direction vector this far from unit length is a broken source
_STICK_LIMIT = _TRIGGER_LIMIT = 1.0 + AXIS_TOLERANCE  # a driver's rounding reads as the end


def _finite(x: object) -> float | None:
    """``x`` as a float if it is a finite real number (a float or an int), else None."""
    if not isinstance(x, float | int):
        return None
    try:
        f = float(x)
    except OverflowError:  # an int no float can hold
        return None
    return f if math.isfinite(f) else None


def _shown(x: object) -> str:
    """``x`` for a fault's detail: its repr, or what it is if that is too large to print."""
    if isinstance(x, int):
        try:
            float(x)
        except OverflowError:
            return f"an int of {x.bit_length()} bits, too large for a float"
    return repr(x)


def heading_between(vx: float, vy: float, ex: float, ey: float) -> float:
    """Angle (rad, 0..pi/2) between travel ``(vx, vy)`` and the k2 direction ``(ex, ey)``.

    The removal is the same travelling either way along a line, so the angle is folded into
    [0, pi/2]; at rest the heading is pi/2 (the law gives zero force there anyway).

    Examples
    --------
    >>> round(heading_between(0.1, 0.0, 0.0, 1.0), 6)  # travel along x, k2 along y
    1.570796
    >>> heading_between(-0.1, 0.0, 1.0, 0.0)
    0.0
    """
    along = abs(vx * ex + vy * ey)
    across = abs(-vx * ey + vy * ex)
    if along == 0.0 and across == 0.0:
        return _HALF_PI
    return math.atan2(across, along)


def _stationary_tracker(c: ControllerConfig) -> MixtureTracker | MotionCueTracker:
    """The configured stationary detector, with its run-time state."""
    mixture = None
    if c.detector is not None:
        mixture = MixtureTracker(c.detector, c.stationary_tau, c.stationary_threshold)
    if c.stationary_method == "thesis" and mixture is not None:
        return mixture
    return MotionCueTracker(c.cues, mixture)


class TeleopController:
    """The per-tick controller of the robot PC.

    Parameters
    ----------
    config : ControllerConfig

    Examples
    --------
    >>> from teleosand.removal import Preston, Sander
    >>> from teleosand.control import ControllerConfig, ControlInputs, Mode
    >>> cfg = ControllerConfig(Sander(0.0285, 0.0047, 350.0, 672e3, 0.009), Preston(1.362e-9),
    ...                        slew_rate=1e6)
    >>> ctl = TeleopController(cfg)
    >>> u = ControlInputs((0.1, 0.0), 2.0, 1.33, (0.0, 1.0), 1.0, Mode.DEPTH, stamp=0.0)
    >>> ctl.step(0.0, u).force  # the first tick has no time step: touch-down at min_force
    0.0
    >>> cmd = ctl.step(0.001, u)
    >>> round(cmd.force, 3), cmd.reason.name, cmd.case.name
    (21.532, 'DEPTH_CONTROL', 'UNCONSTRAINED')
    """

    def __init__(self, config: ControllerConfig) -> None:
        self.config = config
        self._filter = _stationary_tracker(config)
        self._force = 0.0  # last command, N
        self._t: float | None = None
        c = config
        tool = c.tool
        assert isinstance(tool, Tool)  # a Sander is normalised to its Tool
        self._omega0 = c.drive_speed  # None for a belt
        self._targets = c.targets
        self._detector = c.detector
        # the round pad's own helpers (edges, model bound) where the tool is that sander
        self._sander: Sander | None = tool.as_sander() if tool.is_round_orbital else None
        self._reach = c.pad_reach
        # validated once here; each tick checks only the inputs that change
        self._law: BoundLaw | ToolLaw
        if self._sander is not None:
            assert isinstance(tool.kind, OrbitalMotion)
            self._speed_model = tool.kind.speed_model
            self._law = BoundLaw(
                self._sander,
                c.preston,
                speed_model=self._speed_model,
                width=c.width,
                beyond_model="flag",
            )
        else:
            self._law = ToolLaw(tool, c.preston, width=c.width, beyond_model="flag")
        self._turned: tuple[float, ToolLaw] | None = None  # the law at the last pad angle
        self._proxy = _tilt_sander(tool)
        # this tick's tilted solution: (force, contact), reused when the command is its force
        self._solved: tuple[float, _tilt.TiltedContact] | None = None
        self._bound_at: tuple[float, float] | None = None  # curvatures of the cached bound
        self._bound = math.inf
        self._ahead: dict[str, float] = {}  # per source, the stamp last refused as ahead
        self._paper = c.paper_used  # the sheet's state: m^3 removed, or s of sanding
        self._eta = 1.0 if c.wear is None else efficiency(c.wear, self._paper)
        self._target = c.surface
        self._tracker: RemovalTracker | None = None
        if c.surface is not None:
            assert self._sander is not None  # the configuration refused other tools
            m = c.surface.excess
            # ticks further apart than a cell (a 60 Hz station at full speed: 3 mm) are split
            # into cell-long steps, as the station's removal samples them
            spacing = float(m.x[1] - m.x[0])
            self._tracker = RemovalTracker(
                m.x, m.y, self._sander, c.preston, self._speed_model, max_step=spacing
            )
        self._demand: SurfaceDemand | None = None  # this tick's, for the guard
        # The force the unit presses by its model (force_response): at the last tick, and
        # at this one, from the last command held between them.
        self._pressed = 0.0
        self._pressing = 0.0

    @property
    def force(self) -> float:
        """The last force commanded, N."""
        return self._force

    def refused_ahead(self, name: str, stamp: float) -> bool:
        """Whether source ``name``'s input of ``stamp`` (s) was refused as stamped ahead.

        Such an input stays refused when the clock catches up with its stamp: it is the
        message of a host whose clock runs ahead, or of the clock before a step back, and
        it would otherwise come back to life for ``max_input_age`` long after its source
        went silent. Its source's next input (another stamp) is judged afresh.
        """
        return self._ahead.get(name) == stamp

    @property
    def paper_used(self) -> float:
        """The sheet's state as the controller tracks it: the volume it has removed, m^3
        (:class:`~teleosand.removal.VolumeWear`), or its sanding time, s
        (:class:`~teleosand.removal.TimeWear`); 0 without a wear model."""
        return self._paper

    @property
    def efficiency(self) -> float:
        """The sheet's removal efficiency as the controller estimates it, 0 to 1 (1 without
        a wear model)."""
        return self._eta

    def paper_changed(self, used: float = 0.0) -> None:
        """A new sheet on the pad (``used`` 0), or a used one of state ``used`` (m^3 or s,
        as the wear model's unit).

        Raises
        ------
        InvalidParameterError
            If ``used`` is negative or not finite.
        """
        wear = self.config.wear
        if wear is None:
            return
        self._paper = check_used(wear, used)
        self._eta = efficiency(wear, self._paper)

    def _wear_tick(self, wear: WearModel, dt: float, speed: float, law: BoundLaw | ToolLaw,
                   w: object) -> None:  # fmt: skip
        """Add what the last command removed over ``dt`` (s) at the measured ``speed``."""
        force = self._force
        if dt <= 0.0 or force <= 0.0:
            return
        if self._sander is not None:
            v = float(self._speed_model.mean_speed(self._sander, speed))
        else:
            assert isinstance(law, ToolLaw)
            v = float(law.speed_factor(speed))
        if isinstance(w, float | int) and self._omega0 is not None:
            v *= float(w) / self._omega0  # the abrasive speed scales with the drive's
        a = wear.floor
        if isinstance(wear, VolumeWear):  # paper_history's exact step, inline: per-tick cost
            scale = wear.volume_scale
            fresh = self.config.preston.coefficient * force * v * dt
            s = a * fresh / scale
            g = -math.expm1(-s) / a if a > 0.0 else fresh / scale
            decay = math.exp(-self._paper / scale)
            self._paper += a * fresh + scale * math.log1p((1.0 - a) * decay * g)
            self._eta = a + (1.0 - a) * math.exp(-self._paper / scale)
        else:
            self._paper += dt
            self._eta = a + (1.0 - a) * math.exp(-self._paper / wear.time_constant)

    @property
    def surface(self) -> SurfaceTarget | None:
        """The to-surface target in use (the last re-scan's), or None."""
        return self._target

    @property
    def tracker(self) -> RemovalTracker | None:
        """The removal tracked since the target's map was measured, or None without one."""
        return self._tracker

    def remaining(self) -> NDArray[np.float64]:
        """The excess that remains as the controller knows it, m, on the map's grid: the map
        less the removal tracked since it was measured (NaN where the map is unknown).

        Raises
        ------
        InvalidParameterError
            Without a surface target (``ControllerConfig.surface``).
        """
        if self._target is None or self._tracker is None:
            raise InvalidParameterError("surface", None, "a SurfaceTarget in the configuration")
        return self._target.remaining(self._tracker)

    def rescanned(
        self,
        excess: ExcessMap,
        *,
        scanned_at: float | None = None,
        refit_preston: bool = False,
        factor_range: tuple[float, float] = (0.25, 4.0),
    ) -> RemovalFit | None:
        """A new measurement of the excess (a re-scan, registered and differenced): what
        remains is now ``excess``, and the tracked removal counts from it.

        Parameters
        ----------
        excess : ExcessMap
            On the grid of the map in use.
        scanned_at : float, optional
            When it was measured, s, on the controller's clock (for ``max_age``).
        refit_preston : bool
            Also correct the Preston coefficient: the removal the two scans measured over the
            removal tracked between them (:func:`~teleosand.control.surface.
            fit_removal_factor`) is the factor it is off by, and the law and the tracker take
            the coefficient times it from now on.
        factor_range : (float, float)
            The factors believed (a larger one is a scan or a registration gone wrong).

        Returns
        -------
        RemovalFit or None
            The fit, with ``refit_preston``.

        Raises
        ------
        InvalidParameterError, FieldError
            Without a surface target, for a map on another grid, or a fitted factor outside
            ``factor_range``; the target, the coefficient and the tracked removal in use are
            then kept as they were.
        """
        if self._target is None or self._tracker is None:
            raise InvalidParameterError("surface", None, "a SurfaceTarget in the configuration")
        if not isinstance(excess, ExcessMap):
            raise FieldError("excess", repr(excess), "a teleosand.parts.ExcessMap")
        fit = None
        if refit_preston:
            fit = fit_removal_factor(self._target.excess, excess, self._tracker.removed)
            lo, hi = factor_range
            if not lo <= fit.factor <= hi:
                raise InvalidParameterError(
                    "preston factor", fit.factor,
                    f"between {lo:g} and {hi:g} (measured removal over tracked, "
                    f"{fit.cells} cells)",
                )  # fmt: skip
        target = self._target.rescanned(excess, self._tracker, scanned_at=scanned_at)
        self._target = target
        if fit is not None:
            self._set_preston(Preston(self.config.preston.coefficient * fit.factor))
        return fit

    def _set_preston(self, preston: Preston) -> None:
        """Take ``preston`` from now on: the configuration, the law and the tracker."""
        self.config = replace(self.config, preston=preston)
        if isinstance(self._law, BoundLaw):
            assert self._sander is not None
            self._law = BoundLaw(
                self._sander, preston, speed_model=self._speed_model,
                width=self.config.width, beyond_model="flag",
            )  # fmt: skip
        else:
            self._law = ToolLaw(self._law.tool, preston, width=self.config.width,
                                beyond_model="flag")  # fmt: skip
        self._turned = None
        if self._tracker is not None:
            self._tracker.preston = preston

    def reset(self) -> None:
        """Back to the state before the first tick: zero force, detector history cleared
        (the sheet's state is kept: :meth:`paper_changed` changes the sheet)."""
        self._force = 0.0
        self._t = None
        self._pressed = self._pressing = 0.0
        self._filter.reset()

    def _safe(self, t: float, reason: CommandReason, detail: str = "") -> ForceCommand:
        self._force = 0.0
        if reason is not CommandReason.HOVER:
            self._filter.reset()  # stale history must not decide "stationary" on recovery
        return ForceCommand(t, 0.0, reason, stationary=self._filter.value, detail=detail)

    def _model_bound(self, k1: float, k2: float) -> float:
        """Largest force within the pad model's bound at (k1, k2), N; kept while they hold."""
        if self._bound_at != (k1, k2):
            assert self._sander is not None
            self._bound = max_force_within_model(k1, k2, self._sander)
            self._bound_at = (k1, k2)
        return self._bound

    def _law_at(self, vx: float, vy: float, speed: float) -> BoundLaw | ToolLaw:
        """The law at this tick's pad angle to the travel (``pad_orientation``), or the one."""
        held = self.config.pad_orientation
        if held is None:
            return self._law
        travel = math.atan2(vy, vx) if speed > 0.0 else 0.0
        angle = math.remainder(held - travel, 2.0 * math.pi)
        if self._turned is None or self._turned[0] != angle:
            assert isinstance(self._law, ToolLaw)
            tool = self._law.tool
            assert isinstance(tool.shape, RectangularPad)
            turned = Tool(
                RectangularPad(tool.shape.length, tool.shape.width, angle),
                tool.kind,
                tool.pad_modulus,
                tool.pad_thickness,
                tool.max_compression_fraction,
            )
            self._turned = (angle, ToolLaw(turned, self.config.preston, beyond_model="flag"))
        return self._turned[1]

    def _bound_for(
        self, law: BoundLaw | ToolLaw, force: float, k1: float, k2: float, psi: float
    ) -> float:
        """The pad model's bound on the force, N: the round pad's closed form, or for other
        tools the largest force up to ``max(force, last command)`` whose compression stays
        within the tool's bound (inf where that whole range does)."""
        if self._sander is not None:
            return self._model_bound(k1, k2)
        assert isinstance(law, ToolLaw)
        top = max(force, self._force)
        limit = law.tool.max_compression

        def compression(f: float) -> float:
            return float(law.depth_for_force(f, 1.0, k1, k2, psi).compression)

        if top <= 0.0 or compression(top) <= limit:
            return math.inf
        lo, hi = 0.0, top  # the compression rises with the force
        while hi - lo > 1e-6 * top:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if compression(mid) <= limit else (lo, mid)
        return lo

    def _load(self, inputs: ControlInputs) -> tuple[str, tuple[float, float]]:
        """``("moments" | "tilt", pair)``: the load the configuration reads, validated, turned
        from the part frame into the principal frame (x along the k2 direction)."""
        c = self.config
        pair: tuple[float, float] | None
        if c.moments == "measured":
            given, pair = "moments", inputs.moments
        else:
            given, pair = "tilt", c.tilt if c.tilt is not None else inputs.tilt
        assert pair is not None  # checked by _invalid_load
        x, y = float(pair[0]), float(pair[1])
        d = inputs.k2_direction
        ex, ey = (math.cos(d), math.sin(d)) if isinstance(d, float | int) else (d[0], d[1])
        return given, (ex * x + ey * y, -ey * x + ex * y)

    def _pad_frame(
        self, law: BoundLaw | ToolLaw, pair: tuple[float, float], psi: float
    ) -> tuple[tuple[float, float], float, tuple[float, float] | None]:
        """The load in the tilted law's pad frame, the travel's angle from its x axis and the
        rectangle (None for a round pad): a rectangle's x is its length axis."""
        if not isinstance(law, ToolLaw) or not isinstance(law.tool.shape, RectangularPad):
            return pair, psi, None
        shape = law.tool.shape
        beta = psi + shape.angle  # the length axis from the k2 direction
        cb, sb = math.cos(beta), math.sin(beta)
        turned = (cb * pair[0] + sb * pair[1], -sb * pair[0] + cb * pair[1])
        return turned, -shape.angle, (shape.length, shape.width)

    def _tilted_force(
        self,
        law: BoundLaw | ToolLaw,
        depth: float,
        speed: float,
        k1: float,
        k2: float,
        psi: float,
        inputs: ControlInputs,
    ) -> tuple[float | None, str]:
        """The tilted pad's force for ``depth`` (N), or None and why the level law serves."""
        given, pair = self._load(inputs)
        if pair == (0.0, 0.0):
            return None, ""  # the tilted law at no load is the level law
        load, heading, rectangle = self._pad_frame(law, pair, psi)
        # the abrasive speed, m/s, constant over the pad (the configuration refused others)
        if isinstance(law, ToolLaw):
            v = float(law.speed_factor(speed))
        else:
            assert self._sander is not None
            v = float(self._speed_model.mean_speed(self._sander, speed))
        if not v > 0.0:
            return None, "tilt: the abrasive does not move over the part: the level law"
        kp = self.config.preston
        pad = replace(self._proxy, eccentricity=v)  # its abrasive speed E * 1 rad/s is v
        moments, tilt = (load, None) if given == "moments" else (None, load)
        k1, k2 = _snapped(k1), _snapped(k2)
        try:
            if k1 == 0.0 and k2 == 0.0:
                r = _tilt.force_for_depth_tilted(
                    depth, speed, heading, moments=moments, tilt=tilt, sander=pad,
                    preston=kp, rectangle=rectangle, beyond_model="flag",
                )  # fmt: skip
            elif rectangle is None and k2 > 0.0 and given == "tilt":
                r = _tilt.force_on_curved(
                    depth, speed, k1, k2, psi, tilt=load, sander=pad, preston=kp,
                    beyond_model="flag",
                )  # fmt: skip
            else:
                return None, (
                    f"tilt: no tilted law for {given} on this part (k1 = {k1:.4g}, k2 = "
                    f"{k2:.4g} 1/m, {'round' if rectangle is None else 'rectangular'} pad): "
                    "the level law"
                )
        except _NUMERIC_ERRORS as err:
            return None, f"tilt: {err}: the level law"
        force = float(r.contact.force)
        if not math.isfinite(force):
            return None, "tilt: force not finite: the level law"
        self._solved = (force, r.contact)
        return force, ""

    def _load_fault(
        self,
        law: BoundLaw | ToolLaw,
        force: float,
        k1: float,
        k2: float,
        psi: float,
        inputs: ControlInputs,
    ) -> str:
        """Why ``force`` (N) cannot carry the measured moments or be held at the tilt, or "".

        Measured moments tip the tool over at and below the tipping force; a tilted or
        loaded pad must stay within its compression bound where the tilted contact is known
        (flat parts; a round pad on doubly convex ones)."""
        if force <= 0.0:
            return ""
        given, pair = self._load(inputs)
        if pair == (0.0, 0.0):
            return ""
        load, _, rectangle = self._pad_frame(law, pair, psi)
        pad = self._proxy
        k1, k2 = _snapped(k1), _snapped(k2)
        try:
            if given == "moments":
                tip = _tilt.tipping_force(*load, sander=pad, rectangle=rectangle)
                if force <= tip:
                    return (
                        f"moments: ({pair[0]:.6g}, {pair[1]:.6g}) N m tip the tool over at "
                        f"{force:.6g} N (a contact carries them above {tip:.6g} N)"
                    )
            moments, tilt = (load, None) if given == "moments" else (None, load)
            solved = self._solved
            if solved is not None and solved[0] == force:
                contact = solved[1]  # the command is the tilted law's own solution
            elif k1 == 0.0 and k2 == 0.0:
                if given == "moments":
                    contact = _tilt.contact_for_moments(
                        force, *load, sander=pad, rectangle=rectangle, beyond_model="flag"
                    )
                else:
                    contact = _tilt.contact_for_tilt(
                        force, *load, sander=pad, rectangle=rectangle, beyond_model="flag"
                    )
            elif rectangle is None and k2 > 0.0:
                contact = _tilt.contact_on_curved(
                    force, k1, k2, moments=moments, tilt=tilt, sander=pad, beyond_model="flag"
                )
            else:
                return ""  # no tilted contact known here: the level bound holds
        except _NUMERIC_ERRORS as err:
            return f"{given}: {err}"
        if not contact.within_model:
            return (
                f"model: {force:.6g} N at {given} ({pair[0]:.6g}, {pair[1]:.6g}) compresses "
                f"the pad {contact.compression * 1e3:.4g} mm, beyond its bound "
                f"{pad.max_compression * 1e3:.4g} mm"
            )
        return ""

    def _invalid(self, inputs: ControlInputs) -> str:
        """What is wrong with the inputs, or "" if nothing is."""
        c = self.config
        try:
            vx, vy = inputs.velocity
            vx, vy = float(vx), float(vy)
        except (TypeError, ValueError):
            return "velocity: not a pair of numbers"
        except OverflowError:
            return "velocity: a component too large for a float"
        if not (math.isfinite(vx) and math.isfinite(vy)):
            return f"velocity: not finite ({vx!r}, {vy!r}) m/s"
        if math.hypot(vx, vy) > c.max_speed:
            return f"velocity: speed {math.hypot(vx, vy):.6g} m/s above {c.max_speed:g} m/s"
        if not (isinstance(inputs.k1, float | int) and isinstance(inputs.k2, float | int)):
            return "curvature: not numbers"
        k1, k2 = _finite(inputs.k1), _finite(inputs.k2)
        if k1 is None or k2 is None:
            shown = f"k1 = {_shown(inputs.k1)}, k2 = {_shown(inputs.k2)}"
            return f"curvature: not finite ({shown}) 1/m"
        if k1 < k2:
            return f"curvature: k1 = {k1!r} < k2 = {k2!r} 1/m"
        if max(abs(k1), abs(k2)) > c.max_curvature:
            return f"curvature: |k| above {c.max_curvature:g} 1/m"
        d = inputs.k2_direction
        if isinstance(d, float | int):
            if _finite(d) is None:
                return f"k2_direction: angle {_shown(d)} rad not finite"
        else:
            try:
                ex, ey = float(d[0]), float(d[1])
            except (TypeError, ValueError, IndexError, OverflowError):
                return "k2_direction: not a unit vector or an angle"
            norm = math.hypot(ex, ey)
            if not (math.isfinite(norm) and abs(norm - 1.0) <= _UNIT_TOLERANCE):
                return f"k2_direction: ({ex!r}, {ey!r}) is not a unit vector"
        stick = inputs.stick
        if stick is not None:
            value = _finite(stick)
            if value is None or abs(value) > _STICK_LIMIT:
                return f"stick: {_shown(stick)} outside [-1, 1]"
        g = inputs.trigger
        if not (isinstance(g, float | int) and -AXIS_TOLERANCE <= g <= _TRIGGER_LIMIT):
            return f"trigger: {_shown(g)} outside [0, 1]"
        if not isinstance(inputs.mode, Mode):
            return f"mode: {inputs.mode!r} is not a Mode"
        w = inputs.orbital_speed
        if w is not None and not (isinstance(w, float | int) and 0.0 <= w <= c.max_orbital_speed):
            return f"orbital_speed: {_shown(w)} outside [0, {c.max_orbital_speed:g}] rad/s"
        if w is not None and self._omega0 is None:
            return "orbital_speed: a belt has no orbital speed (its speed is the preset's)"
        return _invalid_edge(inputs) or self._invalid_load(inputs)

    def _invalid_load(self, inputs: ControlInputs) -> str:
        """What is wrong with the moments or the tilt the configuration reads, or ""."""
        source = self.config.moments
        if source == "none" or (source == "tilt" and self.config.tilt is not None):
            return ""
        name, unit = ("moments", "N m") if source == "measured" else ("tilt", "rad")
        pair = inputs.moments if source == "measured" else inputs.tilt
        if pair is None:
            return f"{name}: none measured (moments = {source!r} reads them each tick)"
        try:
            first, second = pair
        except (TypeError, ValueError):
            return f"{name}: not a pair of numbers"
        a, b = _finite(first), _finite(second)
        if a is None or b is None:
            return f"{name}: not finite ({_shown(first)}, {_shown(second)}) {unit}"
        if source == "tilt" and max(abs(a), abs(b)) >= _HALF_PI:
            return f"tilt: ({a!r}, {b!r}) rad not between -pi/2 and pi/2"
        return ""

    def _edge(self, inputs: ControlInputs, vx: float, vy: float) -> Edge | None:
        """The part's end in the pad's principal frame, if it reaches under the pad."""
        e = inputs.edge_distance
        if e is None or float(e) >= self._reach:
            return None
        d = inputs.k2_direction
        ex, ey = (math.cos(d), math.sin(d)) if isinstance(d, float | int) else (d[0], d[1])
        n = inputs.edge_normal
        nx, ny = (vx, vy) if n is None else (float(n[0]), float(n[1]))
        if nx == 0.0 and ny == 0.0:  # at rest with no normal: the law gives no force anyway
            nx, ny = -ey, ex
        # the angle from the k2 direction (ex, ey) to the normal
        return Edge(float(e), math.atan2(ex * ny - ey * nx, ex * nx + ey * ny))

    def _watchdog(self, t: float, inputs: ControlInputs) -> ForceCommand | None:
        """The safe state if any input is stale or stamped in the future, else None."""
        c = self.config
        try:
            named = [("inputs", inputs.stamp), *((str(n), s) for n, s in inputs.stamps)]
        except (TypeError, ValueError):
            return self._safe(t, CommandReason.INVALID_INPUT, "stamps: not (name, stamp) pairs")
        stamps = []
        for name, raw in named:
            stamp = _finite(raw)
            if stamp is None:
                return self._safe(
                    t, CommandReason.INVALID_INPUT, f"stamp of {name}: {_shown(raw)} not finite"
                )
            stamps.append((name, stamp))
        for name, stamp in stamps:
            if t - stamp < -c.max_future and name != "inputs":
                self._ahead[name] = stamp
        # The source to name: the oldest (the newest, ahead), a named one before the
        # inputs' own stamp, which is the oldest of them and says nothing of which went silent.
        name, stamp = min(stamps, key=lambda s: (s[1], s[0] == "inputs"))
        age = t - stamp
        if age > c.max_input_age:
            return self._safe(
                t,
                CommandReason.STALE_INPUT,
                f"{name} {age:.6g} s old (max_input_age {c.max_input_age:g} s)",
            )
        name, stamp = max(stamps, key=lambda s: (s[1], s[0] != "inputs"))
        age = t - stamp
        if not c.is_fresh(age):
            return self._safe(
                t,
                CommandReason.INVALID_INPUT,
                f"{name} stamped {-age:.6g} s in the future (max_future {c.max_future:g} s)",
            )
        for name, stamp in stamps:
            if self.refused_ahead(name, stamp):
                return self._safe(
                    t,
                    CommandReason.INVALID_INPUT,
                    f"{name} stamped {stamp:.6g} s, ahead of the clock when it arrived",
                )
        return None

    def step(self, t: float, inputs: ControlInputs | None) -> ForceCommand:
        """One tick at time ``t`` (s): the force command for ``inputs``.

        With a surface target, the tick's command is added to the tracked removal at the
        tick's contact (position, velocity, curvatures of ``inputs``); a tick whose contact
        is not known (inputs missing or invalid) adds nothing, and the next known one closes
        the interval at the last known contact and force: the removal is over-counted
        there, never missed.

        Parameters
        ----------
        t : float
            The tick's time on the controller's clock, s; non-decreasing (a tick before
            the last one is a clock that stepped back: the safe state, and the new clock).
        inputs : ControlInputs or None
            The latest inputs; None before any has arrived.

        Returns
        -------
        ForceCommand
            Never raises on bad inputs: they give the safe state with a reason.
        """
        last = self._t
        self._demand = None
        if self._tracker is not None:
            self._pressing = self._pressing_at(t, last)
        cmd = self._step(t, inputs)
        if self._tracker is not None:
            self._track(cmd, inputs, last)
            self._pressed = self._pressing
        return cmd

    def _pressing_at(self, t: object, last: float | None) -> float:
        """The force the unit presses at ``t`` (N): the last command, held since the last
        tick, through the first-order response of ``force_response`` (at once for 0)."""
        tau = self.config.force_response
        now = _finite(t)
        if tau == 0.0 or last is None or now is None or now <= last:
            return self._pressed if tau > 0.0 else self._force
        held = self._force
        return held + (self._pressed - held) * math.exp(-(now - last) / tau)

    def _contact(self, inputs: ControlInputs) -> tuple[float, ...] | None:
        """``(x, y, vx, vy, k1, k2, heading, speed_scale)`` of the inputs, or None where any
        of them is not a finite number (the tracker's :meth:`~RemovalTracker.add` order)."""
        try:
            pos, vel = inputs.position, inputs.velocity
            if pos is None:
                return None
            x, y = _finite(pos[0]), _finite(pos[1])
            vx, vy = _finite(vel[0]), _finite(vel[1])
            k1, k2 = _finite(inputs.k1), _finite(inputs.k2)
            d = inputs.k2_direction
            ex, ey = (math.cos(d), math.sin(d)) if isinstance(d, float | int) else (d[0], d[1])
            angle = _finite(math.atan2(float(ey), float(ex)))
        except (TypeError, ValueError, IndexError, OverflowError):
            return None
        values = (x, y, vx, vy, k1, k2, angle)
        if any(v is None for v in values):
            return None
        x, y, vx, vy, k1, k2, angle = (float(v) for v in values)  # type: ignore[arg-type]
        if k1 < k2:
            return None
        if vx != 0.0 or vy != 0.0:
            angle -= math.atan2(vy, vx)  # from the travel to the k2 direction
        scale = 1.0
        w = _finite(inputs.orbital_speed) if inputs.orbital_speed is not None else None
        if w is not None and self._omega0 is not None and w >= 0.0:
            scale = w / self._omega0
        return (x, y, vx, vy, k1, k2, angle, scale)

    def _track(self, cmd: ForceCommand, inputs: ControlInputs | None, last: float | None) -> None:
        """Add this tick's command to the tracked removal (see :meth:`step`)."""
        tracker = self._tracker
        assert tracker is not None
        if last is not None and cmd.t < last:  # the clock stepped back: a new interval
            tracker.interrupt()
        contact = None if inputs is None else self._contact(inputs)
        if contact is None:
            return
        previous = tracker.last_time
        if previous is not None and not cmd.t > previous:
            return  # the same tick again: nothing has passed
        x, y, vx, vy, k1, k2, heading, scale = contact
        # what presses at this tick: the new command at once, or the unit's lagged force
        pressed = cmd.force if self.config.force_response == 0.0 else self._pressing
        try:
            tracker.add(cmd.t, x, y, vx, vy, pressed, k1, k2, heading, scale)
        except TeleosandError:  # an input out of the tracker's range: counted at the next
            return

    def _surface_demand(self, t: float, inputs: ControlInputs, cap: float) -> ForceCommand | float:
        """The depth to ask in to-surface mode (m), or the safe state where there is none."""
        target, tracker = self._target, self._tracker
        if target is None or tracker is None:
            return self._safe(
                t,
                CommandReason.SURFACE_UNKNOWN,
                "surface: no excess map (ControllerConfig.surface)",
            )
        pos = inputs.position
        px = py = None
        if pos is not None:
            try:
                px, py = _finite(pos[0]), _finite(pos[1])
            except (TypeError, IndexError):
                px = py = None
        if px is None or py is None:
            return self._safe(
                t,
                CommandReason.SURFACE_UNKNOWN,
                f"position: {_shown(pos)} not a pair of finite numbers of m (to-surface mode "
                "looks up the excess under the pad there)",
            )
        assert self._sander is not None
        demand = target.target_depth(
            tracker, px, py, self._sander.pad_radius, cap, now=t, lowest_bound=False
        )
        self._demand = demand
        if demand.reason == "done":
            return self._safe(
                t,
                CommandReason.SURFACE_REACHED,
                f"surface: {demand.mean_remaining * 1e6:.3g} um left on average under the pad, "
                f"{demand.min_remaining * 1e6:.3g} um at the least (tolerance "
                f"{target.tolerance * 1e6:.3g} um)",
            )
        if demand.reason != "remaining":
            what = {
                "hole": "a cell of the excess map under the pad is unknown (a hole)",
                "off_map": "the pad reaches beyond the excess map",
                "stale_map": (
                    f"the excess map, measured at {target.scanned_at!r} s, is older than its "
                    f"max_age {target.max_age!r} s"
                ),
            }[demand.reason]
            return self._safe(t, CommandReason.SURFACE_UNKNOWN, f"surface: {what}")
        return demand.depth

    def _crosses_tolerance(self, t: float, force: float, dt: float, inputs: ControlInputs) -> str:
        """Why pressing ``force`` (N) from now could take a cell below the tolerance, or "".

        The removal still to count at each cell the pad will reach - half of the interval
        since the last tick at the last contact and force, half at this tick's contact and
        force (the tracker's trapezoid), then the next interval, taken as at least
        ``max_slew_gap``, and the fall of the force after a lift (``force_response``), the
        pad going on at its measured velocity (:meth:`RemovalTracker.pending`) - against
        what remains there plus the tolerance."""
        target, tracker = self._target, self._tracker
        assert target is not None
        assert tracker is not None
        contact = self._contact(inputs)
        if contact is None:  # checked valid before: a contact the tracker cannot place
            return "surface: the contact under the pad is not known"
        x, y, vx, vy, k1, k2, heading, scale = contact
        last = tracker.last_time
        if last is not None and not t > last:
            return ""  # the same tick again: nothing more is pressed than was checked
        # the next interval, then the decay of a lift commanded at the next tick: the
        # force moves from what presses now towards the command, never beyond the larger
        tau = self.config.force_response
        ahead = max(dt, self.config.max_slew_gap)
        pressing = max(force, self._pressing) if tau > 0.0 else force
        try:
            rows, cols, extra = tracker.pending(
                t, x, y, vx, vy, pressing, k1, k2, heading, scale, ahead=ahead, decay=tau
            )
        except TeleosandError as err:
            return f"surface: {err}"
        # the window only: the whole map's difference each tick would cost the map's size
        left = target.excess.thickness[rows, cols] - tracker.removed[rows, cols]
        pressed = extra > 0.0
        if not pressed.any():
            return ""
        margin = left[pressed] + target.tolerance - extra[pressed]
        worst = int(np.argmin(margin))
        if margin[worst] >= 0.0:
            return ""
        return (
            f"surface: {force:.4g} N for the next {ahead * 1e3:.3g} ms would remove "
            f"{extra[pressed][worst] * 1e6:.3g} um where {left[pressed][worst] * 1e6:.3g} um "
            f"remain (tolerance {target.tolerance * 1e6:.3g} um below the surface)"
        )

    def _step(self, t: float, inputs: ControlInputs | None) -> ForceCommand:
        """:meth:`step` without the tracking."""
        c = self.config
        now = _finite(t)
        if now is None:
            return self._safe(
                self._t if self._t is not None else 0.0,
                CommandReason.INVALID_INPUT,
                f"t: {_shown(t)} not finite",
            )
        t = now
        last = self._t
        self._t = t
        if last is not None and t < last:  # the clock stepped back: adopt it (module doc)
            return self._safe(
                t,
                CommandReason.INVALID_INPUT,
                f"t: {t!r} s, {last - t:.6g} s before the last tick: the clock stepped back",
            )
        dt = 0.0 if last is None else t - last
        if inputs is None:
            return self._safe(t, CommandReason.NO_INPUT)
        fault = self._watchdog(t, inputs)
        if fault is not None:
            return fault
        problem = self._invalid(inputs)
        if problem:
            return self._safe(t, CommandReason.INVALID_INPUT, problem)

        vx, vy = float(inputs.velocity[0]), float(inputs.velocity[1])
        speed = math.hypot(vx, vy)
        if c.wear is not None:
            self._wear_tick(c.wear, dt, speed, self._law_at(vx, vy, speed), inputs.orbital_speed)
        stationary = 0.0
        if self._detector is not None:
            stationary = self._filter.update(
                t, vx, vy, inputs.commanded_velocity, inputs.command_stamp
            )
        trigger = axis_reading(inputs.trigger, 0.0, 1.0)
        if trigger <= c.trigger_release:
            return self._safe(t, CommandReason.HOVER)
        w = inputs.orbital_speed
        if w is not None and w < c.min_orbital_speed:
            return self._safe(
                t,
                CommandReason.SANDER_STALLED,
                f"orbital_speed: {float(w):.6g} rad/s below min_orbital_speed "
                f"{c.min_orbital_speed:g} rad/s",
            )

        edge = self._edge(inputs, vx, vy)
        if edge is not None and self._sander is None:
            return self._safe(
                t,
                CommandReason.OFF_PART,
                f"the part's end {float(edge.distance) * 1e3:.4g} mm from the pad centre "
                "reaches under the pad; the cut contact is modelled for a round orbital "
                "pad only",
            )
        if edge is not None:
            assert self._sander is not None
            share = overhang_share(edge.distance, self._sander.pad_radius)
            if share > c.max_overhang:
                return self._safe(
                    t,
                    CommandReason.OFF_PART,
                    f"{share:.0%} of the pad over the end (max {c.max_overhang:.0%})",
                )

        case: ContactCase | None = None
        detail = ""
        tilted = False
        d = inputs.k2_direction
        if isinstance(d, float | int):
            ex, ey = math.cos(d), math.sin(d)
        else:
            ex, ey = float(d[0]), float(d[1])
        k1, k2 = float(inputs.k1), float(inputs.k2)
        # the travel's angle from the k2 direction, signed (a rectangle is not symmetric)
        psi = math.atan2(ex * vy - ey * vx, ex * vx + ey * vy) if speed > 0.0 else 0.0
        law = self._law_at(vx, vy, speed)
        surface = inputs.mode is Mode.SURFACE
        depth = trigger * self._targets.max_depth
        if surface:
            asked = self._surface_demand(t, inputs, depth)
            if isinstance(asked, ForceCommand):
                return asked
            depth = asked
        if inputs.mode is Mode.FORCE:
            requested, reason = trigger * self._targets.max_force, CommandReason.CONSTANT_FORCE
        elif self._detector is not None and stationary > c.stationary_threshold:
            requested, reason = trigger * self._targets.max_force, CommandReason.STATIONARY
        else:
            if w is not None and self._omega0 is not None:
                # The law's abrasive speed (E * omega_m, or omega r for a rotary tool) scales
                # with the measured drive speed, so a measured one is the preset's tool with
                # the depth scaled inversely; a tool slowed below the floor is not pressed
                # harder still, which would slow it more: the law works at the floor.
                floor = c.law_orbital_floor * self._omega0
                depth *= self._omega0 / max(float(w), floor)
                if w < floor:
                    detail = (
                        f"orbital_speed: {float(w):.6g} rad/s below law_orbital_floor "
                        f"({c.law_orbital_floor:g} of {self._omega0:g} rad/s): the law works "
                        f"at {floor:.6g} rad/s, removing less"
                    )
            if c.wear is not None:
                depth /= max(self._eta, _MIN_EFFICIENCY)  # removal is linear in k_p
            r: LawResult | None = None
            try:
                if edge is not None:
                    assert self._sander is not None
                    r = force_for_depth_at_edge(
                        depth, speed, k1, k2, psi, edge, sander=self._sander,
                        preston=c.preston, beyond_model="flag",
                    )  # fmt: skip
                else:
                    if c.moments != "none":
                        force, note = self._tilted_force(law, depth, speed, k1, k2, psi, inputs)
                        if force is not None:  # only its force is read below
                            tilted = True
                            r = LawResult(force, depth, 0.0, 0.0, ContactCase.FLAT, 1)
                        detail = "; ".join(x for x in (detail, note) if x)
                    if r is None:
                        r = law.force_for_depth(  # beyond the model: flagged, clamped below
                            depth,
                            speed,
                            k1,
                            k2,
                            heading_between(vx, vy, ex, ey) if self._sander else psi,
                        )
            except TeleosandError as err:
                return self._safe(t, CommandReason.INVALID_INPUT, f"law: {err}")
            assert r is not None
            requested = float(r.force)
            if not math.isfinite(requested):
                return self._safe(t, CommandReason.INVALID_INPUT, "law: force not finite")
            reason = CommandReason.TO_SURFACE if surface else CommandReason.DEPTH_CONTROL
            case = None if tilted else ContactCase(int(r.case))

        f = min(max(requested, c.min_force), c.max_force)
        saturated = f != requested
        try:
            bound = self._bound_for(law, f, k1, k2, psi)
        except TeleosandError as err:
            return self._safe(t, CommandReason.INVALID_INPUT, f"model: {err}")
        if edge is not None:  # less of the pad carries the force
            assert self._sander is not None
            bound = min(bound, max_force_at_edge(k1, k2, edge, self._sander))
        model_limited = f > bound
        worn = (
            reason in (CommandReason.DEPTH_CONTROL, CommandReason.TO_SURFACE)
            and c.wear is not None
            and self._eta < 1.0
        )
        if worn and (requested > c.max_force or model_limited):
            limit = f"max_force {c.max_force:g} N" if requested > c.max_force else "the pad model"
            note = (
                f"wear: the sheet at efficiency {self._eta:.3g} asks {requested:.6g} N, beyond "
                f"{limit}: the limit holds, removing less"
            )
            detail = "; ".join(x for x in (detail, note) if x)
        if model_limited:
            if bound < c.min_force:  # the force unit cannot press this lightly
                return self._safe(
                    t,
                    CommandReason.INVALID_INPUT,
                    f"model: {bound:.6g} N compresses the pad to its bound, below min_force",
                )
            f = bound
        prev = self._force
        # A stalled or slow loop does not earn a larger step: a tick counts at most the gap.
        step = c.slew_rate * min(dt, c.max_slew_gap)
        hi = prev + step if prev > 0.0 else max(c.min_force, step)  # touch-down at min_force
        lo = prev - step
        # The pad model's bound is hard: falling to it at once is the safe direction, as the
        # safe state is, where the slew limit would keep pressing beyond the model.
        limited = min(max(f, lo), hi, bound)
        if c.moments != "none":
            if not tilted:
                self._solved = None
            problem = self._load_fault(law, limited, k1, k2, psi, inputs)
            if problem:
                note = "; ".join(x for x in (problem, detail) if x)
                return self._safe(t, CommandReason.INVALID_INPUT, note)
        if surface:
            crossing = self._crosses_tolerance(t, limited, dt, inputs)
            if crossing:
                return self._safe(t, CommandReason.SURFACE_REACHED, crossing)
        self._force = limited
        return ForceCommand(
            t,
            limited,
            reason,
            requested,
            stationary,
            case,
            saturated,
            limited != f,
            detail,
            model_limited=model_limited,
            tilted=tilted,
        )


# The smallest efficiency compensated: a sheet worn to nothing would ask an unbounded depth;
# the force limits stop it long before (a 10^6-fold depth).
_MIN_EFFICIENCY = 1e-6


def _snapped(k: float) -> float:
    """A curvature (1/m) below the law's floor as zero: a flat part to the tilted law."""
    return 0.0 if abs(k) < CURVATURE_FLOOR else k


def _tilt_sander(tool: Tool) -> Sander:
    """The tilted law's pad: the tool's stiffness, bound and (round) radius; each tick sets
    its eccentricity to the tool's abrasive speed (m/s) at an orbital speed of 1 rad/s."""
    shape = tool.shape
    radius = shape.radius if not isinstance(shape, RectangularPad) else 0.5 * shape.width
    return Sander(
        radius, 1.0, 1.0, tool.pad_modulus, tool.pad_thickness, tool.max_compression_fraction
    )


def _invalid_edge(inputs: ControlInputs) -> str:
    """What is wrong with the part's end in the inputs, or "" if nothing is."""
    e = inputs.edge_distance
    if e is not None:
        try:  # an int too large for a float overflows: refuse it, never raise
            ok = isinstance(e, float | int) and not isinstance(e, bool) and math.isfinite(e)
        except OverflowError:
            ok = False
        if not ok:
            return f"edge_distance: {e!r} not a finite number of m"
    n = inputs.edge_normal
    if n is not None:
        try:
            nx, ny = float(n[0]), float(n[1])
        except (TypeError, ValueError, IndexError, OverflowError):
            return "edge_normal: not a unit vector"
        norm = math.hypot(nx, ny)
        if not (math.isfinite(norm) and abs(norm - 1.0) <= _UNIT_TOLERANCE):
            return f"edge_normal: ({nx!r}, {ny!r}) is not a unit vector"
    return ""
