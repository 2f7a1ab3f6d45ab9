"""The removal simulator: Preston's law accumulated over a grid on the part.

At every sample of a trajectory the pad presses on the part with the force the strategy
chose (after the actuation's non-idealities); the contact model of :mod:`teleosand.removal`
turns that force into the pad's offset and its pressure field, the very functions the law
uses, and every grid point under the pad deepens at Preston's rate (thesis eq. 3.1)::

    dh/dt = k_p * p(x, y) * v_abrasive

Grid offsets from the pad centre are turned into the principal frame of the part under the
pad centre, so any contact case and any heading are simulated; the local quadric of the pad
centre stands for the surface under the whole pad (thesis eq. 3.17).

Engines: ``"reference"`` evaluates the pressure over the whole grid at every sample with
:func:`~teleosand.removal.pressure_field` - the straightforward method, kept to check the
others; ``"window"`` does the same on the pad's bounding box only; ``"fast"`` (the default)
visits only the points under the pad in compiled code. All three give the same depth map to
the last bit (pad-varying speed models run ``"window"`` when ``"fast"`` is asked for).

Any other :class:`~teleosand.removal.Tool` (``simulate(..., tool=...)``): the pressure
``s * max(0, d - q)`` over the pad's own shape, held at its orientation on the part, times the
abrasive speed of its kind (``omega r`` per point for a rotary tool, constant over the pad for
a palm sander or a belt, whose speed depends on each sample's angle to the travel); the
offsets come from :mod:`teleosand.removal.tool_contact`. The compiled engine and the
straightforward one agree there to rounding (the quadric is written in the pad frame in one,
in the principal frame in the other).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import ClassVar, Literal, TypeVar

import numpy as np
from numpy.typing import NDArray

from ..checks import curvature_pair, non_negative, positive
from ..errors import FieldError, InvalidParameterError, ModelValidityError
from ..parts import Part
from ..removal import (
    BeltMotion,
    ContactCase,
    OrbitalMotion,
    OrbitSpeed,
    PadRotationSpeed,
    Preston,
    RectangularPad,
    Sander,
    SpeedModel,
    Tool,
    ToolLaw,
    WearModel,
    _accumulate,
    _overhang,
    paper_history,
    pressure_field,
)
from ..removal import _tool_kernels as _tk
from ..removal.tool import RotaryMotion
from ..removal.tool_contact import offsets_for_forces, pad_geometry
from ..removal.wear import PaperHistory, check_used
from .actuation import Actuation
from .strategy import Strategy, ToolState, angle_groups
from .trajectory import Samples, Trajectory

__all__ = [
    "Engine",
    "SimulationResult",
    "check_on_part",
    "check_tool_on_part",
    "grid_axis",
    "pad_axis",
    "simulate",
    "tool_label",
]

Array = NDArray[np.float64]
Engine = Literal["fast", "window", "reference"]
ProgressCallback = Callable[[int, int], None]

_P = TypeVar("_P", "_Plan", "_ToolPlan")
_CHUNK = 256  # samples per compiled call, so that progress can be reported


def grid_axis(extent: float, spacing: float) -> Array:
    """Grid coordinates (m) across ``extent`` (m): symmetric, odd in number, 0 included.

    Examples
    --------
    >>> grid_axis(0.06, 0.025).round(4).tolist()
    [-0.025, 0.0, 0.025]
    """
    half = math.floor(0.5 * extent / spacing + 1e-9)
    return np.arange(-half, half + 1, dtype=np.float64) * spacing


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Depth removed over a part, and what the pad did, sample by sample.

    Attributes
    ----------
    x, y : ndarray
        Grid coordinates on the part, m; ``depth[i, j]`` is at ``(x[j], y[i])``.
    depth : ndarray
        Depth of material removed, m, shape ``(len(y), len(x))``.
    t : ndarray
        Sample times, s.
    pad_x, pad_y : ndarray
        Pad-centre position, m.
    speed : ndarray
        Travel speed, m/s.
    heading : ndarray
        Angle between travel and the ``k2`` principal direction, rad: folded into
        [0, pi/2] for a round orbital pad, whose removal is the same either way along a line;
        the true angle from the k2 direction to the travel, in [-pi, pi), for other tools.
    k1, k2 : ndarray
        Principal curvatures under the pad centre, 1/m.
    force_command : ndarray
        The strategy's force, N.
    force : ndarray
        The force on the part, N (the command after the actuation's non-idealities).
    offset : ndarray
        Pad compression at its centre, m.
    case : ndarray
        :class:`~teleosand.removal.ContactCase` values, int8.
    spacing : float
        Grid spacing, m.
    pad_radius : float
        The pad's radius, m; for a rectangular pad half its extent along the part's x axis.
    info : dict
        Descriptions of the part, trajectory, strategy, actuation, speed model and engine.
    efficiency : ndarray or None
        With a wear model: the sheet's mean removal efficiency over each sample, 0 to 1
        (:mod:`teleosand.removal.wear`); None without one.
    paper_used : float or None
        With a wear model: the sheet's state after the last sample (m^3 removed, or s of
        sanding), to continue a session with (``simulate(..., paper_used=r.paper_used)``);
        None without one.
    """

    x: Array
    y: Array
    depth: Array
    t: Array
    pad_x: Array
    pad_y: Array
    speed: Array
    heading: Array
    k1: Array
    k2: Array
    force_command: Array
    force: Array
    offset: Array
    case: NDArray[np.int8]
    spacing: float
    pad_radius: float
    info: Mapping[str, str] = field(default_factory=dict)
    efficiency: Array | None = None
    paper_used: float | None = None

    #: Names of the array attributes, in the order :meth:`save` writes them.
    ARRAYS: ClassVar[tuple[str, ...]] = (
        "x",
        "y",
        "depth",
        "t",
        "pad_x",
        "pad_y",
        "speed",
        "heading",
        "k1",
        "k2",
        "force_command",
        "force",
        "offset",
        "case",
    )

    @property
    def centreline(self) -> Array:
        """Depth along ``y = 0`` (or the row nearest it), m."""
        return np.asarray(self.depth[int(np.argmin(np.abs(self.y)))])

    @property
    def cases_visited(self) -> tuple[ContactCase, ...]:
        """The contact cases met along the trajectory, in the order of ContactCase."""
        return tuple(ContactCase(int(c)) for c in np.unique(self.case))

    def mean_depth_profile(self) -> Array:
        """Mean depth across the part at each ``x``, over the points where removal happened, m.

        The grid's counterpart of the average depth over the removal width (eq. 3.5) that
        depth control holds (thesis Figs 4.10, 4.18, 4.25); 0 where nothing was removed.
        """
        removed = self.depth > 0.0
        count = removed.sum(axis=0)
        total = np.where(removed, self.depth, 0.0).sum(axis=0)
        return np.asarray(np.where(count > 0, total / np.maximum(count, 1), 0.0))

    def save(self, path: str | Path) -> None:
        """Write the result to a compressed ``.npz`` file."""
        arrays = {name: getattr(self, name) for name in self.ARRAYS}
        meta: dict[str, object] = {
            "spacing": self.spacing,
            "pad_radius": self.pad_radius,
            "info": dict(self.info),
        }
        if self.efficiency is not None:
            arrays["efficiency"] = self.efficiency
            meta["paper_used"] = self.paper_used
        np.savez_compressed(Path(path), meta=np.array(json.dumps(meta)), **arrays)

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """Read a result written by :meth:`save`."""
        with np.load(Path(path), allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            arrays = {name: np.array(data[name]) for name in cls.ARRAYS}
            worn = np.array(data["efficiency"]) if "efficiency" in data else None
        used = meta.get("paper_used")
        return cls(
            **arrays,
            spacing=float(meta["spacing"]),
            pad_radius=float(meta["pad_radius"]),
            info={str(k): str(v) for k, v in meta["info"].items()},
            efficiency=worn,
            paper_used=None if used is None else float(used),
        )


def _headings(samples: Samples, k2_dir: Array) -> Array:
    """Angle between travel and the k2 axis, folded into [0, pi/2]; pi/2 where at rest."""
    along = np.abs(samples.vx * k2_dir[:, 0] + samples.vy * k2_dir[:, 1])
    across = np.abs(-samples.vx * k2_dir[:, 1] + samples.vy * k2_dir[:, 0])
    moving = (along > 0.0) | (across > 0.0)
    return np.where(moving, np.arctan2(across, along), 0.5 * math.pi)


def check_on_part(
    part: Part, samples: Samples, pad_radius: float, max_overhang: float = 0.0
) -> None:
    """Raise :class:`FieldError` naming ``trajectory`` if the pad leaves the part.

    ``max_overhang`` is the share of the pad's diameter (0 to 1) that may hang over the
    part's ends; across the part the whole pad must stay on it.
    """
    inside = part.contains(samples.x, samples.y, margin=pad_radius, overhang=max_overhang)
    if not inside.all():
        k = int(np.argmin(inside))
        over = f" with {max_overhang:.0%} of it over the ends" if max_overhang > 0.0 else ""
        reach = pad_radius * (1.0 - 2.0 * max_overhang)
        raise FieldError(
            "trajectory",
            f"pad centre at ({samples.x[k] * 1e3:.6g}, {samples.y[k] * 1e3:.6g}) mm "
            f"at t = {samples.t[k]:.6g} s",
            f"a path that keeps the {2e3 * pad_radius:g} mm pad on the "
            f"{part.length * 1e3:g} x {part.width * 1e3:g} mm part{over}"
            + _reach(part, reach, pad_radius, 2.0 * pad_radius, 2.0 * pad_radius),
        )


def _reach(part: Part, hx: float, hy: float, along: float, across: float) -> str:
    """Where the pad centre may go on ``part`` with the pad's half-extents ``hx``, ``hy`` (m)
    kept on it, or, if it fits nowhere, why: the pad's ``along`` x or ``across`` y (m) is
    larger than the part."""
    too = []
    if hx > 0.5 * part.length:
        too.append(
            f"longer than the part along x ({along * 1e3:.6g} mm > {part.length * 1e3:g} mm)"
        )
    if hy > 0.5 * part.width:
        too.append(
            f"wider than the part across y ({across * 1e3:.6g} mm > {part.width * 1e3:g} mm)"
        )
    if too:
        return f"; none does: the pad is {' and '.join(too)}; use a larger part or a smaller pad"
    return (
        f" (|x| <= {(0.5 * part.length - hx) * 1e3:.6g} mm, "
        f"|y| <= {(0.5 * part.width - hy) * 1e3:.6g} mm)"
    )


def _edge_angles(samples: Samples, k2_dir: Array, heading: Array) -> Array:
    """Angle from the k2 direction to the outward normal of the nearer end, rad, in the
    frame in which :func:`_headings` folded travel into [0, pi/2] (the contact is symmetric
    about both principal axes, so the same reflections leave the cut contact unchanged)."""
    normal_x = np.where(samples.x < 0.0, -1.0, 1.0)  # the end's normal is (+-1, 0)
    along = samples.vx * k2_dir[:, 0] + samples.vy * k2_dir[:, 1]
    across = -samples.vx * k2_dir[:, 1] + samples.vy * k2_dir[:, 0]
    moving = (along != 0.0) | (across != 0.0)
    sign_along = np.where((along < 0.0) & moving, -1.0, 1.0)
    sign_across = np.where((across < 0.0) & moving, -1.0, 1.0)
    n_along = sign_along * normal_x * k2_dir[:, 0]
    n_across = sign_across * (-normal_x * k2_dir[:, 1])
    return np.asarray(np.arctan2(n_across, n_along))


def _contact_bounds(
    offset: Array, k1: Array, k2: Array, k2_dir: Array, box_x: float, box_y: float
) -> tuple[Array, Array]:
    """Half-extents along x and y (m) of a box around each sample's contact region.

    The pad's box (half-extents ``box_x``, ``box_y``) bounds every contact; an unconstrained
    contact is the smaller ellipse ``k2 u^2 + k1 w^2 <= 2 d`` in the principal frame, whose
    box is tighter.
    """
    half_x = np.full(offset.shape, box_x)
    half_y = np.full(offset.shape, box_y)
    convex = (k2 > 0.0) & (offset > 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        a_u = np.where(convex, np.sqrt(2.0 * offset / np.where(convex, k2, 1.0)), box_x)
        a_w = np.where(convex, np.sqrt(2.0 * offset / np.where(convex, k1, 1.0)), box_x)
    ex, ey = k2_dir[:, 0], k2_dir[:, 1]
    ellipse_x = np.hypot(a_u * ex, a_w * ey)
    ellipse_y = np.hypot(a_u * ey, a_w * ex)
    # 1e-9 relative slack: the box must hold every point the exact test admits.
    half_x = np.where(convex, np.minimum(half_x, ellipse_x * (1.0 + 1e-9)), half_x)
    half_y = np.where(convex, np.minimum(half_y, ellipse_y * (1.0 + 1e-9)), half_y)
    return half_x, half_y


def simulate(
    part: Part,
    trajectory: Trajectory,
    strategy: Strategy,
    *,
    sander: Sander | None = None,
    tool: Tool | None = None,
    preston: Preston | float,
    speed_model: SpeedModel | None = None,
    grid: float = 0.25e-3,
    actuation: Actuation | None = None,
    engine: Engine = "fast",
    centreline_only: bool = False,
    progress: ProgressCallback | None = None,
    info: Mapping[str, str] | None = None,
    max_overhang: float = 0.0,
    wear: WearModel | None = None,
    paper_used: float = 0.0,
) -> SimulationResult:
    """Simulate sanding ``part`` along ``trajectory`` with forces chosen by ``strategy``.

    Parameters
    ----------
    part : Part
    trajectory : Trajectory
        The pad centre's path; its sample times are the simulator's time steps. The whole
        pad must stay on the part.
    strategy : Strategy
    sander : Sander, optional
        The round random-orbital sander of the thesis (give this or ``tool``).
    tool : Tool, optional
        Any tool (:class:`~teleosand.removal.Tool`): round or rectangular pad, orbital, rotary
        or belt. A rectangular pad's ``angle`` is read here as its orientation **on the
        part**: the angle from the part's x axis to the pad's length axis, rad,
        counter-clockwise seen from the tool; the tool holds it while it moves, so each
        sample's angle to its own travel (the law's ``angle``) follows from the direction of
        travel. A round orbital tool runs exactly as its :class:`Sander` (with the speed model
        of its motion).
    preston : Preston or float
        Preston coefficient, m s^2/kg.
    speed_model : SpeedModel, optional
        Mean abrasive speed of ``sander``; the thesis's ``OrbitSpeed()`` by default. A model
        that varies over the pad (``PadRotationSpeed``) is applied point by point. A tool's
        kind gives its own speed: ``c r^n`` with ``n = 1`` for a rotary tool (``omega r``
        from the pad centre), the orbit's speed for an orbital palm sander and
        ``|v_b b + v_l t|`` for a belt, constant over the pad.
    grid : float
        Grid spacing, m (0.25 mm by default; Table 4.1 needs <= 0.25 mm).
    actuation : Actuation, optional
        Force-unit and robot non-idealities; ideal by default.
    engine : {"fast", "window", "reference"}
        How the removal is accumulated; every engine gives the same result.
    centreline_only : bool
        Simulate only the grid row ``y = 0`` (its values are those of the full grid's row).
    progress : callable, optional
        Called as ``progress(samples_done, samples_total)`` while accumulating.
    info : mapping, optional
        Extra descriptions stored in the result.
    max_overhang : float
        Share of the pad's diameter, 0 to 1, that may hang over the part's ends
        (``x = +-length / 2``); 0 (the default) keeps the whole pad on the part. The thesis's
        ch. 5 allows 0.3. Round orbital pads only. Over an end the contact is cut by it
        (:mod:`teleosand.removal.overhang`): the force presses on the part of the pad that is
        on the part, whose offset for the force rises, and nothing beyond the end is sanded.
    wear : VolumeWear or TimeWear, optional
        The sheet dulls as it sands (:mod:`teleosand.removal.wear`): each sample's removal
        is scaled by the sheet's mean efficiency over it, the state integrated exactly over
        the samples from the volume a fresh sheet would remove, ``k_p F v w`` (``w`` the
        sample's quadrature weight). None (the default): a fresh sheet throughout, the
        removal of a simulation without wear to the last bit. Needs an abrasive speed
        constant over the pad (not ``PadRotationSpeed``, not a rotary tool).
    paper_used : float
        The sheet's state before the first sample (m^3 removed for :class:`VolumeWear`, s of
        sanding for :class:`TimeWear`): a session continues with the last result's
        ``paper_used``.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ModelValidityError
        Where a force on the part (after the actuation) compresses the pad beyond
        ``sander.max_compression``, the bound of the linear-elastic pad model: the removal
        there would be outside the model, so the whole run is refused, naming the first such
        sample and its time. (Depth control asks the law with ``beyond_model="flag"`` so that
        this check, which sees the actuated force, is the one that speaks.)

    Examples
    --------
    >>> from teleosand.parts import FlatPart
    >>> from teleosand.sim import ConstantForce, Sinusoid
    >>> pad = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
    >>> r = simulate(FlatPart(0.3, 0.09), Sinusoid(0.104, 4.0, 1, 200.0), ConstantForce(40.0),
    ...              sander=pad, preston=1.362e-9, grid=1e-3)
    >>> r.depth.shape, round(float(r.depth.max()) * 1e6, 2)  # um
    ((91, 301), 26.6)

    Any tool; a rectangular pad's ``angle`` is its orientation on the part:

    >>> from teleosand.removal import BeltMotion, RectangularPad, Tool
    >>> belt = Tool(RectangularPad(0.15, 0.075, angle=0.0), BeltMotion(5.0), 672e3, 0.009)
    >>> r = simulate(FlatPart(0.4, 0.1), Sinusoid(0.12, 4.0, 1, 200.0), ConstantForce(20.0),
    ...              tool=belt, preston=1.362e-9, grid=1e-3)
    >>> r.info["tool"], round(float(r.depth.max()) * 1e6, 2)  # um
    ('belt 5 m/s, 150 x 75 mm pad at 0 deg', 28.15)

    A fresh sheet that wears to 40 % with 1 cm^3 removed, and the volume it removed, cm^3:

    >>> from teleosand.removal import VolumeWear
    >>> r = simulate(FlatPart(0.3, 0.09), Sinusoid(0.104, 4.0, 1, 200.0), ConstantForce(40.0),
    ...              sander=pad, preston=1.362e-9, grid=1e-3, wear=VolumeWear(0.4, 1e-6))
    >>> round(float(r.efficiency[0]), 3), round(float(r.efficiency[-1]), 3)
    (1.0, 0.833)
    >>> round(r.paper_used * 1e6, 4), round(float(r.depth.sum()) * 1e-6 * 1e6, 4)
    (0.326, 0.3256)
    """
    spacing = positive("grid", grid, "m")
    if engine not in ("fast", "window", "reference"):
        raise FieldError("engine", engine, "'fast', 'window' or 'reference'")
    kp = preston.coefficient if isinstance(preston, Preston) else Preston(preston).coefficient
    act = Actuation() if actuation is None else actuation
    overhang = float(non_negative("max_overhang", max_overhang, ""))
    if overhang >= 1.0:
        raise FieldError("max_overhang", overhang, ">= 0 and < 1 (a share of the pad diameter)")
    if (sander is None) == (tool is None):
        raise FieldError("tool", "both" if tool else "neither", "a sander or a tool, not both")
    if tool is not None:
        if not isinstance(tool, Tool):
            raise FieldError("tool", repr(tool), "a teleosand.removal.Tool")
        if speed_model is not None:
            raise FieldError(
                "speed_model", type(speed_model).__name__, "none with a tool (its kind says)"
            )
        if tool.is_round_orbital:
            assert isinstance(tool.kind, OrbitalMotion)
            sander, speed_model = tool.as_sander(), tool.kind.speed_model
        else:
            return _simulate_tool(
                part, trajectory, strategy, tool, kp, spacing, act, engine, centreline_only,
                progress, info, overhang, wear, paper_used,
            )  # fmt: skip
    assert sander is not None
    model = OrbitSpeed() if speed_model is None else speed_model
    if wear is not None and isinstance(model, PadRotationSpeed):
        raise FieldError(
            "wear", wear.label, "none with a speed model that varies over the pad "
            "(PadRotationSpeed): the sheet's volume rate needs an abrasive speed constant "
            "over it",
        )  # fmt: skip
    plan = _plan(part, trajectory, strategy, sander, kp, model, act, overhang)
    plan, history = _worn(plan, wear, paper_used)

    x = grid_axis(part.length, spacing)
    y = np.zeros(1) if centreline_only else grid_axis(part.width, spacing)
    depth = np.zeros((y.size, x.size))
    radial = model if isinstance(model, PadRotationSpeed) else None
    chosen: Engine = "window" if (radial is not None and engine == "fast") else engine
    if chosen == "fast":
        _accumulate_fast(depth, x, y, spacing, plan, sander, progress)
    else:
        _accumulate_numpy(depth, x, y, plan, sander, radial, chosen == "window", progress)

    meta = {
        "part": part.label,
        "trajectory": trajectory.label,
        "strategy": strategy.label,
        "actuation": act.label,
        "speed_model": type(model).__name__,
        "tool": tool_label(Tool.from_sander(sander)) if tool is None else tool_label(tool),
        "engine": chosen,
        **(info or {}),
    }
    return _result(plan, x, y, depth, spacing, sander.pad_radius, meta, history)


def _worn(plan: _P, wear: WearModel | None, used: float) -> tuple[_P, PaperHistory | None]:
    """The plan with each sample's removal scaled by the sheet's mean efficiency over it,
    and the sheet's history; the plan itself without a wear model."""
    if wear is None:
        if used != 0.0:
            raise FieldError("paper_used", used, "0 without a wear model (give wear= with it)")
        return plan, None
    try:
        start = check_used(wear, used)
    except InvalidParameterError as err:
        raise FieldError(err.name, err.value, err.allowed) from None
    # coef * force is the volume a fresh sheet removes in the sample (the pressure
    # integrates to the force over the contact), m^3
    history = paper_history(wear, plan.coef * plan.force, plan.samples.weights(), start)
    return replace(plan, coef=np.ascontiguousarray(plan.coef * history.efficiency)), history


@dataclass(frozen=True, slots=True)
class _Plan:
    """Everything about each sample but the grid: where the pad is and how it presses."""

    samples: Samples
    k1: Array
    k2: Array
    k2_dir: Array  # (n, 2) unit vectors
    heading: Array
    command: Array
    force: Array
    offset: Array  # pad compression at its centre, m
    case: NDArray[np.int8]
    coef: Array  # k_p * abrasive speed * quadrature weight: depth per unit pressure, m/Pa
    half_x: Array  # half-extents of a box around the contact region, m
    half_y: Array


def _plan(
    part: Part,
    trajectory: Trajectory,
    strategy: Strategy,
    sander: Sander,
    kp: float,
    model: SpeedModel,
    act: Actuation,
    max_overhang: float,
) -> _Plan:
    R = sander.pad_radius
    samples = trajectory.samples()
    check_on_part(part, samples, R, max_overhang)
    k1, k2, k2_dir = _curvatures(part, samples)
    heading = _headings(samples, k2_dir)

    edge = np.ascontiguousarray(part.end_distance(samples.x), dtype=np.float64)
    # samples whose pad reaches over an end (with the slack of Part.contains, so that a path
    # that keeps the pad on the part exactly keeps the uncut contact)
    over = edge < R - 1e-9 * max(part.length, part.width)
    edge_angle = np.ascontiguousarray(_edge_angles(samples, k2_dir, heading))
    if over.any():
        state = ToolState(samples.speed, k1, k2, heading, edge, edge_angle)
    else:
        state = ToolState(samples.speed, k1, k2, heading)
    command = np.asarray(
        strategy.forces(state, sander=sander, preston=Preston(kp), speed_model=model),
        dtype=np.float64,
    )
    force = _force_on_part(act, samples, command)
    offset, case = _accumulate.contacts_for_forces(force, k1, k2, R, sander.stiffness)
    compression = offset - np.minimum(k2, 0.0) * (R * R / 2.0)
    if over.any():
        # the pressure redistributes over the part of the pad left on the part
        cut_offset, cut_case, cut_comp = _overhang.offsets_for_forces(
            force[over], k1[over], k2[over], R, sander.stiffness, edge_angle[over], edge[over]
        )
        offset[over], case[over], compression[over] = cut_offset, cut_case, cut_comp
    _refuse_beyond_model(samples, force, compression, sander.max_compression)

    if isinstance(model, PadRotationSpeed):
        abrasive = np.ones(force.shape)  # applied point by point, by radius
    else:
        abrasive = np.broadcast_to(np.asarray(model.mean_speed(sander, samples.speed)), force.shape)
    coef = np.ascontiguousarray(kp * abrasive * samples.weights())
    half_x, half_y = _contact_bounds(offset, k1, k2, k2_dir, R, R)
    return _Plan(
        samples, k1, k2, k2_dir, heading, command, force, offset, case, coef, half_x, half_y
    )


def _curvatures(part: Part, samples: Samples) -> tuple[Array, Array, Array]:
    """(k1, k2, k2 direction) under each sample's pad centre, contiguous float arrays."""
    curv = part.curvature(samples.x, samples.y)
    try:
        # The law's own normalisation (a curvature below 1e-9 1/m is zero), so that the
        # contact, the pressure and the strategies all see the curvatures the law sees.
        c1, c2 = curvature_pair(curv.k1, curv.k2)
    except InvalidParameterError as err:  # a Part subclass broke its contract
        raise FieldError("part", f"{err.name} = {err.value!r}", err.allowed) from None
    k1 = np.ascontiguousarray(np.broadcast_to(c1, samples.t.shape), dtype=np.float64)
    k2 = np.ascontiguousarray(np.broadcast_to(c2, samples.t.shape), dtype=np.float64)
    return k1, k2, np.ascontiguousarray(curv.k2_direction, dtype=np.float64)


def _force_on_part(act: Actuation, samples: Samples, command: Array) -> Array:
    """The strategy's commands after the actuation; a non-finite or negative force names
    the strategy."""
    force = act.apply(samples.t, command)
    bad = ~np.isfinite(force) | (force < 0.0)
    if bad.any():
        k = int(np.argmax(bad))
        raise FieldError(
            "strategy",
            f"force {force[k]!r} N at t = {samples.t[k]:.6g} s",
            "a strategy whose forces are finite and >= 0 N",
        )
    return force


def _refuse_beyond_model(samples: Samples, force: Array, compression: Array, limit: float) -> None:
    """Raise :class:`ModelValidityError` at the first sample compressed beyond ``limit`` (m)."""
    beyond = compression > limit * (1.0 + 1e-9)
    if beyond.any():
        k = int(np.argmax(beyond))
        raise ModelValidityError(
            f"strategy force at sample {k} (t = {samples.t[k]:.6g} s)",
            float(force[k]),
            compression=float(compression[k]),
            limit=limit,
        )


def _result(
    plan: _Plan | _ToolPlan, x: Array, y: Array, depth: Array, spacing: float,
    pad_radius: float, meta: Mapping[str, str], history: PaperHistory | None,
) -> SimulationResult:  # fmt: skip
    s = plan.samples
    return SimulationResult(
        x=x,
        y=y,
        depth=depth,
        t=s.t,
        pad_x=s.x,
        pad_y=s.y,
        speed=s.speed,
        heading=plan.heading,
        k1=plan.k1,
        k2=plan.k2,
        force_command=plan.command,
        force=plan.force,
        offset=plan.offset,
        case=plan.case,
        spacing=spacing,
        pad_radius=pad_radius,
        info=meta,
        efficiency=None if history is None else history.efficiency,
        paper_used=None if history is None else history.end,
    )


def _accumulate_fast(
    depth: Array,
    x: Array,
    y: Array,
    spacing: float,
    plan: _Plan,
    sander: Sander,
    progress: ProgressCallback | None,
) -> None:
    """The compiled engine, in chunks of samples so that progress can be reported."""
    s = plan.samples
    e2x = np.ascontiguousarray(plan.k2_dir[:, 0])
    e2y = np.ascontiguousarray(plan.k2_dir[:, 1])
    active = plan.force > 0.0  # no force, no pressure anywhere: nothing to add
    R2 = sander.pad_radius**2  # as pressure_field writes it, so the rim test is the same
    n = s.t.size
    for start in range(0, n, _CHUNK):
        stop = min(start + _CHUNK, n)
        _accumulate.accumulate(
            depth, x, y, spacing, s.x, s.y, e2x, e2y, plan.k1, plan.k2, plan.offset,
            plan.coef, plan.half_x, plan.half_y, active, R2, sander.stiffness, start, stop,
        )  # fmt: skip
        if progress is not None:
            progress(stop, n)


def _accumulate_numpy(
    depth: Array,
    x: Array,
    y: Array,
    plan: _Plan,
    sander: Sander,
    radial: PadRotationSpeed | None,
    windowed: bool,
    progress: ProgressCallback | None,
) -> None:
    """The straightforward engine: ``pressure_field`` over the grid (or the pad's box) at
    every sample, added in time order; kept as the yardstick of the fast one."""
    s = plan.samples
    n = s.t.size
    every = (slice(None), slice(None))
    for k in range(n):
        if plan.force[k] > 0.0:
            rows, cols = every
            if windowed:
                rows = _span(y, s.y[k], plan.half_y[k])
                cols = _span(x, s.x[k], plan.half_x[k])
            dx = x[cols][None, :] - s.x[k]
            dy = y[rows][:, None] - s.y[k]
            ax, ay = plan.k2_dir[k]
            u = ax * dx + ay * dy  # along the k2 principal direction
            w = -ay * dx + ax * dy  # along the k1 principal direction
            p = pressure_field(u, w, plan.k1[k], plan.k2[k], plan.offset[k], sander=sander)
            if radial is not None:
                p = p * radial.speed_at_radius(sander, np.sqrt(u * u + w * w))
            depth[rows, cols] += plan.coef[k] * p
        if progress is not None and ((k + 1) % _CHUNK == 0 or k + 1 == n):
            progress(k + 1, n)


def _span(axis: Array, centre: float, half: float) -> slice:
    """Index slice of a uniform ``axis`` covering ``centre +- half``, one spare each side."""
    if axis.size == 1:
        return slice(0, 1)
    spacing = float(axis[1] - axis[0])
    i0 = math.floor((centre - half - axis[0]) / spacing) - 1
    i1 = math.ceil((centre + half - axis[0]) / spacing) + 1
    return slice(max(i0, 0), min(i1, axis.size - 1) + 1)


# --- any tool --------------------------------------------------------------------------


def tool_label(tool: Tool) -> str:
    """A short description of a tool for tables and titles.

    Examples
    --------
    >>> from teleosand.removal import BeltMotion, RectangularPad
    >>> tool_label(Tool(RectangularPad(0.15, 0.075), BeltMotion(5.0), 672e3, 0.009))
    'belt 5 m/s, 150 x 75 mm pad at 0 deg'
    """
    shape, kind = tool.shape, tool.kind
    if isinstance(shape, RectangularPad):
        pad = (
            f"{shape.length * 1e3:g} x {shape.width * 1e3:g} mm pad at "
            f"{math.degrees(shape.angle):g} deg"
        )
    else:
        pad = f"{2e3 * shape.radius:g} mm round pad"
    if isinstance(kind, OrbitalMotion):
        spin = f", pad turning {kind.pad_speed:g} rad/s" if kind.pad_speed > 0.0 else ""
        what = f"orbital E = {kind.eccentricity * 1e3:g} mm, {kind.orbital_speed:g} rad/s{spin}"
    elif isinstance(kind, BeltMotion):
        what = f"belt {kind.belt_speed:g} m/s"
    else:
        what = f"rotary {kind.spindle_speed:g} rad/s"
    return f"{what}, {pad}"


def pad_axis(tool: Tool) -> tuple[float, float]:
    """Unit vector of the pad's length axis in the part frame (``(1, 0)`` for a round pad):
    the rectangular pad's ``angle`` read as its orientation on the part, exact along the
    part's axes."""
    angle = tool.shape.angle if isinstance(tool.shape, RectangularPad) else 0.0
    c, s = math.cos(angle), math.sin(angle)
    return (0.0 if abs(c) < 1e-15 else c, 0.0 if abs(s) < 1e-15 else s)


def _footprint(tool: Tool) -> tuple[float, float]:
    """Half-extents (m) along the part's x and y of the box around the pad."""
    shape = tool.shape
    if not isinstance(shape, RectangularPad):
        return shape.radius, shape.radius
    ux, uy = pad_axis(tool)
    a, b = 0.5 * shape.length, 0.5 * shape.width
    return a * abs(ux) + b * abs(uy), a * abs(uy) + b * abs(ux)


def check_tool_on_part(part: Part, samples: Samples, tool: Tool) -> None:
    """Raise :class:`FieldError` naming ``trajectory`` if the tool's pad leaves the part.

    The pad is held at its orientation on the part (see :func:`simulate`); its whole
    footprint must stay on the part at every sample.
    """
    if not isinstance(tool.shape, RectangularPad):
        check_on_part(part, samples, tool.shape.radius)
        return
    hx, hy = _footprint(tool)
    tol = 1e-9 * max(part.length, part.width)  # as Part.contains forgives
    inside = (np.abs(samples.x) + hx <= 0.5 * part.length + tol) & (
        np.abs(samples.y) + hy <= 0.5 * part.width + tol
    )
    if not inside.all():
        k = int(np.argmin(inside))
        raise FieldError(
            "trajectory",
            f"pad centre at ({samples.x[k] * 1e3:.6g}, {samples.y[k] * 1e3:.6g}) mm "
            f"at t = {samples.t[k]:.6g} s",
            f"a path that keeps the {2e3 * hx:.6g} x {2e3 * hy:.6g} mm footprint of the pad "
            f"on the {part.length * 1e3:g} x {part.width * 1e3:g} mm part"
            + _reach(part, hx, hy, 2.0 * hx, 2.0 * hy),
        )


def _wrap(angle: Array) -> Array:
    """Angles into [-pi, pi), rad."""
    return np.asarray(np.mod(angle + math.pi, 2.0 * math.pi) - math.pi)


def tool_angles(samples: Samples, k2_dir: Array, tool: Tool) -> tuple[Array, Array]:
    """Each sample's (heading, alpha), rad: the angle from the k2 direction to the travel and
    from the travel to the pad's length axis (the law's angles), unfolded.

    A sample at rest travels, by convention, along the k1 direction (heading pi/2).
    """
    theta2 = np.arctan2(k2_dir[:, 1], k2_dir[:, 0])
    moving = (samples.vx != 0.0) | (samples.vy != 0.0)
    travel = np.where(moving, np.arctan2(samples.vy, samples.vx), theta2 + 0.5 * math.pi)
    ux, uy = pad_axis(tool)
    return _wrap(travel - theta2), _wrap(math.atan2(uy, ux) - travel)


@dataclass(frozen=True, slots=True)
class _ToolPlan:
    samples: Samples
    k1: Array
    k2: Array
    k2_dir: Array
    heading: Array
    alpha: Array
    command: Array
    force: Array
    offset: Array
    case: NDArray[np.int8]
    coef: Array  # k_p * c * quadrature weight, m/Pa (times m^-n for a rotary tool)
    quad: tuple[Array, Array, Array]  # (A, B, C) of the part in the pad frame, 1/m
    half_x: Array
    half_y: Array


def _tool_plan(
    part: Part, trajectory: Trajectory, strategy: Strategy, tool: Tool, kp: float,
    act: Actuation,
) -> _ToolPlan:  # fmt: skip
    samples = trajectory.samples()
    check_tool_on_part(part, samples, tool)
    k1, k2, k2_dir = _curvatures(part, samples)
    heading, alpha = tool_angles(samples, k2_dir, tool)
    state = ToolState(samples.speed, k1, k2, heading, pad_angle=alpha)
    command = np.asarray(
        strategy.forces(state, sander=None, preston=Preston(kp), speed_model=None, tool=tool),
        dtype=np.float64,
    )
    force = _force_on_part(act, samples, command)
    pad = pad_geometry(tool)
    offset, compression, case = offsets_for_forces(force, k1, k2, heading, alpha, pad)
    _refuse_beyond_model(samples, force, compression, tool.max_compression)
    factor = np.empty(force.shape)
    for law_tool, group in angle_groups(alpha, tool):
        factor[group] = ToolLaw(law_tool, kp).speed_factor(samples.speed[group])
    coef = np.ascontiguousarray(kp * factor * samples.weights())
    beta = heading + alpha  # from the k2 direction to the pad's length axis
    qa, qb, qc = np.empty(force.shape), np.empty(force.shape), np.empty(force.shape)
    for k in range(force.size):
        qa[k], qb[k], qc[k] = _tk.quadric(float(k1[k]), float(k2[k]), float(beta[k]))
    box_x, box_y = _footprint(tool)
    half_x, half_y = _contact_bounds(offset, k1, k2, k2_dir, box_x, box_y)
    return _ToolPlan(
        samples, k1, k2, k2_dir, heading, alpha, command, force, offset, case, coef,
        (qa, qb, qc), half_x, half_y,
    )  # fmt: skip


def _simulate_tool(
    part: Part, trajectory: Trajectory, strategy: Strategy, tool: Tool, kp: float,
    spacing: float, act: Actuation, engine: Engine, centreline_only: bool,
    progress: ProgressCallback | None, info: Mapping[str, str] | None, overhang: float,
    wear: WearModel | None, paper_used: float,
) -> SimulationResult:  # fmt: skip
    if overhang > 0.0:
        raise FieldError(
            "max_overhang", overhang, "0 for this tool (the cut contact over an end is "
            "modelled for round orbital pads only)",
        )  # fmt: skip
    if wear is not None and isinstance(tool.kind, RotaryMotion):
        raise FieldError(
            "wear", wear.label, "none with a rotary tool: the sheet's volume rate needs an "
            "abrasive speed constant over the pad (an orbital or belt tool)",
        )  # fmt: skip
    plan = _tool_plan(part, trajectory, strategy, tool, kp, act)
    plan, history = _worn(plan, wear, paper_used)
    x = grid_axis(part.length, spacing)
    y = np.zeros(1) if centreline_only else grid_axis(part.width, spacing)
    depth = np.zeros((y.size, x.size))
    if engine == "fast":
        _accumulate_tool_fast(depth, x, y, spacing, plan, tool, progress)
    else:
        _accumulate_tool_numpy(depth, x, y, plan, tool, engine == "window", progress)
    meta = {
        "part": part.label,
        "trajectory": trajectory.label,
        "strategy": strategy.label,
        "actuation": act.label,
        "speed_model": type(tool.kind).__name__,
        "tool": tool_label(tool),
        "engine": engine,
        **(info or {}),
    }
    return _result(plan, x, y, depth, spacing, _footprint(tool)[0], meta, history)


def _accumulate_tool_fast(
    depth: Array, x: Array, y: Array, spacing: float, plan: _ToolPlan, tool: Tool,
    progress: ProgressCallback | None,
) -> None:  # fmt: skip
    """The compiled engine for any tool, in chunks of samples so that progress is reported."""
    s = plan.samples
    pad = pad_geometry(tool)
    ux, uy = pad_axis(tool)
    active = plan.force > 0.0
    qa, qb, qc = plan.quad
    n = s.t.size
    for start in range(0, n, _CHUNK):
        stop = min(start + _CHUNK, n)
        _accumulate.accumulate_tool(
            depth, x, y, spacing, s.x, s.y, qa, qb, qc, plan.offset, plan.coef, plan.half_x,
            plan.half_y, active, ux, uy, pad.a, pad.b, pad.shape == _tk.RECT, pad.power,
            pad.stiffness, start, stop,
        )  # fmt: skip
        if progress is not None:
            progress(stop, n)


def _accumulate_tool_numpy(
    depth: Array, x: Array, y: Array, plan: _ToolPlan, tool: Tool, windowed: bool,
    progress: ProgressCallback | None,
) -> None:  # fmt: skip
    """The straightforward engine for any tool: at every sample the pressure
    ``s * max(0, d - q)`` over the whole grid (or the pad's box), ``q`` written in the
    principal frame, kept on the pad's shape, times the abrasive speed's ``r^n``; kept as
    the yardstick of the compiled engine."""
    s = plan.samples
    pad = pad_geometry(tool)
    ux, uy = pad_axis(tool)
    n = s.t.size
    every = (slice(None), slice(None))
    for k in range(n):
        if plan.force[k] > 0.0:
            rows, cols = every
            if windowed:
                rows = _span(y, s.y[k], plan.half_y[k])
                cols = _span(x, s.x[k], plan.half_x[k])
            dx = x[cols][None, :] - s.x[k]
            dy = y[rows][:, None] - s.y[k]
            u = ux * dx + uy * dy  # along the pad's length axis
            v = -uy * dx + ux * dy  # across it
            if pad.shape == _tk.RECT:
                on_pad = (np.abs(u) <= pad.a) & (np.abs(v) <= pad.b)
            else:
                on_pad = u * u + v * v <= pad.a * pad.a
            ex, ey = plan.k2_dir[k]
            along_k2 = ex * dx + ey * dy
            along_k1 = -ey * dx + ex * dy
            q = 0.5 * (plan.k2[k] * along_k2**2 + plan.k1[k] * along_k1**2)
            p = pad.stiffness * np.maximum(plan.offset[k] - q, 0.0)
            if pad.power == 1:
                p = p * np.sqrt(u * u + v * v)
            depth[rows, cols] += np.where(on_pad, plan.coef[k] * p, 0.0)
        if progress is not None and ((k + 1) % _CHUNK == 0 or k + 1 == n):
            progress(k + 1, n)
