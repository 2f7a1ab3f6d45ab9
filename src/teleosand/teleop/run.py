"""The whole teleoperation loop in simulation, and the material it removes.

:func:`run_teleop_sim` runs a :class:`~teleosand.teleop.loop.TeleopLoop` against the
simulated force unit and robot on a simulated clock, and hands the robot's true path and
the force on the part to :func:`teleosand.sim.simulate` for the removal map: the simulator's
grid accumulation, not a second integrator.
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..control import CommandReason, ControllerConfig, TeleopController
from ..devices.simulated import SimClock
from ..parts import Part
from ..sim import GivenForces, Recorded, SimulationResult, simulate
from .loop import CASES, REASONS, LocalCurvature, TeleopLoop, case_name
from .operators import Motion, OperatorSource
from .plants import Plant

__all__ = [
    "TeleopRun",
    "part_curvature",
    "removal_map",
    "run_teleop_sim",
]

Array = NDArray[np.float64]


def part_curvature(part: Part) -> Callable[[float, float], LocalCurvature]:
    """A :class:`~teleosand.parts.Part` as the loop's curvature source."""

    def at(x: float, y: float) -> LocalCurvature:
        c = part.curvature(x, y)
        d = c.k2_direction
        return LocalCurvature(float(c.k1), float(c.k2), (float(d[0]), float(d[1])))

    return at


@dataclass
class TeleopRun:
    """A simulated teleoperation run.

    Attributes
    ----------
    series : dict of ndarray
        The loop's log (:class:`~teleosand.teleop.loop.TeleopLog` columns) plus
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
        """Write the time series as compressed npz and/or CSV (reason and case by name)."""
        names = list(self.series)
        if npz is not None:
            Path(npz).parent.mkdir(parents=True, exist_ok=True)
            arrays: dict[str, Any] = dict(self.series)
            arrays["reason_names"] = np.array([r.value for r in REASONS])
            arrays["contact_case_values"] = np.array([int(c) for c in CASES])
            arrays["contact_case_names"] = np.array([case_name(c) for c in CASES])
            np.savez_compressed(Path(npz), **arrays)
        if csv_path is not None:
            Path(csv_path).parent.mkdir(parents=True, exist_ok=True)
            with Path(csv_path).open("w", newline="", encoding="utf-8") as fh:
                w = csv.writer(fh)
                w.writerow(names)
                columns = [self.series[n] for n in names]
                reason_col = names.index("reason")
                case_col = names.index("contact_case")
                for row in zip(*columns, strict=True):
                    out: list[str] = [f"{v:.9g}" for v in row]
                    out[reason_col] = REASONS[int(row[reason_col])].value
                    out[case_col] = case_name(row[case_col])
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
    devices = plant.devices(clock, start=start)
    robot, unit = devices.robot, devices.force_unit
    loop = TeleopLoop(
        TeleopController(config),
        robot,
        unit,
        operator,
        motion,
        part_curvature(part),
        velocity_feed=velocity_feed,
        part=part,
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
    :func:`teleosand.sim.simulate` as a recorded trajectory and recorded forces. With a wear
    model in ``config`` the simulated sheet wears as the controller's does, from
    ``config.paper_used`` at the run's start: a window that starts later starts on the sheet
    the run's earlier samples left.
    """
    s = run.series
    t = s["t"]
    used = config.paper_used
    if config.wear is not None and window[0] > t[0] + 1e-9:
        before = t <= window[0] + 1e-9
        if before.sum() > 1:  # the sheet's state only: the centreline row is enough
            earlier = _removal(run, part, config, before, grid, True, used).paper_used
            assert earlier is not None  # simulated with wear
            used = earlier
    sel = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    return _removal(run, part, config, sel, grid, centreline_only, used)


def _removal(
    run: TeleopRun,
    part: Part,
    config: ControllerConfig,
    sel: NDArray[np.bool_],
    grid: float,
    centreline_only: bool,
    paper_used: float,
) -> SimulationResult:
    s = run.series
    return simulate(
        part,
        Recorded(s["t"][sel], s["x_true"][sel], s["y_true"][sel], name="teleop"),
        GivenForces(s["force_on_part"][sel], "recorded forces"),
        sander=config.sander,
        preston=config.preston,
        grid=grid,
        centreline_only=centreline_only,
        info={"plant": run.info.get("plant", "") or "custom"},
        wear=config.wear,
        paper_used=paper_used,
    )
