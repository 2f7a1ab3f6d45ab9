"""The virtual sanding station: the runtime controller and the simulator's engine, per frame.

Each :meth:`SandingStation.step` is one tick of the operator experiment of thesis ch. 5-7:

1. **Motion.** The operator's device - a stick deflection (velocity) or a pointer position
   that the sander follows - goes through the controller's
   :class:`~teleosand.control.StickMapping`, which bounds the speed and acceleration and
   brakes at the end of travel as the protocol's profile says (Figs 6.3, 7.1). The sander
   moves along the part's x axis only, as in the thesis.
2. **Force.** The :class:`~teleosand.control.TeleopController` turns the trigger, the
   sander's velocity and the curvature under it into a force command: constant force, or
   the removal law's force for the trigger's share of the maximum depth, with stationary
   detection (sec. 5.2), the force limits and the watchdog. Inputs older than the input
   timeout (a closed or hidden tab) lift the pad and stop the sander.
3. **Removal.** :func:`teleosand.sim.simulate` accumulates Preston's removal over the frame,
   the pad's path between the last tick and this one sampled at the grid spacing (so that a
   3 mm step of a 60 Hz frame leaves no ripple), the force interpolated linearly between
   the two commands. The trapezoidal weights of consecutive frames add up to the rule over
   the whole trial.

The virtual sander follows its commands exactly (no robot delay, an ideal force unit), and
the pad stays on the part: the contact model has no part edge, so the overhang of ch. 5 is
not simulated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..control import (
    ControlInputs,
    ControllerConfig,
    ForceCommand,
    Mode,
    OperatorProfile,
    StickMapping,
    TeleopController,
    TriggerScale,
)
from ..parts import Part
from ..removal import ContactCase, Preston, Sander
from ..sim import Samples, Strategy, ToolState, Trajectory, grid_axis, simulate
from ..sim.engine import Engine

__all__ = [
    "FRAME_FIELDS",
    "Frame",
    "OperatorInput",
    "SandingStation",
    "VisibleWindow",
    "surface_heights",
]

Array = NDArray[np.float64]
_FOLLOW_TAU = 0.1  # s: how fast the sander closes a small gap to the pointer
_BRAKE_MARGIN = 0.8  # of the braking rate: the discrete ticks must not overshoot the pointer


@dataclass(frozen=True, slots=True)
class OperatorInput:
    """The operator's device at one moment.

    Attributes
    ----------
    stick : float or None
        Stick deflection along the part, -1..1 (a gamepad): a velocity demand.
    target_x : float or None
        Pointer position along the part, m (the mouse): the sander follows it. Used when
        ``stick`` is None.
    trigger : float
        0 (released, the pad lifted) to 1: the share of the maximum force or depth.
    stamp : float
        Simulated time at which the input arrived, s.
    """

    stick: float | None
    target_x: float | None
    trigger: float
    stamp: float


#: The per-frame record's fields, in the order of :class:`Frame` (the storage's columns).
FRAME_FIELDS = (
    "t",
    "x",
    "y",
    "vx",
    "vy",
    "force",
    "force_requested",
    "trigger",
    "stick",
    "target_x",
    "contact_case",
    "stationary",
    "stationary_p",
    "reason",
)


@dataclass(frozen=True, slots=True)
class Frame:
    """What happened in one tick, SI units; the row of the time series.

    Attributes
    ----------
    t : float
        Simulated time at the end of the tick, s.
    x, y : float
        Pad centre on the part, m (``y`` is 0: the sander moves along x).
    vx, vy : float
        Sander velocity, m/s.
    force : float
        Force command, N (the virtual force unit applies it exactly).
    force_requested : float
        The strategy's force before the limits, N.
    trigger : float
        The trigger the controller saw, 0..1 (0 with no input).
    stick, target_x : float
        The device's stick (-1..1) or pointer (m); NaN where not given.
    contact_case : str
        ``"flat"``, ``"unconstrained"``, ``"partially_constrained"``, ``"fully_constrained"``,
        or ``""`` with the pad lifted.
    stationary : bool
        Whether the stationary detector judged the sander stationary.
    stationary_p : float
        Its filtered probability, 0..1.
    reason : str
        Why the force is what it is (:class:`~teleosand.control.CommandReason` values).
    """

    t: float
    x: float
    y: float
    vx: float
    vy: float
    force: float
    force_requested: float
    trigger: float
    stick: float
    target_x: float
    contact_case: str
    stationary: bool
    stationary_p: float
    reason: str

    def row(self) -> tuple[Any, ...]:
        """The values in the order of :data:`FRAME_FIELDS`."""
        return (
            self.t,
            self.x,
            self.y,
            self.vx,
            self.vy,
            self.force,
            self.force_requested,
            self.trigger,
            self.stick,
            self.target_x,
            self.contact_case,
            self.stationary,
            self.stationary_p,
            self.reason,
        )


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


class _Commanded(Strategy):
    """The controller's force commands at the frame's samples, as a simulator strategy."""

    def __init__(self, forces: Array) -> None:
        self._forces = forces

    def forces(self, state: ToolState, **_: Any) -> Array:
        return self._forces

    @property
    def label(self) -> str:
        return "teleoperation controller"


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
        Constant force or depth control.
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

    Examples
    --------
    >>> from teleosand.control import PROFILES
    >>> from teleosand.parts import FlatPart
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> st = SandingStation(FlatPart(0.25, 0.06), sander=pad, preston=Preston(1.362e-9),
    ...                     mode=Mode.FORCE, targets=TriggerScale(7e-6, 18.5),
    ...                     profile=PROFILES["ch7"])
    >>> for _ in range(30):
    ...     f = st.step(OperatorInput(1.0, None, 1.0, st.t))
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
        half = 0.5 * part.length - R
        self.travel = (-half, half)
        self.controller = TeleopController(
            ControllerConfig(sander, preston, targets=targets, max_input_age=input_timeout)
        )
        self._timeout = float(input_timeout)
        self._mapping = StickMapping(profile, self.travel, 0.0)
        self.x = grid_axis(part.length, self.grid)
        self.y = grid_axis(part.width, self.grid)
        self.depth = np.zeros((self.y.size, self.x.size))
        b = 0.5 * R if band is None else float(band)
        x_lo, x_hi = -0.5 * part.length + 2.0 * R, 0.5 * part.length - 2.0 * R
        self.window = VisibleWindow(
            x_lo, x_hi, -b, b, _slice(self.x, x_lo, x_hi), _slice(self.y, -b, b)
        )
        self.t = 0.0
        self.frames: list[Frame] = []
        self._mapping.update(0.0, 0.0)
        self._force = 0.0
        self._pos = 0.0
        self._vel = 0.0

    @property
    def position(self) -> float:
        """Pad centre along the part, m."""
        return self._pos

    @property
    def velocity(self) -> float:
        """Sander velocity along the part, m/s."""
        return self._vel

    def _stick_for_target(self, target: float) -> float:
        """The stick deflection that makes the sander follow a pointer at ``target`` (m).

        The demanded speed closes the gap in about ``_FOLLOW_TAU``, never faster than the
        sander can brake to rest at the pointer; the stick mapping then applies the limits.
        """
        p = self.profile
        lo, hi = self.travel
        gap = min(max(target, lo), hi) - self._pos
        brake = _BRAKE_MARGIN * min(p.max_acceleration, p.end_deceleration)
        speed = min(p.max_speed, math.sqrt(2.0 * brake * abs(gap)), abs(gap) / _FOLLOW_TAU)
        if speed <= 0.0:
            return 0.0
        return math.copysign(p.deadband + (1.0 - p.deadband) * speed / p.max_speed, gap)

    def step(self, inputs: OperatorInput | None) -> Frame:
        """Advance one frame with the latest input (None: nothing has arrived yet)."""
        t0, t1 = self.t, self.t + self.dt
        stale = inputs is None or not (t1 - inputs.stamp <= self._timeout)
        stick = target = math.nan
        demand = 0.0
        if inputs is not None and not stale:
            if inputs.stick is not None:
                stick = float(inputs.stick)
                demand = stick
            elif inputs.target_x is not None:
                target = float(inputs.target_x)
                demand = self._stick_for_target(target) if math.isfinite(target) else 0.0
        motion = self._mapping.update(t1, demand)
        x0, v0, f0 = self._pos, self._vel, self._force
        x1, v1 = motion.position, motion.velocity

        k = self.part.curvature(x1, 0.0)
        control = None
        if inputs is not None:
            control = ControlInputs(
                (v1, 0.0),
                float(k.k1),
                float(k.k2),
                (float(k.k2_direction[0]), float(k.k2_direction[1])),
                inputs.trigger,
                self.mode,
                stamp=inputs.stamp,
            )
        cmd: ForceCommand = self.controller.step(t1, control)
        f1 = cmd.force

        case = ""
        if f0 > 0.0 or f1 > 0.0:
            n = max(2, math.ceil(abs(x1 - x0) / self.grid) + 1)
            s = np.linspace(0.0, 1.0, n)
            samples = Samples(
                t0 + s * self.dt, x0 + s * (x1 - x0), np.zeros(n), v0 + s * (v1 - v0), np.zeros(n)
            )
            r = simulate(
                self.part,
                _Path(samples),
                _Commanded(f0 + s * (f1 - f0)),
                sander=self.sander,
                preston=self.preston,
                grid=self.grid,
                engine=self.engine,
            )
            self.depth += r.depth
            if f1 > 0.0:
                case = ContactCase(int(r.case[-1])).name.lower()
        self.t, self._pos, self._vel, self._force = t1, x1, v1, f1
        frame = Frame(
            t=t1,
            x=x1,
            y=0.0,
            vx=v1,
            vy=0.0,
            force=f1,
            force_requested=cmd.requested,
            trigger=0.0 if control is None else float(control.trigger),
            stick=stick,
            target_x=target,
            contact_case=case,
            stationary=cmd.stationary > self.controller.config.stationary_threshold,
            stationary_p=cmd.stationary,
            reason=cmd.reason.value,
        )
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
        """The frames as arrays, one per field of :data:`FRAME_FIELDS`."""
        columns = list(zip(*(f.row() for f in self.frames), strict=True)) or [
            () for _ in FRAME_FIELDS
        ]
        return {name: np.asarray(col) for name, col in zip(FRAME_FIELDS, columns, strict=True)}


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
