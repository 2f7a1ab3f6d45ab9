"""The acceptance study of sanding to the surface: teleoperation against the dwell-time bound.

Scripted participants sand filler to the surface on the built-in ``surface-virtual``
protocol's parts with each method (constant force, depth control, the controller's
to-surface mode); for each part the offline dwell-time bound (:mod:`.dwell`) is planned and
simulated on the same excess map. Every run is judged by the same numbers
(:mod:`teleosand.sim.residual`) over the band the participants' pad swept: the residual
excess RMS over the filler, the area sanded deeper than the tolerance below the nominal
surface, and the time it took. This module holds the bound's side, the table and the figures;
the participants' trials and their metrics come from :mod:`teleosand.experiments` (this
package does not import it: ``scripts/surface_study.py`` hands their metrics in).

- :func:`dwell_bound`: :func:`~teleosand.study.dwell.plan_dwell` on a raster along the
  travel (one row along the sander's track, by default), the plan run through the simulator
  (:func:`~teleosand.study.dwell.simulate_plan`) and judged by its simulated removal.
- :func:`study_rows`: per part and method, the mean and standard deviation of each number;
  :func:`write_table` writes them as CSV and Markdown.
- :func:`plot_study` (the three numbers per part and method) and :func:`plot_profiles` (the
  excess and the mean removal along the centreline).

Examples
--------
>>> import numpy as np
>>> from teleosand.parts import Dome, FlatPart, filled_excess
>>> from teleosand.removal import Sander
>>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
>>> part = FlatPart(0.2, 0.06)
>>> e = filled_excess(0.2, 0.06, [Dome(0.0, 0.0, radius=0.03, height=20e-6)], 1e-3)
>>> b = dwell_bound("flat", part, e, sander=pad, preston=1.362e-9, force=18.5,
...                 tolerance=3e-6, travel=(-0.0715, 0.0715), spacing=0.01)
>>> int((b.plan.times > 0).sum()), round(b.time, 1)  # dwell positions used, s
(4, 0.7)
>>> round(b.metrics.residual_rms * 1e6, 1), round(b.metrics.over_sanded_area * 1e6)  # um, mm^2
(3.5, 1466)
"""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..checks import positive
from ..extras import require
from ..parts import ExcessMap, Part
from ..removal import Preston, Sander
from ..sim.residual import ResidualMetrics, residual_metrics, swept_band
from .dwell import DwellPlan, plan_dwell, simulate_plan

__all__ = [
    "METHODS",
    "DwellBound",
    "StudyRow",
    "TrialOutcome",
    "dwell_bound",
    "plot_profiles",
    "plot_study",
    "study_rows",
    "write_table",
]

Array = NDArray[np.float64]

#: The methods of the study in the table's order, and how each is named.
METHODS: dict[str, str] = {
    "force": "constant force",
    "depth": "depth control",
    "surface": "to surface",
    "dwell": "dwell-time bound",
}
_COLOURS = {"force": "tab:orange", "depth": "tab:blue", "surface": "tab:green", "dwell": "0.35"}
# The numbers of a row: attribute of a trial, title, unit and the factor from SI to it.
_NUMBERS: dict[str, tuple[str, str, float]] = {
    "residual_rms": ("residual excess RMS", "um", 1e6),
    "over_sanded_area": ("over-sanded area", "mm^2", 1e6),
    "over_sanded_share": ("over-sanded share of the band", "%", 100.0),
    "time": ("time to finish", "s", 1.0),
}


class TrialOutcome(Protocol):
    """What the study reads of a participant's trial (as the experiment analysis's
    :class:`~teleosand.experiments.analysis.SurfaceTrialMetrics` holds it): SI units."""

    @property
    def part(self) -> str: ...
    @property
    def method(self) -> str: ...
    @property
    def duration(self) -> float: ...
    @property
    def finished(self) -> bool: ...
    @property
    def residual_rms(self) -> float: ...
    @property
    def over_sanded_area(self) -> float: ...
    @property
    def over_sanded_share(self) -> float: ...


@dataclass(frozen=True, eq=False)
class DwellBound:
    """The dwell-time bound on one part, judged by its simulated removal.

    Attributes
    ----------
    part : str
        The part's name.
    plan : DwellPlan
    removal : ndarray
        The plan run through the simulator, on the map's grid, m.
    metrics : ResidualMetrics
        Of ``removal`` over the swept band.
    """

    part: str
    plan: DwellPlan
    removal: Array
    metrics: ResidualMetrics

    @property
    def time(self) -> float:
        """Dwell plus travel, s."""
        return self.plan.total_time


def dwell_bound(
    name: str,
    part: Part,
    excess: ExcessMap,
    *,
    sander: Sander,
    preston: Preston | float,
    force: float,
    tolerance: float,
    travel: tuple[float, float],
    spacing: float = 5e-3,
    row_step: float | None = None,
    max_speed: float = 0.18,
    penalty: float | None = None,
) -> DwellBound:
    """Plan the dwell-time bound of ``part``'s excess, simulate it, and judge it.

    Parameters
    ----------
    name : str
        The part's name, for the table.
    part : Part
    excess : ExcessMap
        The filler's excess (the participants' station grid).
    sander : Sander
    preston : Preston or float
        Preston coefficient, m s^2/kg.
    force : float
        The raster's constant force, N.
    tolerance : float
        Removal allowed below the nominal surface, m.
    travel : (float, float)
        The participants' travel of the pad centre along x, m: the swept band the numbers
        are taken over.
    spacing : float
        Between dwell positions along a row, m.
    row_step : float, optional
        Between rows, m; None: one row, along the band the participants swept (the filled
        region's middle across), as the sander of the virtual experiment moves.
    max_speed : float
        Travel speed between dwells, m/s (ch. 7's operator profile: 0.18 m/s).
    penalty : float, optional
        The plan's over-sanding penalty (:func:`~teleosand.study.dwell.plan_dwell`).

    Returns
    -------
    DwellBound
    """
    step = 10.0 * max(part.width, part.length) if row_step is None else row_step
    plan = plan_dwell(
        part,
        excess,
        sander=sander,
        preston=preston,
        force=force,
        spacing=spacing,
        row_step=positive("row_step", step, "m"),
        max_force=max(60.0, force),
        max_speed=max_speed,
        tolerance=tolerance,
        penalty=penalty,
    )
    removal = simulate_plan(part, plan, sander=sander, preston=preston)
    band = swept_band(excess.x, excess.y, travel, sander.pad_radius)
    metrics = residual_metrics(excess, removal, tolerance=tolerance, band=band)
    return DwellBound(name, plan, removal, metrics)


@dataclass(frozen=True, slots=True)
class StudyRow:
    """One part and method of the study: the mean and standard deviation of each number.

    Attributes
    ----------
    part, method : str
    n : int
        Trials (1 for the dwell-time bound).
    finished : int
        Trials finished before the time limit (the bound: 1).
    mean, sd : dict of str to float
        ``residual_rms`` (um), ``over_sanded_area`` (mm^2), ``over_sanded_share`` (%) and
        ``time`` (s); ``sd`` NaN for a single trial.
    """

    part: str
    method: str
    n: int
    finished: int
    mean: dict[str, float]
    sd: dict[str, float]

    @property
    def label(self) -> str:
        """The method's name."""
        return METHODS.get(self.method, self.method)


def _row(part: str, method: str, values: list[dict[str, float]], finished: int) -> StudyRow:
    mean, sd = {}, {}
    for key, (_, _, scale) in _NUMBERS.items():
        v = np.array([d[key] for d in values], dtype=np.float64) * scale
        mean[key] = float(v.mean())
        sd[key] = float(v.std(ddof=1)) if v.size > 1 else math.nan
    return StudyRow(part, method, len(values), finished, mean, sd)


def study_rows(trials: Iterable[TrialOutcome], bounds: Iterable[DwellBound]) -> list[StudyRow]:
    """The study's table: per part (those of ``bounds`` first, in their order, then any
    other in the order met) the participants' methods in :data:`METHODS` order, then the
    dwell-time bound."""
    by: dict[tuple[str, str], list[dict[str, float]]] = defaultdict(list)
    done: dict[tuple[str, str], int] = defaultdict(int)
    bounds = list(bounds)
    parts: list[str] = list(dict.fromkeys(b.part for b in bounds))
    for t in trials:
        key = (t.part, t.method)
        by[key].append(
            {
                "residual_rms": t.residual_rms,
                "over_sanded_area": t.over_sanded_area,
                "over_sanded_share": t.over_sanded_share,
                "time": t.duration,
            }
        )
        done[key] += bool(t.finished)
        parts += [t.part] if t.part not in parts else []
    for b in bounds:
        m = b.metrics
        by[(b.part, "dwell")].append(
            {
                "residual_rms": m.residual_rms,
                "over_sanded_area": m.over_sanded_area,
                "over_sanded_share": m.over_sanded_share,
                "time": b.time,
            }
        )
        done[(b.part, "dwell")] += 1
        parts += [b.part] if b.part not in parts else []
    order = list(METHODS)
    keys = sorted(by, key=lambda k: (parts.index(k[0]), order.index(k[1])))
    return [_row(p, m, by[(p, m)], done[(p, m)]) for p, m in keys]


def _cell(mean: float, sd: float, digits: int) -> str:
    if math.isnan(mean):
        return "-"
    return f"{mean:.{digits}f}" + ("" if math.isnan(sd) else f" ± {sd:.{digits}f}")


def write_table(rows: Sequence[StudyRow], csv_path: str | Path, md_path: str | Path) -> None:
    """The study's table as CSV (one column per mean and sd, units in the header) and as
    Markdown (mean ± sd)."""
    header = ["part", "method", "n", "finished"]
    for key, (_, unit, _) in _NUMBERS.items():
        header += [f"{key}_{unit}", f"{key}_sd_{unit}"]
    out = Path(csv_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            cells: list[object] = [r.part, r.label, r.n, r.finished]
            for key in _NUMBERS:
                cells += [f"{r.mean[key]:.6g}", "" if math.isnan(r.sd[key]) else f"{r.sd[key]:.6g}"]
            w.writerow(cells)
    titles = [f"{title} ({unit})" for title, unit, _ in _NUMBERS.values()]
    lines = [
        "| part | method | n | finished | " + " | ".join(titles) + " |",
        "|" + "---|" * 4 + "---:|" * len(titles),
    ]
    digits = {"residual_rms": 2, "over_sanded_area": 0, "over_sanded_share": 1, "time": 1}
    for r in rows:
        numbers = [_cell(r.mean[k], r.sd[k], digits[k]) for k in _NUMBERS]
        lines.append(
            f"| {r.part} | {r.label} | {r.n} | {r.finished} | " + " | ".join(numbers) + " |"
        )
    md = Path(md_path)
    md.parent.mkdir(parents=True, exist_ok=True)
    md.write_text("\n".join(lines) + "\n", encoding="utf-8")


def plot_study(
    rows: Sequence[StudyRow],
    trials: Iterable[TrialOutcome],
    path: str | Path,
    title: str = "",
) -> Path:
    """Residual excess RMS, over-sanded area and time per part and method: each condition's
    mean as a bar with its standard deviation, every participant's value as a dot."""
    figure = require("plots", "matplotlib.figure")
    agg = require("plots", "matplotlib.backends.backend_agg")
    parts = list(dict.fromkeys(r.part for r in rows))
    methods = [m for m in METHODS if any(r.method == m for r in rows)]
    points: dict[tuple[str, str], list[dict[str, float]]] = defaultdict(list)
    for t in trials:
        points[(t.part, t.method)].append(
            {"residual_rms": t.residual_rms, "over_sanded_area": t.over_sanded_area,
             "time": t.duration}
        )  # fmt: skip
    fig = figure.Figure(figsize=(10.0, 3.9), layout="constrained")
    axes = fig.subplots(1, 3)
    width = 0.8 / max(len(methods), 1)
    for ax, key in zip(axes, ("residual_rms", "over_sanded_area", "time"), strict=True):
        name, unit, scale = _NUMBERS[key]
        for k, method in enumerate(methods):
            for i, part in enumerate(parts):
                row = next((r for r in rows if r.part == part and r.method == method), None)
                if row is None:
                    continue
                x = i + (k - 0.5 * (len(methods) - 1)) * width
                sd = row.sd[key]
                ax.bar(x, row.mean[key], width * 0.9, color=_COLOURS[method], alpha=0.75,
                       yerr=None if math.isnan(sd) else sd, capsize=2,
                       label=METHODS[method] if i == 0 else None)  # fmt: skip
                v = [d[key] * scale for d in points.get((part, method), [])]
                if v:
                    ax.plot([x] * len(v), v, "o", color="0.2", ms=2.5, alpha=0.7)
        ax.set_xticks(range(len(parts)), parts)
        ax.set_ylabel(unit)
        ax.set_ylim(bottom=0.0)
        ax.set_title(name, fontsize=9)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(methods), fontsize=8,
               frameon=False)  # fmt: skip
    if title:
        fig.suptitle(title, fontsize=10)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    agg.FigureCanvasAgg(fig).print_png(str(out))
    return out


def plot_profiles(
    excesses: Mapping[str, ExcessMap],
    removals: Mapping[tuple[str, str], Sequence[Array]],
    tolerances: Mapping[str, float],
    path: str | Path,
) -> Path:
    """Along the centreline of each part (one panel a part): the excess, the excess plus
    the tolerance (the deepest allowed removal), and each method's mean final removal, um.

    Parameters
    ----------
    excesses : mapping of str to ExcessMap
        Each part's excess.
    removals : mapping of (part, method) to sequence of ndarray
        The final removal of each trial (and the bound's simulated removal under
        ``"dwell"``) on the part's map, m.
    tolerances : mapping of str to float
        Each part's tolerance, m.
    path : str or Path
    """
    figure = require("plots", "matplotlib.figure")
    agg = require("plots", "matplotlib.backends.backend_agg")
    parts = list(excesses)
    fig = figure.Figure(figsize=(8.0, 2.7 * len(parts) + 0.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(parts), 1, sharex=True))
    for ax, part in zip(axes, parts, strict=True):
        e = excesses[part]
        row = int(np.argmin(np.abs(e.y)))
        x = e.x * 1e3
        line = np.nan_to_num(e.thickness[row]) * 1e6
        ax.fill_between(x, 0.0, line, color="0.85", label="excess (filler)")
        ax.plot(x, line + tolerances[part] * 1e6, color="tab:red", lw=0.8, ls="--",
                label="excess + tolerance")  # fmt: skip
        for method in METHODS:
            maps = removals.get((part, method))
            if not maps:
                continue
            mean = np.mean([np.asarray(m)[row] for m in maps], axis=0) * 1e6
            ax.plot(x, mean, color=_COLOURS[method], lw=1.2, label=METHODS[method])
        ax.set_ylabel("um")
        # the filler's scale: a method that sands far deeper runs off the top, and says so
        top = 2.0 * float(np.nanmax(line) + tolerances[part] * 1e6)
        ax.set_ylim(0.0, top)
        deepest = [
            (METHODS[m], float(np.max(np.mean([np.asarray(r)[row] for r in maps], axis=0))))
            for m in METHODS
            if (maps := removals.get((part, m)))
        ]
        off = [f"{name} to {d * 1e6:.0f}" for name, d in deepest if d * 1e6 > top]
        if off:
            ax.text(0.99, 0.96, "off the scale: " + ", ".join(off) + " um", ha="right",
                    va="top", transform=ax.transAxes, fontsize=7.5, color="0.3")  # fmt: skip
        ax.set_title(f"{part}: removal along the centreline (mean of trials)", fontsize=9)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    axes[-1].set_xlabel("x (mm)")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    agg.FigureCanvasAgg(fig).print_png(str(out))
    return out
