"""The whole teleoperation loop in simulation, and the material it removes.

:func:`run_teleop_sim` runs a :class:`~teleosand.hardware.loop.TeleopLoop` against the
simulated force unit and robot on a simulated clock, and hands the robot's true path and
the force on the part to :func:`teleosand.sim.simulate` for the removal map: the simulator's
grid accumulation, not a second integrator.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..control import CommandReason, ControllerConfig, Mode, StickMapping, TeleopController
from ..removal import Preston, Sander, SpeedModel
from ..sim import Part, Recorded, SimulationResult, Strategy, ToolState, simulate
from .loop import REASONS, LocalCurvature, Motion, OperatorSource, TeleopLoop
from .sim import SimClock, SimForceUnit, SimRobot

__all__ = [
    "PLANTS",
    "Plant",
    "RecordedForces",
    "TeleopRun",
    "part_curvature",
    "plot_teleop",
    "removal_map",
    "run_teleop_sim",
    "sinusoid_motion",
    "stroke_script",
]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Plant:
    """The simulated hardware's non-idealities.

    Parameters
    ----------
    force_bandwidth : float or None
        Force unit bandwidth, Hz; None for an ideal unit.
    delay : float
        Robot command delay, s.
    min_force : float
        Force unit's minimum force, N.
    force_noise : float
        Force ripple, N (standard deviation).
    velocity_noise : float
        Robot velocity measurement noise per axis, m/s (standard deviation).
    seed : int
    name : str
    """

    force_bandwidth: float | None = 6.0
    delay: float = 0.25
    min_force: float = 0.0
    force_noise: float = 0.0
    velocity_noise: float = 0.0
    seed: int = 0
    name: str = ""


#: Plants of the closed-loop study: each non-ideality alone, then all of them.
PLANTS: dict[str, Plant] = {
    "ideal": Plant(None, 0.0, name="ideal"),
    "lag": Plant(6.0, 0.0, name="6 Hz lag"),
    "delay": Plant(None, 0.25, name="250 ms delay"),
    "lag+delay": Plant(6.0, 0.25, name="6 Hz lag + 250 ms delay"),
    "full": Plant(6.0, 0.25, 2.0, 0.2, 5e-4, name="lag + delay + 2 N min + noise"),
}


def part_curvature(part: Part) -> Callable[[float, float], LocalCurvature]:
    """A :class:`~teleosand.sim.Part` as the loop's curvature source."""

    def at(x: float, y: float) -> LocalCurvature:
        c = part.curvature(x, y)
        d = c.k2_direction
        return LocalCurvature(float(c.k1), float(c.k2), (float(d[0]), float(d[1])))

    return at


def sinusoid_motion(
    amplitude: float, period: float, axis: tuple[float, float] = (1.0, 0.0)
) -> Motion:
    """Velocity commands of the thesis's back-and-forth pass, ``x = A sin(2 pi t / T)``."""
    omega = 2.0 * math.pi / period

    def motion(t: float, _: object) -> tuple[float, float]:
        v = amplitude * omega * math.cos(omega * t)
        return (v * axis[0], v * axis[1])

    return motion


@dataclass(frozen=True, slots=True)
class RecordedForces(Strategy):
    """The forces that were on the part, sample by sample, as a simulator strategy."""

    force: Array
    name: str = "recorded forces"

    @property
    def label(self) -> str:
        return self.name

    def forces(
        self, state: ToolState, *, sander: Sander, preston: Preston, speed_model: SpeedModel
    ) -> Array:
        if state.speed.shape != self.force.shape:
            raise ValueError(f"{self.force.size} forces for {state.speed.size} samples")
        return self.force


@dataclass
class TeleopRun:
    """A simulated teleoperation run.

    Attributes
    ----------
    series : dict of ndarray
        The loop's log (:class:`~teleosand.hardware.loop.TeleopLog` columns) plus
        ``x_true, y_true`` (the robot's true position, m) and ``force_on_part`` (N).
    removal : SimulationResult or None
        The removal map over the chosen window.
    window : tuple of float
        The time window of the removal map, s.
    faults : int
    """

    series: dict[str, Array]
    removal: SimulationResult | None
    window: tuple[float, float]
    faults: int = 0
    info: dict[str, str] = field(default_factory=dict)

    def reasons(self) -> list[CommandReason]:
        """The command reason of every tick."""
        return [REASONS[int(i)] for i in self.series["reason"]]

    def save_series(
        self, npz: str | Path | None = None, csv_path: str | Path | None = None
    ) -> None:
        """Write the time series as compressed npz and/or CSV (reason as its name)."""
        names = list(self.series)
        if npz is not None:
            Path(npz).parent.mkdir(parents=True, exist_ok=True)
            arrays: dict[str, Any] = dict(self.series)
            arrays["reason_names"] = np.array([r.value for r in REASONS])
            np.savez_compressed(Path(npz), **arrays)
        if csv_path is not None:
            Path(csv_path).parent.mkdir(parents=True, exist_ok=True)
            with Path(csv_path).open("w", newline="", encoding="utf-8") as fh:
                w = csv.writer(fh)
                w.writerow(names)
                columns = [self.series[n] for n in names]
                reason_col = names.index("reason")
                for row in zip(*columns, strict=True):
                    out: list[str] = [f"{v:.9g}" for v in row]
                    out[reason_col] = REASONS[int(row[reason_col])].value
                    w.writerow(out)


def run_teleop_sim(
    part: Part,
    config: ControllerConfig,
    operator: OperatorSource,
    motion: Motion,
    *,
    plant: Plant,
    duration: float,
    rate: float = 1000.0,
    window: tuple[float, float] | None = None,
    grid: float | None = 0.25e-3,
    centreline_only: bool = False,
    velocity_feed: str | float = "measured",
    start: tuple[float, float] = (0.0, 0.0),
    tick: Callable[[TeleopLoop, float], None] | None = None,
) -> TeleopRun:
    """Run the loop for ``duration`` s at ``rate`` Hz in simulated time.

    Parameters
    ----------
    part : Part
    config : ControllerConfig
    operator : OperatorSource
    motion : callable
        The robot's velocity commands (see :class:`TeleopLoop`).
    plant : Plant
    duration : float
        s.
    rate : float
        Ticks per second, Hz.
    window : tuple of float, optional
        Time window (s) whose removal is mapped; the whole run by default.
    grid : float or None
        Grid spacing of the removal map, m; None skips the map.
    centreline_only : bool
        Map only the row y = 0 (faster; enough for the centreline metric).
    velocity_feed : "measured" or float
        See :class:`TeleopLoop`.
    start : tuple of float
        The tool's initial position, m.
    tick : callable, optional
        Called as ``tick(loop, t)`` before each tick (fault injection in tests).

    Returns
    -------
    TeleopRun
    """
    clock = SimClock()
    robot = SimRobot(
        clock,
        delay=plant.delay,
        start=start,
        velocity_noise=plant.velocity_noise,
        seed=plant.seed,
    )
    unit = SimForceUnit(
        clock,
        bandwidth=plant.force_bandwidth,
        min_force=plant.min_force,
        noise=plant.force_noise,
        seed=plant.seed + 1,
    )
    loop = TeleopLoop(
        TeleopController(config),
        robot,
        unit,
        operator,
        motion,
        part_curvature(part),
        velocity_feed=velocity_feed,
    )
    n = round(duration * rate)
    x_true = np.empty(n + 1)
    y_true = np.empty(n + 1)
    on_part = np.empty(n + 1)
    with robot, unit, loop:
        for k in range(n + 1):
            t = k / rate
            clock.set(t)
            if tick is not None:
                tick(loop, t)
            loop.tick(t)
            x_true[k], y_true[k] = robot.position
            on_part[k] = unit.force_on_part
    series = loop.log.arrays()
    series.update(x_true=x_true, y_true=y_true, force_on_part=on_part)
    t_all = series["t"]
    span = (float(t_all[0]), float(t_all[-1])) if window is None else window
    run = TeleopRun(series, None, span, loop.faults, {"plant": plant.name})
    if grid is not None:
        run.removal = removal_map(run, part, config, span, grid, centreline_only=centreline_only)
    return run


def removal_map(
    run: TeleopRun,
    part: Part,
    config: ControllerConfig,
    window: tuple[float, float],
    grid: float,
    *,
    centreline_only: bool = False,
) -> SimulationResult:
    """The removal of the run's ``window`` (s) on a grid of ``grid`` (m), by the simulator.

    The robot's true path and the force on the part are handed to
    :func:`teleosand.sim.simulate` as a recorded trajectory and recorded forces.
    """
    s = run.series
    t = s["t"]
    sel = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    return simulate(
        part,
        Recorded(t[sel], s["x_true"][sel], s["y_true"][sel], name="teleop"),
        RecordedForces(s["force_on_part"][sel]),
        sander=config.sander,
        preston=config.preston,
        grid=grid,
        centreline_only=centreline_only,
        info={"plant": run.info.get("plant", "") or "custom"},
    )


def plot_teleop(run: TeleopRun, path: str | Path, title: str = "") -> Path:
    """A PNG of the run: removal map, centreline, speed and force, stationary probability."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    s = run.series
    fig = Figure(figsize=(8.0, 9.0), layout="constrained")
    axes = fig.subplots(4, 1)
    r = run.removal
    if r is not None:
        extent = (r.x[0] * 1e3, r.x[-1] * 1e3, r.y[0] * 1e3, r.y[-1] * 1e3)
        img = axes[0].imshow(
            r.depth * 1e6, origin="lower", extent=extent, aspect="auto", cmap="viridis"
        )
        fig.colorbar(img, ax=axes[0], label="depth (um)")
        axes[0].set_title(f"removal, t = {run.window[0]:.2f}..{run.window[1]:.2f} s", fontsize=9)
        axes[0].set_xlabel("x (mm)")
        axes[0].set_ylabel("y (mm)")
        axes[1].plot(r.x * 1e3, r.centreline * 1e6)
        axes[1].set_xlabel("x (mm)")
        axes[1].set_ylabel("centreline depth (um)")
    t = s["t"]
    speed = np.hypot(s["vx"], s["vy"])
    ax = axes[2]
    ax.plot(t, s["force_command"], label="force command (N)", linewidth=0.9)
    ax.plot(t, s["force_on_part"], label="force on part (N)", linewidth=0.9)
    ax2 = ax.twinx()
    ax2.plot(t, speed * 1e3, color="0.5", linewidth=0.7, label="speed (mm/s)")
    ax2.set_ylabel("speed (mm/s)")
    safe = np.isin(
        s["reason"],
        [
            REASONS.index(r)
            for r in REASONS
            if r.name != "DEPTH_CONTROL" and r.name not in ("CONSTANT_FORCE", "STATIONARY")
        ],
    )
    ax.fill_between(
        t,
        0,
        1,
        where=safe,
        transform=ax.get_xaxis_transform(),
        color="tab:red",
        alpha=0.12,
        label="safe state",
    )
    ax.set_ylabel("force (N)")
    ax.legend(fontsize=7, loc="upper right")
    axes[3].plot(t, s["stationary"], label="P(stationary), filtered")
    axes[3].axhline(0.5, color="k", linestyle=":", linewidth=0.8)
    axes[3].set_ylim(-0.05, 1.05)
    axes[3].set_xlabel("t (s)")
    axes[3].set_ylabel("stationary")
    if title:
        fig.suptitle(title, fontsize=10)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(p, dpi=110)
    return p


def constant_trigger(trigger: float, mode: Mode) -> Callable[[float], tuple[float, float, Mode]]:
    """A script for :class:`~teleosand.hardware.loop.ScriptedOperator`: stick 0, trigger held."""

    def script(t: float) -> tuple[float, float, Mode]:
        return (0.0, trigger, mode)

    return script


def stroke_script(
    mapping: StickMapping,
    *,
    trigger: float,
    mode: Mode,
    press_at: float = 0.0,
    pause_after: int = 2,
    pause: float = 1.0,
    margin: float = 1e-3,
) -> Callable[[float], tuple[float, float, Mode]]:
    """An operator who strokes end to end at full stick, and pauses once.

    The stick reverses when the commanded position comes within ``margin`` (m) of an end
    of the mapping's travel; after ``pause_after`` strokes the operator holds the sander
    still for ``pause`` s (the stationary detector's case). The trigger is pulled to
    ``trigger`` from ``press_at`` (s) on.
    """
    state = {"direction": 1.0, "strokes": 0, "pause_until": -1.0}
    lo, hi = mapping.travel

    def script(t: float) -> tuple[float, float, Mode]:
        g = trigger if t >= press_at else 0.0
        if t < state["pause_until"]:
            return (0.0, g, mode)
        x = mapping.position
        d = state["direction"]
        if (d > 0.0 and x >= hi - margin) or (d < 0.0 and x <= lo + margin):
            state["strokes"] += 1
            state["direction"] = -d
            if state["strokes"] == pause_after:
                state["pause_until"] = t + pause
                return (0.0, g, mode)
        return (state["direction"], g, mode)

    return script
