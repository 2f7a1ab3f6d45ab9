"""The offline dwell-time bound: a raster path planned from the excess map, for comparison.

The literature of thesis sec. 2.2 plans polishing from a measurement: the tool visits
positions on a path and the *dwell time* at each is chosen so that the planned removal
matches what must come off (Zhang et al. [30], a linear-algebra method; Tam et al. [31],
constrained optimisation). Here that is the bound to judge teleoperation against: with the
whole :class:`~teleosand.parts.ExcessMap` known in advance, how close can a constant-force
raster come to sanding to the surface, and in how long?

- **The path.** Rows along x at ``row_step`` across, dwell positions along each row every
  ``spacing``, over the bounding box of the filled region (excess > 0) widened by the pad's
  radius and kept where the whole pad stays on the part. The force is constant.
- **The footprint.** Column ``j`` of ``A`` is the depth removed on the map's grid per second
  of dwell at position ``j``, taken from the simulator itself: a one-second stationary dwell
  with :func:`~teleosand.sim.simulate`, its depth interpolated (bilinear) onto the map's
  grid. On a curved part each position gets its own footprint.
- **The dwell times.** ``t >= 0`` minimising ``||A t - e||`` over the known cells
  (:func:`scipy.optimize.nnls`; ``e`` the excess). ``lsq_linear`` with bounds would also cap
  each dwell time, but a cap on time is not a cap on depth; so the variant that keeps below
  ``e + tolerance`` is a *penalty*: cells where the plan removes more than that are weighted
  by ``penalty`` and the problem re-solved, until no further cells over-sand (or
  ``max_rounds``). It trades residual excess for less over-sanding.
- **The report.** Total time (dwell plus straight-line travel between the visited
  positions at the robot's top speed), residual excess RMS over the filled cells, the area
  over-sanded beyond the tolerance and the deepest over-sanding.

:func:`simulate_plan` runs a plan through the simulator as one trajectory (each dwell held,
travel at top speed between, the pad lifted or pressing), the independent check of ``A @ t``.

Examples
--------
>>> import numpy as np
>>> from teleosand.parts import ExcessMap, FlatPart
>>> from teleosand.removal import Sander
>>> x, y = np.arange(-40, 41) * 1e-3, np.arange(-15, 16) * 1e-3
>>> X, Y = np.meshgrid(x, y)
>>> e = ExcessMap(x, y, 20e-6 * np.exp(-(X**2 + Y**2) / (2 * 0.02**2)))  # a 20 um dome
>>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
>>> plan = plan_dwell(FlatPart(0.2, 0.1), e, sander=pad, preston=1.362e-9, force=10.0,
...                   spacing=0.01, row_step=0.01)
>>> plan.times.size, int((plan.times > 0).sum()), round(plan.total_time, 2)  # positions, s
(70, 22, 2.94)
>>> round(plan.residual_rms * 1e6, 2), round(plan.max_over_sanding * 1e6, 2)  # um
(0.67, 1.72)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import RegularGridInterpolator
from scipy.optimize import nnls

from ..checks import at_least, positive
from ..errors import FieldError, InvalidParameterError
from ..extras import require
from ..parts import ExcessMap, Part
from ..removal import Preston, Sander
from ..sim import ConstantForce, GivenForces, Recorded, SimulationResult, simulate

__all__ = ["DwellPlan", "footprints", "plan_dwell", "plot_dwell", "raster", "simulate_plan"]

Array = NDArray[np.float64]


def raster(
    part: Part, excess: ExcessMap, pad_radius: float, spacing: float, row_step: float
) -> Array:
    """Dwell positions of a raster over the filled region, in visiting order.

    Parameters
    ----------
    part : Part
        The part; every position keeps a pad of ``pad_radius`` on it.
    excess : ExcessMap
        The excess; the region is the bounding box of its cells with excess > 0, widened
        by ``pad_radius`` on each side.
    pad_radius : float
        The pad's radius, m.
    spacing : float
        Distance between positions along a row, m.
    row_step : float
        Distance between rows (across, along y), m.

    Returns
    -------
    ndarray
        Positions ``(n, 2)``, m: rows along x at increasing y, alternate rows reversed
        (a boustrophedon).

    Examples
    --------
    >>> import numpy as np
    >>> from teleosand.parts import ExcessMap, FlatPart
    >>> x, y = np.linspace(-0.02, 0.02, 5), np.linspace(-0.01, 0.01, 3)
    >>> raster(FlatPart(0.2, 0.1), ExcessMap(x, y, np.ones((3, 5)) * 1e-6), 0.01, 0.02, 0.02)
    array([[-0.03, -0.02],
           [-0.01, -0.02],
           [ 0.01, -0.02],
           [ 0.03, -0.02],
           [ 0.03,  0.  ],
           [ 0.01,  0.  ],
           [-0.01,  0.  ],
           [-0.03,  0.  ],
           [-0.03,  0.02],
           [-0.01,  0.02],
           [ 0.01,  0.02],
           [ 0.03,  0.02]])
    """
    r = positive("pad_radius", pad_radius, "m")
    dx, dy = positive("spacing", spacing, "m"), positive("row_step", row_step, "m")
    filled = excess.known & (np.nan_to_num(excess.thickness) > 0.0)
    if not filled.any():
        raise InvalidParameterError("excess", "no cell with excess > 0", "a map with filler")
    rows, cols = np.nonzero(filled)
    lo_x, hi_x = excess.x[cols].min() - r, excess.x[cols].max() + r
    lo_y, hi_y = excess.y[rows].min() - r, excess.y[rows].max() + r

    def axis(lo: float, hi: float, step: float) -> Array:
        n = int(np.floor((hi - lo) / step + 1e-9))
        return np.asarray(0.5 * (lo + hi) + (np.arange(n + 1) - 0.5 * n) * step, dtype=np.float64)

    out: list[tuple[float, float]] = []
    for i, yc in enumerate(axis(lo_y, hi_y, dy)):
        xs = axis(lo_x, hi_x, dx)
        xs = xs[part.contains(xs, np.full(xs.size, yc), margin=r)]
        out.extend((float(xc), float(yc)) for xc in (xs[::-1] if i % 2 else xs))
    if not out:
        raise InvalidParameterError(
            "excess", "a filled region the pad cannot reach", "filler where the pad fits"
        )
    return np.asarray(np.round(np.array(out, dtype=np.float64), 12), dtype=np.float64)


def _on_map(result: SimulationResult, excess: ExcessMap) -> Array:
    f = RegularGridInterpolator(
        (result.y, result.x), result.depth, bounds_error=False, fill_value=0.0
    )
    Y, X = np.meshgrid(excess.y, excess.x, indexing="ij")
    return np.asarray(f(np.stack([Y.ravel(), X.ravel()], axis=1)), dtype=np.float64)


def footprints(
    part: Part,
    excess: ExcessMap,
    positions: Array,
    *,
    sander: Sander,
    preston: Preston | float,
    force: float,
) -> Array:
    """The footprint matrix: depth on the map's grid per second of dwell at each position.

    Parameters
    ----------
    part : Part
    excess : ExcessMap
        Its grid is the rows' grid; its spacing (the finer of x and y) the simulator's.
    positions : ndarray
        Pad-centre positions ``(n, 2)``, m.
    sander : Sander
    preston : Preston or float
        Preston coefficient, m s^2/kg.
    force : float
        The constant force, N.

    Returns
    -------
    ndarray
        ``A``, shape ``(excess.x.size * excess.y.size, n)``, m/s: row ``i * x.size + k`` is
        the cell ``(y[i], x[k])``.

    Notes
    -----
    Each column is :func:`~teleosand.sim.simulate` of a one-second stationary dwell (three
    samples, trapezoidal weights 0.25, 0.5 and 0.25 s), interpolated onto the map.
    """
    grid = min(excess.spacing)
    cols = []
    for xc, yc in np.asarray(positions, dtype=np.float64):
        path = Recorded([0.0, 0.5, 1.0], [xc] * 3, [yc] * 3, name="dwell")
        r = simulate(part, path, ConstantForce(force), sander=sander, preston=preston, grid=grid)
        cols.append(_on_map(r, excess))
    return np.stack(cols, axis=1)


@dataclass(frozen=True, eq=False)
class DwellPlan:
    """A planned raster: positions, dwell times and how well they sand to the surface.

    Attributes
    ----------
    positions : ndarray
        Pad-centre positions ``(n, 2)``, m, in visiting order.
    times : ndarray
        Dwell time at each, s, ``>= 0``.
    removal : ndarray
        Planned removal ``A @ times`` on the map's grid, m, shape of the map.
    excess : ExcessMap
    force : float
        The constant force, N.
    max_speed : float
        Travel speed between positions, m/s.
    tolerance : float
        Removal beyond ``excess + tolerance`` counts as over-sanding, m.
    method : str
        ``"nnls"`` or ``"penalty"``.
    """

    positions: Array
    times: Array
    removal: Array
    excess: ExcessMap
    force: float
    max_speed: float
    tolerance: float
    method: str

    def __post_init__(self) -> None:
        if self.positions.shape != (self.times.size, 2):
            raise FieldError("positions", self.positions.shape, f"({self.times.size}, 2)")
        if (self.times < 0.0).any():
            raise FieldError("times", float(self.times.min()), ">= 0 s")
        if self.removal.shape != self.excess.shape:
            raise FieldError("removal", self.removal.shape, f"the map's {self.excess.shape}")

    @property
    def visited(self) -> Array:
        """The positions with a dwell time > 0, in visiting order, m."""
        return self.positions[self.times > 0.0]

    @property
    def travel_time(self) -> float:
        """Straight-line travel between the visited positions at ``max_speed``, s."""
        p = self.visited
        return float(np.hypot(*np.diff(p, axis=0).T).sum() / self.max_speed) if p.size else 0.0

    @property
    def total_time(self) -> float:
        """Dwell plus travel, s."""
        return float(self.times.sum()) + self.travel_time

    @property
    def residual(self) -> Array:
        """Excess less planned removal, m (NaN where unknown)."""
        return np.asarray(self.excess.thickness - self.removal, dtype=np.float64)

    @property
    def residual_rms(self) -> float:
        """RMS of the residual over the filled cells (excess > 0), m."""
        filled = self.excess.known & (np.nan_to_num(self.excess.thickness) > 0.0)
        return float(np.sqrt(np.mean(self.residual[filled] ** 2)))

    @property
    def over_sanded(self) -> NDArray[np.bool_]:
        """Known cells removed deeper than ``excess + tolerance``."""
        return np.asarray(self.excess.known & (-np.nan_to_num(self.residual) > self.tolerance))

    @property
    def over_sanded_area(self) -> float:
        """Area of the over-sanded cells, m^2."""
        dx, dy = self.excess.spacing
        return float(self.over_sanded.sum()) * dx * dy

    @property
    def max_over_sanding(self) -> float:
        """Deepest removal below the nominal surface (removal less excess, >= 0), m."""
        known = self.excess.known
        return float(max(0.0, (-self.residual[known]).max())) if known.any() else 0.0


def _solve(a: Array, b: Array) -> Array:
    t, _ = nnls(a, b, maxiter=50 * a.shape[1])
    return np.asarray(t, dtype=np.float64)


def plan_dwell(
    part: Part,
    excess: ExcessMap,
    *,
    sander: Sander,
    preston: Preston | float,
    force: float,
    spacing: float,
    row_step: float,
    max_force: float = 60.0,
    max_speed: float = 0.3,
    tolerance: float = 2e-6,
    penalty: float | None = None,
    max_rounds: int = 20,
) -> DwellPlan:
    """Dwell times for a constant-force raster so that the removal matches the excess.

    Parameters
    ----------
    part : Part
    excess : ExcessMap
    sander : Sander
    preston : Preston or float
        Preston coefficient, m s^2/kg.
    force : float
        The constant force, N, ``<= max_force``; the simulator refuses one that compresses
        the pad beyond its model's bound.
    spacing, row_step : float
        Between positions along a row, and between rows, m (:func:`raster`).
    max_force : float
        Largest force of the force unit, N.
    max_speed : float
        The robot's top speed, for the travel between positions, m/s.
    tolerance : float
        Removal allowed beyond the excess before it counts as over-sanding, m.
    penalty : float, optional
        None: plain NNLS. A weight (> 1): cells over-sanded beyond ``tolerance`` are weighted
        by it against the others, their target lowered to ``excess + tolerance / 2``, and the
        problem re-solved until no new cells over-sand or ``max_rounds`` pass.
    max_rounds : int
        Re-solutions of the penalty variant, >= 1.

    Returns
    -------
    DwellPlan
    """
    f = positive("force", force, "N")
    if f > positive("max_force", max_force, "N"):
        raise InvalidParameterError("force", f, f"<= max_force = {max_force:g} N")
    tol = float(at_least("tolerance", tolerance, "m", 0.0, strict=False))
    speed = positive("max_speed", max_speed, "m/s")
    if penalty is not None and positive("penalty", penalty, "") <= 1.0:
        raise InvalidParameterError("penalty", penalty, "> 1 (a weight), or None")
    if int(max_rounds) < 1:
        raise InvalidParameterError("max_rounds", max_rounds, ">= 1")
    positions = raster(part, excess, sander.pad_radius, spacing, row_step)
    a_all = footprints(part, excess, positions, sander=sander, preston=preston, force=f)
    known = excess.known.ravel()
    # a position whose pad misses every known cell cannot help: its time stays 0. Its column
    # holds zeros or round-off (1e-19 m/s); NNLS would give such a column 1e12 s.
    peak = np.abs(a_all[known]).max(axis=0)
    useful = peak > 1e-9 * peak.max()
    a, e = a_all[known][:, useful], excess.thickness.ravel()[known]
    t = _solve(a, e)
    if penalty is not None:
        weighted = np.zeros(e.size, dtype=bool)
        for _ in range(int(max_rounds)):
            over = (a @ t - e > tol) & ~weighted
            if not over.any():
                break
            weighted |= over
            w = np.where(weighted, float(penalty), 1.0)
            target = np.where(weighted, e + 0.5 * tol, e)
            t = _solve(a * w[:, None], target * w)
    times = np.zeros(positions.shape[0])
    times[useful] = t
    removal = (a_all @ times).reshape(excess.shape)
    return DwellPlan(
        positions, times, removal, excess, f, speed, tol, "nnls" if penalty is None else "penalty"
    )


def simulate_plan(
    part: Part,
    plan: DwellPlan,
    *,
    sander: Sander,
    preston: Preston | float,
    lifted: bool = True,
) -> Array:
    """The plan's path run through the simulator, its removal on the map's grid.

    Each visited position is held for its dwell time at the plan's force, and the pad
    travels in a straight line at ``plan.max_speed`` to the next.

    Parameters
    ----------
    part : Part
    plan : DwellPlan
    sander : Sander
    preston : Preston or float
        Preston coefficient, m s^2/kg.
    lifted : bool
        True (the default): the pad is off the part while it travels (zero force from 1 us
        after a dwell to 1 us before the next), so the removal is the dwells' alone and
        equals ``plan.removal`` but for those microseconds. False: it keeps pressing while
        it travels, and the trapezoidal weights give each held sample half of each adjacent
        travel time on top of its dwell: what the plan leaves out if the pad stays down.

    Returns
    -------
    ndarray
        Simulated removal on the map's grid, m. Dwells shorter than 1 ns are left out.
    """
    keep = plan.times > 1e-9
    p, dwell = plan.positions[keep], plan.times[keep]
    if dwell.size == 0:
        return np.zeros(plan.excess.shape)
    gap = 1e-6 if lifted else 0.0
    t: list[float] = []
    xs: list[float] = []
    ys: list[float] = []
    force: list[float] = []
    now = 0.0
    for k, ((xc, yc), d) in enumerate(zip(p, dwell, strict=True)):
        if k:
            leg = float(np.hypot(xc - xs[-1], yc - ys[-1])) / plan.max_speed
            if lifted:
                t += [now + gap, now + gap + leg]
                xs += [xs[-1], float(xc)]
                ys += [ys[-1], float(yc)]
                force += [0.0, 0.0]
                now += 2.0 * gap
            now += leg
        t += [now, now + float(d)]
        xs += [float(xc)] * 2
        ys += [float(yc)] * 2
        force += [plan.force] * 2
        now += float(d)
    r = simulate(
        part,
        Recorded(t, xs, ys, name="dwell plan"),
        GivenForces(np.array(force), name=f"dwell plan at {plan.force:g} N"),
        sander=sander,
        preston=preston,
        grid=min(plan.excess.spacing),
    )
    return _on_map(r, plan.excess).reshape(plan.excess.shape)


def plot_dwell(plan: DwellPlan, path: str | Path, title: str = "") -> Path:
    """Excess, planned removal and residual (excess less removal), um, one panel each.

    The excess panel marks the visited positions (those with a dwell time > 0); red on the
    residual is removal below the nominal surface.
    """
    figure = require("plots", "matplotlib.figure")
    agg = require("plots", "matplotlib.backends.backend_agg")
    e = plan.excess
    extent = (e.x[0] * 1e3, e.x[-1] * 1e3, e.y[0] * 1e3, e.y[-1] * 1e3)
    fig = figure.Figure(figsize=(7.0, 7.0), layout="constrained")
    axes = fig.subplots(3, 1)
    top = float(np.nanmax(e.thickness)) * 1e6
    panels = (
        ("excess", e.thickness, "viridis", (0.0, top)),
        (f"planned removal ({plan.method}, {plan.total_time:.0f} s)", plan.removal, "viridis",
         (0.0, top)),
        (f"residual, RMS {plan.residual_rms * 1e6:.2f} um over the filler", plan.residual,
         "RdBu", None),
    )  # fmt: skip
    for ax, (label, values, cmap, lim) in zip(axes, panels, strict=True):
        v = values * 1e6
        if lim is None:
            m = float(np.nanmax(np.abs(v))) or 1.0
            lim = (-m, m)
        image = ax.imshow(
            v, origin="lower", extent=extent, aspect="equal", cmap=cmap, vmin=lim[0], vmax=lim[1]
        )
        ax.set_title(label, fontsize=9)
        ax.set_ylabel("y (mm)")
        fig.colorbar(image, ax=ax, label="um", shrink=0.9)
    axes[0].plot(*(plan.visited * 1e3).T, ".", color="w", markeredgecolor="k",
                 markeredgewidth=0.3, markersize=4, label="dwell positions")  # fmt: skip
    axes[0].set_xlim(extent[0], extent[1])
    axes[0].set_ylim(extent[2], extent[3])
    axes[0].legend(loc="upper right", fontsize=7, framealpha=0.8)
    axes[-1].set_xlabel("x (mm)")
    if title:
        fig.suptitle(title, fontsize=10)
    out = Path(path)
    agg.FigureCanvasAgg(fig).print_png(str(out))
    return out
