"""The virtual sanding station: the teleoperation loop with an ideal plant, frame by frame.

A :class:`SandingStation` is a :class:`~teleosand.teleop.TeleopLoop` whose devices are ideal -
a robot that is exactly where its commands put it (:class:`~teleosand.devices.IdealRobot`)
and a force unit that presses with its command at once (:class:`~teleosand.devices.
SimForceUnit` without lag, minimum force or noise) - and whose operator is whatever feeds
it the device's latest reading (:class:`~teleosand.teleop.operators.FedOperator`: the
browser page of :mod:`teleosand.virtual`, a scripted participant). Each
:meth:`SandingStation.step` is one tick of the operator experiment of thesis ch. 5-7:

1. **Motion.** The operator's device - a stick deflection (velocity) or a pointer position
   that the sander follows - goes through the controller's
   :class:`~teleosand.control.StickMapping`, which bounds the speed and acceleration and
   brakes at the end of travel as the protocol's profile says (Figs 6.3, 7.1). The sander
   moves along the part's x axis only, as in the thesis. The loop commands the motion first
   (``motion_first``), so the controller sees the motion of this frame.
2. **Force.** The :class:`~teleosand.control.TeleopController` turns the trigger, the
   sander's velocity and the curvature under it into a force command: constant force, or
   the removal law's force for the trigger's share of the maximum depth, with stationary
   detection (sec. 5.2), the force limits and the watchdog; to the surface, the depth that
   remains of the part's filler under the pad. Inputs older than the input
   timeout (a closed or hidden tab) lift the pad and stop the sander.
3. **Removal.** :func:`teleosand.sim.simulate` accumulates Preston's removal over the frame,
   the pad's path between the last tick and this one sampled at the grid spacing (so that a
   3 mm step of a 60 Hz frame leaves no ripple), the force interpolated linearly between
   the two commands. The trapezoidal weights of consecutive frames add up to the rule over
   the whole trial.

Every frame is one row of the loop's log (:class:`~teleosand.teleop.loop.Frame`), its
contact case that of the simulated removal. The sander's travel ends where ``max_overhang`` of
the pad's diameter hangs over the part's ends (0 by default: the pad stays on the part; ch. 5
lets 30 % hang over): there the contact is cut by the end, in the controller's law and in the
simulated removal (:mod:`teleosand.removal.overhang`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..control import (
    ControllerConfig,
    Mode,
    MotionCueDetector,
    OperatorProfile,
    StickMapping,
    SurfaceTarget,
    TeleopController,
    TriggerScale,
)
from ..devices.simulated import IdealRobot, SimClock, SimForceUnit
from ..errors import FieldError
from ..parts import ExcessMap, Part
from ..removal import Preston, Sander
from ..sim import GivenForces, Samples, Trajectory, grid_axis, simulate
from ..sim.engine import Engine
from .loop import Frame, TeleopLog, TeleopLoop
from .operators import DeviceInput, FedOperator, StickMotion
from .run import part_curvature

__all__ = [
    "SandingStation",
    "VisibleWindow",
    "surface_heights",
]

Array = NDArray[np.float64]
_CASE = TeleopLog.COLUMNS.index("contact_case")


@dataclass(frozen=True, slots=True)
class VisibleWindow:
    """The part's region where the operator sees the removal (thesis ch. 7, Fig. 7.2).

    The part length less one pad diameter at each end, and a band across the part around
    the sander's track; the RMS variation of the centre section is taken over the same
    x-range.

    Attributes
    ----------
    x_min, x_max, y_min, y_max : float
        m.
    cols, rows : slice
        Its grid columns and rows in the station's depth map.
    """

    x_min: float
    x_max: float
    y_min: float
    y_max: float
    cols: slice
    rows: slice


class _Path(Trajectory):
    """The pad's path within one frame, handed to the simulator as a trajectory."""

    def __init__(self, samples: Samples) -> None:
        self._samples = samples

    def samples(self) -> Samples:
        return self._samples

    @property
    def label(self) -> str:
        return "operator frame"


def _slice(axis: Array, lo: float, hi: float) -> slice:
    tol = 1e-9
    inside = np.flatnonzero((axis >= lo - tol) & (axis <= hi + tol))
    return slice(int(inside[0]), int(inside[-1]) + 1)


class SandingStation:
    """A virtual sander over a part, stepped one frame at a time.

    Parameters
    ----------
    part : Part
    sander : Sander
    preston : Preston
    mode : Mode
        Constant force, depth control, or to the surface (with ``excess``).
    targets : TriggerScale
        Full-trigger force and depth.
    profile : OperatorProfile
        Speed and acceleration limits of the motion.
    frame_rate : float
        Ticks per simulated second, Hz.
    grid : float
        Spacing of the removal grid, m.
    input_timeout : float
        Inputs older than this (s) are stale: the pad lifts and the sander brakes to a stop.
    band : float, optional
        Half-height of the visible window across the part, m; half a pad radius by default.
    engine : {"fast", "window", "reference"}
        The simulator's engine; all give the same depth map.
    max_overhang : float
        Share of the pad's diameter, 0 to 1, that hangs over the part's ends at the ends of
        travel (0: the pad stays on the part).
    excess : ExcessMap, optional
        Filler over the part's nominal surface, on the station's grid (:attr:`x`, :attr:`y`:
        :func:`~teleosand.parts.filler.filled_excess` of the part's size at ``grid``); needed
        by ``Mode.SURFACE``, whose controller sands it to the surface, and shown as what
        :attr:`remaining` in every mode.
    tolerance : float
        How far below the nominal surface the to-surface controller may go, m (``>= 0``).

    Attributes
    ----------
    loop : TeleopLoop
        The loop: its controller, its ideal robot and force unit, its operator.
    frames : list of Frame
        Every frame so far.

    Examples
    --------
    >>> from teleosand.control import PROFILES
    >>> from teleosand.parts import FlatPart
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> st = SandingStation(FlatPart(0.25, 0.06), sander=pad, preston=Preston(1.362e-9),
    ...                     mode=Mode.FORCE, targets=TriggerScale(7e-6, 18.5),
    ...                     profile=PROFILES["ch7"])
    >>> from teleosand.teleop.operators import DeviceInput
    >>> for _ in range(30):
    ...     f = st.step(DeviceInput(1.0, None, 1.0, st.t))
    >>> round(f.t, 3), round(f.vx, 3), f.reason, f.contact_case  # 0.12 m/s^2 for 0.5 s
    (0.5, 0.06, 'constant-force', 'flat')
    """

    def __init__(
        self,
        part: Part,
        *,
        sander: Sander,
        preston: Preston,
        mode: Mode,
        targets: TriggerScale,
        profile: OperatorProfile,
        frame_rate: float = 60.0,
        grid: float = 0.5e-3,
        input_timeout: float = 0.25,
        band: float | None = None,
        engine: Engine = "fast",
        max_overhang: float = 0.0,
        excess: ExcessMap | None = None,
        tolerance: float = 0.0,
    ) -> None:
        self.part = part
        self.sander = sander
        self.preston = preston
        self.mode = mode
        self.profile = profile
        self.grid = float(grid)
        self.engine: Engine = engine
        self.dt = 1.0 / float(frame_rate)
        R = sander.pad_radius
        self.max_overhang = float(max_overhang)
        half = 0.5 * part.length - R * (1.0 - 2.0 * self.max_overhang)
        self.travel = (-half, half)
        self.clock = SimClock()
        self.robot = IdealRobot(bounds=(self.travel, (-math.inf, math.inf)))
        self.force_unit = SimForceUnit(self.clock, bandwidth=None, min_force=0.0)
        self.operator = FedOperator(mode, profile, self.travel, lambda: self.robot.position[0])
        mapping = StickMapping(profile, self.travel, 0.0)
        mapping.update(0.0, 0.0)  # the commanded path starts at rest at t = 0
        config = ControllerConfig(
            sander,
            preston,
            targets=targets,
            max_input_age=input_timeout,
            # The ideal robot has no delay, so nothing ahead is known: the commanded rest must
            # have lasted look_ahead, during which depth control's force falls with the speed.
            # Three of the station's 60 Hz frames of exactly zero command is no reversal.
            cues=MotionCueDetector(command_lead=0.0, look_ahead=0.05),
        )
        if self.max_overhang > 0.0:  # the travel ends there; the controller lifts beyond
            config = dataclasses.replace(config, max_overhang=self.max_overhang)
        self.x = grid_axis(part.length, self.grid)
        self.y = grid_axis(part.width, self.grid)
        self.excess = self._checked_excess(excess, mode)
        if self.excess is not None:
            target = SurfaceTarget(self.excess, tolerance)
            config = dataclasses.replace(config, surface=target)
        self.loop = TeleopLoop(
            TeleopController(config),
            self.robot,
            self.force_unit,
            self.operator,
            StickMotion(mapping),
            part_curvature(part),
            log_limit=1,  # the station keeps its frames
            motion_first=True,
            part=part,
        )
        self.depth = np.zeros((self.y.size, self.x.size))
        b = 0.5 * R if band is None else float(band)
        x_lo, x_hi = -0.5 * part.length + 2.0 * R, 0.5 * part.length - 2.0 * R
        self.window = VisibleWindow(
            x_lo, x_hi, -b, b, _slice(self.x, x_lo, x_hi), _slice(self.y, -b, b)
        )
        self.t = 0.0
        self.frames: list[Frame] = []
        self._force = 0.0

    def _checked_excess(self, excess: ExcessMap | None, mode: Mode) -> ExcessMap | None:
        """The excess map, checked against the station's grid and mode."""
        if excess is None:
            if mode is Mode.SURFACE:
                raise FieldError(
                    "excess", "None", "an ExcessMap of the part's filler with Mode.SURFACE"
                )
            return None
        if not isinstance(excess, ExcessMap):
            raise FieldError("excess", repr(excess), "a teleosand.parts.ExcessMap")
        same = (
            excess.x.shape == self.x.shape
            and excess.y.shape == self.y.shape
            and np.allclose(excess.x, self.x, rtol=0.0, atol=1e-9)
            and np.allclose(excess.y, self.y, rtol=0.0, atol=1e-9)
        )
        if not same:
            raise FieldError(
                "excess",
                f"a grid of {excess.x.size} x {excess.y.size} points",
                f"the station's grid of {self.x.size} x {self.y.size} points at {self.grid} m "
                "(filled_excess(part.length, part.width, patches, grid))",
            )
        return ExcessMap(self.x, self.y, excess.thickness, sigma=excess.sigma, source=excess.source)

    @property
    def remaining(self) -> Array | None:
        """The filler that remains on the part, m, on the station's grid: the excess less
        the removal so far (negative below the nominal surface, NaN where the map is
        unknown); None without an excess map. This is the part as it is; the controller's
        own estimate is :meth:`TeleopController.remaining`."""
        if self.excess is None:
            return None
        return np.asarray(self.excess.thickness - self.depth)

    @property
    def controller(self) -> TeleopController:
        """The loop's controller."""
        return self.loop.controller

    @property
    def position(self) -> float:
        """Pad centre along the part, m."""
        return self.robot.position[0]

    @property
    def velocity(self) -> float:
        """Sander velocity along the part, m/s."""
        return self.robot.velocity[0]

    def step(self, inputs: DeviceInput | None) -> Frame:
        """Advance one frame with the latest input (None: nothing has arrived yet)."""
        t0, t1 = self.t, self.t + self.dt
        x0, v0, f0 = self.position, self.velocity, self._force
        self.operator.feed(inputs)
        self.clock.set(t1)
        self.loop.tick(t1)
        x1, v1 = self.position, self.velocity
        f1 = self.force_unit.force_on_part

        case = math.nan  # the simulated contact's code in the log; none with the pad lifted
        if f0 > 0.0 or f1 > 0.0:
            n = max(2, math.ceil(abs(x1 - x0) / self.grid) + 1)
            s = np.linspace(0.0, 1.0, n)
            samples = Samples(
                t0 + s * self.dt, x0 + s * (x1 - x0), np.zeros(n), v0 + s * (v1 - v0), np.zeros(n)
            )
            r = simulate(
                self.part,
                _Path(samples),
                GivenForces(f0 + s * (f1 - f0), "teleoperation controller"),
                sander=self.sander,
                preston=self.preston,
                grid=self.grid,
                engine=self.engine,
                max_overhang=self.max_overhang,
            )
            self.depth += r.depth
            if f1 > 0.0:
                case = float(r.case[-1])
        self.t, self._force = t1, f1
        # The loop knows the law's contact case only; the simulator knows the pad's.
        log = self.loop.log.rows
        row = log[-1]
        log[-1] = (*row[:_CASE], case, *row[_CASE + 1 :])
        frame = Frame.from_row(log[-1])
        self.frames.append(frame)
        return frame

    def window_depth(self, stride: int = 1) -> Array:
        """Depth in the visible window, every ``stride``-th grid point, m; rows along y."""
        w = self.window
        return np.asarray(self.depth[w.rows, w.cols][::stride, ::stride])

    @property
    def centreline(self) -> Array:
        """Depth along y = 0, m."""
        return np.asarray(self.depth[int(np.argmin(np.abs(self.y)))])

    def series(self) -> dict[str, NDArray[Any]]:
        """The frames as arrays, one per column of :attr:`TeleopLog.COLUMNS`."""
        columns = list(zip(*(f.row() for f in self.frames), strict=True)) or [
            () for _ in TeleopLog.COLUMNS
        ]
        return {name: np.asarray(col) for name, col in zip(TeleopLog.COLUMNS, columns, strict=True)}


def surface_heights(part: Part, x: Array, y: Array) -> Array:
    """Height of the part's surface (m) at the grid ``x`` by ``y``, for drawing it.

    The normal curvatures along x and y, ``k_n = k1 (d . e1)^2 + k2 (d . e2)^2``, are
    integrated twice along x, and across the part as a parabola; convex parts bulge up, and
    the height is 0 at the centre. Twist between the axes is not drawn.

    Examples
    --------
    >>> from teleosand.parts import ConstantCurvaturePart
    >>> z = surface_heights(ConstantCurvaturePart(0.25, 0.06, 2.0, 1.0),
    ...                     np.array([-0.1, 0.0, 0.1]), np.array([0.0, 0.03]))
    >>> (z * 1e3).round(3).tolist()  # mm: -(2 x^2 + y^2) / 2
    [[-10.0, 0.0, -10.0], [-10.45, -0.45, -10.45]]
    """
    xs = np.asarray(x, dtype=np.float64)
    ys = np.asarray(y, dtype=np.float64)
    fine = np.linspace(float(xs.min()), float(xs.max()), max(201, 4 * xs.size))
    c = part.curvature(fine, np.zeros_like(fine))
    e2 = c.k2_direction
    kx = c.k1 * e2[:, 1] ** 2 + c.k2 * e2[:, 0] ** 2
    ky = c.k1 * e2[:, 0] ** 2 + c.k2 * e2[:, 1] ** 2
    # z'' = -kx with z(0) = z'(0) = 0: integrate twice, then pin both at the centre.
    dx = np.diff(fine)
    i0 = int(np.argmin(np.abs(fine)))
    slope = np.concatenate([[0.0], np.cumsum(0.5 * (kx[1:] + kx[:-1]) * dx)])
    slope -= slope[i0]
    height = np.concatenate([[0.0], np.cumsum(0.5 * (slope[1:] + slope[:-1]) * dx)])
    height -= height[i0]
    along = -np.interp(xs, fine, height)
    across = np.interp(xs, fine, ky)
    return np.asarray(along[None, :] - 0.5 * across[None, :] * ys[:, None] ** 2) + 0.0
