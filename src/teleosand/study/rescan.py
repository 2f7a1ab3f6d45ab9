"""A re-scan against the drift of a wrong Preston coefficient, in the to-surface mode.

The controller's to-surface mode (:attr:`~teleosand.control.Mode.SURFACE`) asks under the pad
for what remains of the excess map less the removal it has tracked, and it tracks that removal
with its own Preston coefficient. A coefficient off by a factor makes the tracked removal
drift from the true one in proportion to what has been removed: a coefficient believed too
high leaves filler the controller thinks is gone, one believed too low sands below the
surface. Only a measurement of the part as it is can correct that; this module shows how much
one re-scan does.

:func:`drift_session` sands a filled part in simulation with the whole loop
(:func:`teleosand.teleop.run_teleop_sim`): a scripted operator holds the trigger and moves
the sander along a :class:`Raster` (strokes along x, steps in y), the controller in surface
mode believes a Preston coefficient ``preston`` while the part is sanded with ``factor``
times it, and the true removal is the simulator's (:func:`teleosand.teleop.run.removal_map`
with the true coefficient). Optionally, once the controller believes that no more than a
share ``rescan_left`` of the filler is left (a cue the operator has), the part as it then is
(nominal surface + the true remaining excess) is scanned with range noise
(:func:`scan_as_sanded`), turned into an excess map by :func:`teleosand.geometry.excess_map`
(the local quadric fits, with their sigma), and handed to :meth:`TeleopController.rescanned
<teleosand.control.TeleopController.rescanned>`: the map replaced, the tracked removal
reset; the session then goes on. :func:`drift_study` runs the same session without and with
the re-scan (and with the true coefficient, and with a noiseless re-scan), and
:func:`plot_drift` draws them.

Examples
--------
>>> r = Raster(0.05, 0.01, row_step=0.01, speed=0.04)
>>> r.rows.round(3).tolist(), round(r.sweep_time, 3)
([-0.01, 0.0, 0.01], 8.0)
>>> motion = r.motion(sweeps=2)
>>> [tuple(round(v, 6) for v in motion(t, None)) for t in (0.0, 0.1, 2.5, 2.6, 2.8, 2.9)]
[(0.0, 0.0), (0.04, 0.0), (0.04, 0.0), (0.0, 0.04), (-0.01, 0.03), (-0.04, 0.0)]
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import RegularGridInterpolator

from ..checks import finite, non_negative, positive
from ..control import (
    ControllerConfig,
    Mode,
    MotionCueDetector,
    RemovalFit,
    SurfaceTarget,
    TeleopController,
    TriggerScale,
)
from ..errors import InvalidParameterError
from ..extras import require
from ..geometry.excess import excess_map, filled_scan
from ..geometry.synthetic import surface_of
from ..parts import ExcessMap, Part
from ..parts.filler import Patch, filled_excess
from ..removal import Preston, Sander
from ..sim import SimulationResult
from ..teleop.loop import TeleopLoop
from ..teleop.operators import Motion, OperatorInput, ScriptedOperator, constant_trigger
from ..teleop.plants import PLANTS
from ..teleop.run import TeleopRun, removal_map, run_teleop_sim

__all__ = [
    "DEFAULT_NOISE",
    "DriftSession",
    "DriftSetting",
    "DriftStudy",
    "Raster",
    "drift_session",
    "drift_study",
    "plot_drift",
    "scan_as_sanded",
]

Array = NDArray[np.float64]

DEFAULT_NOISE = 0.5e-3
"""Range noise of the re-scan, m (0.5 mm: a depth camera over the cell, not a lab scanner)."""


@dataclass(frozen=True, slots=True)
class Raster:
    """A scripted operator's path: strokes along x, a step in y between them.

    The pad's centre strokes from ``-half_length`` to ``half_length`` and back at ``speed``;
    between strokes it steps one row in y at the same speed. A *sweep* strokes every row once,
    from ``-half_width`` up to ``half_width``; the next sweep comes back down the same rows,
    reversing along x on the last row without a step. The robot's acceleration limit rounds
    the corners (by about ``speed^2 / 2a``, 0.4 mm at 40 mm/s and 2 m/s^2: keep a margin).

    Parameters
    ----------
    half_length : float
        Half the stroke, m (> 0).
    half_width : float
        Half the band of rows, m (>= 0; 0 is a single row at y = 0).
    row_step : float
        The largest step between rows, m (> 0); the rows are evenly spaced across the band.
    speed : float
        Speed of the strokes and steps, m/s (> 0).

    Examples
    --------
    >>> r = Raster(0.07, 0.02, row_step=0.015, speed=0.04)
    >>> r.rows.round(4).tolist(), r.start
    ([-0.02, -0.0067, 0.0067, 0.02], (-0.07, -0.02))
    """

    half_length: float
    half_width: float
    row_step: float
    speed: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "half_length", positive("half_length", self.half_length, "m"))
        width = float(non_negative("half_width", self.half_width, "m"))
        object.__setattr__(self, "half_width", width)
        object.__setattr__(self, "row_step", positive("row_step", self.row_step, "m"))
        object.__setattr__(self, "speed", positive("speed", self.speed, "m/s"))

    @classmethod
    def over(
        cls, part: Part, sander: Sander, *, row_step: float, speed: float, margin: float = 1e-3
    ) -> Raster:
        """The raster whose pad stays ``margin`` (m) inside the part's ends and sides.

        Raises
        ------
        InvalidParameterError
            The pad, with the margin, is wider than the part.
        """
        m = float(non_negative("margin", margin, "m"))
        reach = sander.pad_radius + m
        half_length, half_width = 0.5 * part.length - reach, 0.5 * part.width - reach
        if half_length <= 0.0 or half_width < 0.0:
            raise InvalidParameterError(
                "part", f"{part.length} x {part.width} m",
                f"a part longer and wider than the pad's diameter plus the margins "
                f"({2 * reach} m)",
            )  # fmt: skip
        return cls(half_length, half_width, row_step, speed)

    @property
    def rows(self) -> Array:
        """The rows' y, m, from ``-half_width`` to ``half_width``."""
        count = max(1, math.ceil(2.0 * self.half_width / self.row_step - 1e-9)) + 1
        if self.half_width == 0.0:
            count = 1
        return np.linspace(-self.half_width, self.half_width, count)

    @property
    def start(self) -> tuple[float, float]:
        """Where the pad's centre starts, m: the first row's left end."""
        return (-self.half_length, -self.half_width)

    @property
    def sweep_time(self) -> float:
        """Duration of one sweep, s: every row's stroke and the steps between them."""
        return (2.0 * self.half_length * self.rows.size + 2.0 * self.half_width) / self.speed

    def motion(self, sweeps: int) -> Motion:
        """The robot's velocity commands for ``sweeps`` sweeps, then rest.

        Each command is the path's displacement since the previous call over the time
        between: a robot that holds each command until the next follows the path one tick
        late, the positions exact at the ticks whatever the tick rate (a velocity sampled at
        the ticks would lose up to a tick's travel at every corner).

        Returns
        -------
        callable
            ``motion(t, operator) -> (vx, vy)`` in m/s, as the loop takes it (the operator's
            input is not read: the path is scripted). It keeps the time of its last call.
        """
        _count("sweeps", sweeps, 1)
        v, rows = self.speed, self.rows
        steps = np.diff(rows)
        legs: list[tuple[float, float, float]] = []  # duration, vx, vy
        direction = 1.0
        for k in range(sweeps):
            up = k % 2 == 0
            for i in range(rows.size):
                legs.append((2.0 * self.half_length / v, direction * v, 0.0))
                direction = -direction
                if i < steps.size:
                    step = steps[i] if up else steps[steps.size - 1 - i]
                    legs.append((float(step) / v, 0.0, v if up else -v))
        times = np.concatenate([[0.0], np.cumsum([leg[0] for leg in legs])])
        moves = np.array([[leg[0] * leg[1], leg[0] * leg[2]] for leg in legs])
        corners = np.asarray(self.start) + np.vstack([[0.0, 0.0], np.cumsum(moves, axis=0)])

        def position(t: float) -> Array:
            i = int(np.searchsorted(times, t, side="right")) - 1
            if i >= len(legs):
                return np.asarray(corners[-1])
            i = max(i, 0)
            return np.asarray(corners[i] + (t - times[i]) * np.array(legs[i][1:]))

        last: list[float] = []  # the previous call's time

        def motion(t: float, _: OperatorInput | None) -> tuple[float, float]:
            if not last or t <= last[0]:
                last[:] = [t]
                return (0.0, 0.0)
            d = (position(t) - position(last[0])) / (t - last[0])
            last[:] = [t]
            return (float(d[0]), float(d[1]))

        return motion


def scan_as_sanded(
    part: Part,
    patches: Sequence[Patch],
    removed: SimulationResult,
    *,
    noise: float,
    rng: np.random.Generator,
    spacing: float = 0.5e-3,
    beyond: float = 0.0,
) -> Array:
    """A synthetic scan of a filled part as sanded so far: nominal + excess - removal.

    The returns of :func:`teleosand.geometry.filled_scan` (the filler on the nominal surface,
    Gaussian range noise along z) moved back along the nominal normal by the removal
    ``removed`` (the simulator's map, interpolated bilinearly at each return; 0 off its
    grid). Where the removal exceeds the filler the return lies below the nominal surface.

    Parameters
    ----------
    part : Part
        The nominal part.
    patches : sequence of Dome, Strip or Cluster
        The filler as it was applied.
    removed : SimulationResult
        The removal so far, m (the simulator's, with the true Preston coefficient).
    noise : float
        Standard deviation of the range noise, m.
    rng : numpy.random.Generator
        Source of the jitter and noise.
    spacing : float
        Pixel spacing on the part, m.
    beyond : float
        How far past the part's ends and sides the scan reaches, m (the fixture the part is
        flush with), so that a window about the part's rim is full.

    Returns
    -------
    ndarray, shape (N, 3)
        The returns in the part frame, m.

    Examples
    --------
    >>> from teleosand.parts import FlatPart
    >>> from teleosand.parts.filler import Dome
    >>> from teleosand.sim import ConstantForce, Recorded, simulate
    >>> part, dome = FlatPart(0.1, 0.06), Dome(0.0, 0.0, radius=0.03, height=0.3e-3)
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> rest = Recorded([0.0, 1.0, 2.0], [0.0] * 3, [0.0] * 3)
    >>> r = simulate(part, rest, ConstantForce(40.0), sander=pad, preston=1.362e-9, grid=1e-3)
    >>> pts = scan_as_sanded(part, [dome], r, noise=0.0, rng=np.random.default_rng(0))
    >>> centre = np.hypot(pts[:, 0], pts[:, 1]) < 1e-3
    >>> round(float(pts[centre, 2].mean()) * 1e6)  # um: 300 of filler less 2 s at 40 N
    230
    """
    beyond = float(non_negative("beyond", beyond, "m"))
    extent = (0.5 * part.length + beyond, 0.5 * part.width + beyond)
    pts = filled_scan(part, patches, noise=noise, rng=rng, spacing=spacing, extent=extent)
    depth = RegularGridInterpolator(
        (removed.y, removed.x), removed.depth, bounds_error=False, fill_value=0.0
    )(pts[:, 1::-1])
    surface = surface_of(part, extent=extent[0] + 20e-3)
    _, fx, fy, *_ = surface.derivatives(pts[:, 0], pts[:, 1])
    norm = np.sqrt(1.0 + fx * fx + fy * fy)
    normal = np.column_stack([-fx, -fy, np.ones_like(fx)]) / norm[:, None]
    return np.asarray(pts - depth[:, None] * normal)


@dataclass
class DriftSession:
    """A to-surface session with a Preston coefficient off by ``factor``, and its outcome.

    Attributes
    ----------
    label : str
    factor : float
        True Preston coefficient over the controller's.
    tolerance : float
        The controller's tolerance below the nominal surface, m.
    excess : ExcessMap
        The filler as applied, on the controller's grid (exact: the map the session starts
        from).
    removed : ndarray
        The true removal over the session, m, on the map's grid (the simulator's, true
        coefficient).
    believed : ndarray
        What the controller believes remains at the end, m (``TeleopController.remaining()``).
    run : TeleopRun
        The loop's log (its ``removal`` is the true removal).
    rescan_at : float or None
        When the part was re-scanned, s.
    rescan : ExcessMap or None
        The re-scan's excess map (with its sigma).
    remaining_at_rescan, believed_at_rescan : ndarray or None
        The true remaining excess at the re-scan, and the controller's belief just before, m.
    reasons : dict of str to int
        Ticks by the controller's command reason.
    fit : RemovalFit or None
        With the coefficient refitted at the re-scan: the measured over the tracked removal
        (:func:`~teleosand.control.surface.fit_removal_factor`).
    region : ndarray of bool
        The cells judged for residual filler: the raster's band of pad centres less half a
        pad radius on every side. Nearer the band's rim fewer strokes cover a cell, and the
        mode's look-ahead lifts the pad there once the cells inside are down to the
        tolerance: filler the pad leaves whatever the coefficient.
    """

    label: str
    factor: float
    tolerance: float
    excess: ExcessMap
    region: NDArray[np.bool_]
    removed: Array
    believed: Array
    run: TeleopRun
    rescan_at: float | None = None
    rescan: ExcessMap | None = None
    remaining_at_rescan: Array | None = None
    believed_at_rescan: Array | None = None
    reasons: dict[str, int] = field(default_factory=dict)
    fit: RemovalFit | None = None

    @property
    def remaining(self) -> Array:
        """The true remaining excess at the end, m (negative: below the nominal surface)."""
        return np.asarray(self.excess.thickness - self.removed)

    @property
    def filled(self) -> NDArray[np.bool_]:
        """The cells of :attr:`region` that held filler."""
        return np.asarray(self.region & (self.excess.thickness > 0.0))

    @property
    def residual_max(self) -> float:
        """The thickest filler left on the filled cells, m."""
        return float(np.clip(self.remaining[self.filled], 0.0, None).max())

    @property
    def residual_mean(self) -> float:
        """The mean filler left over the filled cells, m."""
        return float(np.clip(self.remaining[self.filled], 0.0, None).mean())

    @property
    def residual_rms(self) -> float:
        """The RMS of the filler left over the filled cells, m."""
        left = np.clip(self.remaining[self.filled], 0.0, None)
        return float(np.sqrt(np.mean(left * left)))

    @property
    def deepest(self) -> float:
        """The deepest point below the nominal surface, m (0 if none)."""
        return float(max(0.0, -float(self.remaining.min())))

    @property
    def crossed(self) -> int:
        """Cells sanded below the nominal surface by more than the tolerance."""
        return int((self.remaining < -self.tolerance).sum())

    @property
    def crossed_area(self) -> float:
        """Area sanded below the nominal surface by more than the tolerance, m^2."""
        dx, dy = self.excess.spacing
        return self.crossed * dx * dy


@dataclass
class DriftStudy:
    """The same session without and with a re-scan.

    Attributes
    ----------
    setting : DriftSetting
    without, with_rescan : DriftSession
    sigma : float
        Median sigma of the re-scan's map over the filled cells, m.
    reference : DriftSession or None
        The same session with the true coefficient and no re-scan: what the mode leaves
        without any drift.
    noiseless : DriftSession or None
        The session with a re-scan without range noise: what the noise costs.
    refitted : DriftSession or None
        The session with the re-scan that also refits the coefficient
        (``TeleopController.rescanned(..., refit_preston=True)``).
    """

    setting: DriftSetting
    without: DriftSession
    with_rescan: DriftSession
    sigma: float
    reference: DriftSession | None = None
    noiseless: DriftSession | None = None
    refitted: DriftSession | None = None


def _count(name: str, value: int, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise InvalidParameterError(name, value, f"an integer >= {low}")
    return value


@dataclass(frozen=True)
class DriftSetting:
    """A to-surface session with the controller's Preston coefficient off by ``factor``.

    Parameters
    ----------
    part : Part
        The nominal part.
    patches : sequence of Dome, Strip or Cluster
        The filler; the controller starts from its exact map on a grid of ``grid``.
    sander : Sander
    preston : Preston
        The coefficient the controller believes.
    factor : float
        The true coefficient over ``preston`` (> 0): the simulator sands with
        ``factor * preston``.
    raster : Raster
        The operator's path; the trigger is held fully pulled.
    sweeps : int
        Sweeps of the raster in the session (>= 1).
    max_depth : float
        Depth at full trigger, m: the most a pass is asked for.
    tolerance : float
        How far below the nominal surface the controller may go, m (>= 0).
    noise : float
        The re-scan's range noise, m.
    scan_spacing : float
        The re-scan's pixel spacing, m.
    window : float
        Side of the square of returns fitted about each cell of the re-scan's map, m.
    grid : float
        The map's, the controller's and the simulator's grid step, m.
    rate : float
        Controller ticks per second, Hz.
    max_force : float
        The trigger's full force, N (applied while the sander is stationary).
    seed : int
        Seed of the re-scan's jitter and noise.
    """

    part: Part
    patches: tuple[Patch, ...]
    sander: Sander
    preston: Preston
    factor: float
    raster: Raster
    sweeps: int
    max_depth: float
    tolerance: float
    noise: float = DEFAULT_NOISE
    scan_spacing: float = 0.5e-3
    window: float = 20e-3
    grid: float = 2e-3
    rate: float = 100.0
    max_force: float = 40.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.part, Part):
            raise InvalidParameterError("part", repr(self.part), "a teleosand.parts.Part")
        if not isinstance(self.sander, Sander):
            raise InvalidParameterError("sander", repr(self.sander), "a teleosand.removal.Sander")
        if not isinstance(self.preston, Preston):
            raise InvalidParameterError(
                "preston", repr(self.preston), "a teleosand.removal.Preston"
            )
        if not isinstance(self.raster, Raster):
            raise InvalidParameterError("raster", repr(self.raster), "a Raster")
        patches = tuple(self.patches)
        if not patches:
            raise InvalidParameterError("patches", "none", "at least one Dome, Strip or Cluster")
        object.__setattr__(self, "patches", patches)
        object.__setattr__(self, "factor", positive("factor", self.factor, ""))
        object.__setattr__(self, "sweeps", _count("sweeps", self.sweeps, 1))
        object.__setattr__(self, "max_depth", positive("max_depth", self.max_depth, "m"))
        object.__setattr__(self, "tolerance", non_negative("tolerance", self.tolerance, "m"))
        object.__setattr__(self, "noise", non_negative("noise", self.noise, "m"))
        object.__setattr__(self, "scan_spacing", positive("scan_spacing", self.scan_spacing, "m"))
        object.__setattr__(self, "window", positive("window", self.window, "m"))
        object.__setattr__(self, "grid", positive("grid", self.grid, "m"))
        object.__setattr__(self, "rate", positive("rate", self.rate, "Hz"))
        object.__setattr__(self, "max_force", positive("max_force", self.max_force, "N"))
        object.__setattr__(self, "seed", _count("seed", self.seed, 0))

    @property
    def duration(self) -> float:
        """The session's length, s."""
        return self.sweeps * self.raster.sweep_time

    @property
    def true_preston(self) -> Preston:
        """The coefficient the part is sanded with."""
        return Preston(self.factor * self.preston.coefficient)


def drift_session(
    setting: DriftSetting,
    *,
    rescan_left: float | None = None,
    label: str = "",
    refit: bool = False,
) -> DriftSession:
    """Sand the filled part to the surface, optionally re-scanning it once on the way.

    Parameters
    ----------
    setting : DriftSetting
    rescan_left : float, optional
        Re-scan on the first tick where the controller believes that no more than this share
        (0 to 1) of the filler is left: its remaining excess, clipped at 0 and averaged over
        the judged cells (:attr:`DriftSession.filled`), over the same mean as applied. None:
        never.
    label : str
        The session's name.
    refit : bool
        At the re-scan, also refit the controller's Preston coefficient from the removal the
        two maps measured against the removal it tracked.

    Returns
    -------
    DriftSession

    Notes
    -----
    The plant is ideal (no lag, no delay, no noise), so that the drift is the coefficient's
    alone; the re-scan takes no time. The true removal at the re-scan is simulated from the
    loop's log so far (the measured position and force, which the simulated devices report
    exactly); the removal over the whole session from the run's true path and force.
    """
    s = setting
    if rescan_left is not None and not 0.0 < float(finite("rescan_left", rescan_left, "")) < 1.0:
        raise InvalidParameterError("rescan_left", rescan_left, "None or between 0 and 1")
    part, grid = s.part, s.grid
    excess = filled_excess(part.length, part.width, s.patches, grid, source="filler as applied")
    config = ControllerConfig(
        s.sander,
        s.preston,
        targets=TriggerScale(s.max_depth, s.max_force),
        surface=SurfaceTarget(excess, tolerance=s.tolerance),
        # the ideal robot follows its commands at once: the cues lead it by nothing
        cues=MotionCueDetector(command_lead=0.0, look_ahead=0.05),
    )
    truth = dataclasses.replace(config, preston=s.true_preston)
    rng = np.random.default_rng(s.seed)
    inset = 0.5 * s.sander.pad_radius
    region = np.asarray(
        (np.abs(excess.x)[None, :] <= s.raster.half_length - inset + 1e-9)
        & (np.abs(excess.y)[:, None] <= max(s.raster.half_width - inset, 0.0) + 1e-9)
    )
    judged = region & (excess.thickness > 0.0)
    applied = float(excess.thickness[judged].mean())
    seen: dict[str, object] = {}

    def tick(loop: TeleopLoop, t: float) -> None:
        seen["controller"] = loop.controller
        if rescan_left is None or "rescan" in seen:
            return
        believed = np.clip(loop.controller.remaining()[judged], 0.0, None)
        if float(believed.mean()) > rescan_left * applied:
            return
        log = loop.log.arrays()
        so_far = TeleopRun(
            {"t": log["t"], "x_true": log["x"], "y_true": log["y"],
             "force_on_part": log["force_measured"]},
            None, (float(log["t"][0]), float(log["t"][-1])),
        )  # fmt: skip
        removed = removal_map(so_far, part, truth, so_far.window, grid)
        pts = scan_as_sanded(
            part, s.patches, removed, noise=s.noise, rng=rng, spacing=s.scan_spacing,
            beyond=0.5 * s.window,
        )  # fmt: skip
        new = excess_map(part, pts, spacing=grid, window=s.window, source=f"re-scan at {t:.1f} s")
        seen["believed_at_rescan"] = np.array(loop.controller.remaining())
        seen["remaining_at_rescan"] = excess.thickness - removed.depth
        seen["fit"] = loop.controller.rescanned(new, scanned_at=t, refit_preston=refit)
        seen["rescan"], seen["rescan_at"] = new, t

    run = run_teleop_sim(
        part,
        config,
        ScriptedOperator(constant_trigger(1.0, Mode.SURFACE)),
        s.raster.motion(s.sweeps),
        plant=PLANTS["ideal"],
        duration=s.duration,
        rate=s.rate,
        grid=None,
        start=s.raster.start,
        tick=tick,
    )
    run.removal = removal_map(run, part, truth, run.window, grid)
    controller = seen["controller"]
    assert isinstance(controller, TeleopController)
    rescan = seen.get("rescan")
    return DriftSession(
        label=label,
        factor=s.factor,
        tolerance=s.tolerance,
        excess=excess,
        region=region,
        removed=np.asarray(run.removal.depth),
        believed=np.asarray(controller.remaining()),
        run=run,
        rescan_at=_float_or_none(seen.get("rescan_at")),
        rescan=rescan if isinstance(rescan, ExcessMap) else None,
        remaining_at_rescan=_array_or_none(seen.get("remaining_at_rescan")),
        believed_at_rescan=_array_or_none(seen.get("believed_at_rescan")),
        reasons=dict(Counter(r.value for r in run.reasons())),
        fit=fit if isinstance(fit := seen.get("fit"), RemovalFit) else None,
    )


def _float_or_none(value: object) -> float | None:
    return None if value is None else float(value)  # type: ignore[arg-type]


def _array_or_none(value: object) -> Array | None:
    return None if value is None else np.asarray(value, dtype=np.float64)


def drift_study(
    setting: DriftSetting,
    *,
    rescan_left: float,
    reference: bool = True,
    noiseless: bool = False,
    refit: bool = False,
) -> DriftStudy:
    """The same session without and with a re-scan once ``rescan_left`` is believed left.

    Parameters
    ----------
    setting : DriftSetting
    rescan_left : float
        The share of the filler the controller believes left when the part is re-scanned
        (see :func:`drift_session`).
    reference : bool
        Also run the session with the true coefficient (``factor`` 1) and no re-scan.
    noiseless : bool
        Also run the session with a re-scan without range noise.
    refit : bool
        Also run the session whose re-scan refits the Preston coefficient.

    Returns
    -------
    DriftStudy
    """
    without = drift_session(setting, label="no re-scan")
    with_rescan = drift_session(setting, rescan_left=rescan_left, label="re-scan")
    m = with_rescan.rescan
    if m is None or m.sigma is None:
        raise InvalidParameterError(
            "rescan_left", rescan_left,
            "a share the controller comes down to within the session (no re-scan was made)",
        )  # fmt: skip
    filled = with_rescan.filled & m.known
    exact = perfect = None
    if reference:
        exact = drift_session(dataclasses.replace(setting, factor=1.0), label="true coefficient")
    if noiseless:
        perfect = drift_session(
            dataclasses.replace(setting, noise=0.0), rescan_left=rescan_left,
            label="noiseless re-scan",
        )  # fmt: skip
    refitted = None
    if refit:
        refitted = drift_session(
            setting, rescan_left=rescan_left, label="re-scan, coefficient refitted", refit=True
        )
    sigma = float(np.median(m.sigma[filled]))
    return DriftStudy(
        setting, without, with_rescan, sigma, reference=exact, noiseless=perfect,
        refitted=refitted,
    )  # fmt: skip


def plot_drift(studies: Sequence[DriftStudy], path: str | Path) -> Path:
    """Per study a row: the true remaining excess at the end without and with the re-scan
    (µm, below the nominal surface negative; the colour scale that of the judged cells, the
    unsanded rim beyond them saturated), and the centreline's profiles.

    Parameters
    ----------
    studies : sequence of DriftStudy
    path : str or Path
        PNG file to write; its folder is created.

    Returns
    -------
    Path
        The file written.
    """
    if not studies:
        raise InvalidParameterError("studies", "none", "at least one DriftStudy")
    figure = require("plots", "matplotlib.figure")
    agg = require("plots", "matplotlib.backends.backend_agg")
    colors = require("plots", "matplotlib.colors")
    fig = figure.Figure(figsize=(14.0, 4.4 * len(studies)), layout="constrained")
    agg.FigureCanvasAgg(fig)
    axes = np.atleast_2d(
        fig.subplots(len(studies), 3, gridspec_kw={"width_ratios": [1.0, 1.0, 1.15]})
    )
    for row, study in zip(axes, studies, strict=True):
        a, b = study.without, study.with_rescan
        x_mm, y_mm = a.excess.x * 1e3, a.excess.y * 1e3
        tol = study.setting.tolerance * 1e6
        # the scale of the judged cells: the unsanded rim beyond them saturates
        top = max(float(np.abs(s.remaining[s.region]).max()) for s in (a, b)) * 1.1e6
        norm = colors.TwoSlopeNorm(vmin=-top, vcenter=0.0, vmax=top)
        rows, cols = np.flatnonzero(a.region.any(axis=1)), np.flatnonzero(a.region.any(axis=0))
        box_x = x_mm[[cols[0], cols[-1], cols[-1], cols[0], cols[0]]]
        box_y = y_mm[[rows[0], rows[0], rows[-1], rows[-1], rows[0]]]
        for ax, s in zip(row[:2], (a, b), strict=True):
            mesh = ax.pcolormesh(x_mm, y_mm, s.remaining * 1e6, cmap="RdBu_r", norm=norm,
                                 shading="nearest")  # fmt: skip
            ax.contour(x_mm, y_mm, s.remaining * 1e6, levels=[-tol], colors="k",
                       linewidths=0.8)  # fmt: skip
            ax.plot(box_x, box_y, color="k", lw=0.6, ls=":")
            ax.set_aspect("equal")
            ax.set_xlabel("x (mm)")
            ax.set_ylabel("y (mm)")
            ax.set_title(
                f"true/believed Preston {s.factor:g}, {s.label}:\nfiller left up to "
                f"{s.residual_max * 1e6:.0f} µm, deepest {s.deepest * 1e6:.0f} µm below",
                fontsize=9,
            )
        fig.colorbar(mesh, ax=row[1], label="true remaining (µm)", shrink=0.9, extend="both")
        ax = row[2]
        i = int(np.argmin(np.abs(a.excess.y)))
        ax.plot(x_mm, a.excess.thickness[i] * 1e6, color="0.5", label="filler as applied")
        m = b.rescan
        if m is not None and b.remaining_at_rescan is not None:
            assert b.rescan_at is not None
            ax.plot(x_mm, b.remaining_at_rescan[i] * 1e6, color="tab:green", lw=1.0,
                    label=f"true at the re-scan ({b.rescan_at:.0f} s)")  # fmt: skip
            sig = (m.sigma if m.sigma is not None else np.zeros(m.shape))[i] * 1e6
            ax.fill_between(x_mm, m.thickness[i] * 1e6 - sig, m.thickness[i] * 1e6 + sig,
                            color="tab:green", alpha=0.25, lw=0.0,
                            label="re-scan map ± sigma")  # fmt: skip
        ax.plot(x_mm, a.remaining[i] * 1e6, color="tab:red", label="end, no re-scan")
        ax.plot(x_mm, b.remaining[i] * 1e6, color="tab:blue", label="end, re-scan")
        if study.noiseless is not None:
            ax.plot(x_mm, study.noiseless.remaining[i] * 1e6, color="tab:blue", ls=":",
                    label="end, noiseless re-scan")  # fmt: skip
        if study.refitted is not None:
            ax.plot(x_mm, study.refitted.remaining[i] * 1e6, color="tab:purple",
                    label="end, re-scan, coefficient refitted")  # fmt: skip
        if study.reference is not None:
            ax.plot(x_mm, study.reference.remaining[i] * 1e6, color="0.3", ls="--", lw=0.9,
                    label="end, true coefficient")  # fmt: skip
        ax.axhline(0.0, color="k", lw=0.6)
        ax.axhline(-tol, color="k", lw=0.6, ls="--", label="tolerance")
        ax.set_xlabel("x (mm), y = 0")
        ax.set_ylabel("excess over the surface (µm)")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=3)
        ax.grid(alpha=0.3)
    tol = studies[0].setting.tolerance * 1e6
    fig.suptitle(
        f"True remaining excess at the end (tolerance {tol:.0f} µm; dashed contour: past it; "
        "dotted box: the judged cells)",
        fontsize=10,
    )
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    return out
