"""The reproduction of thesis Table 4.1: the main job of ``teleosand validate``.

Runs the eight built-in Table 4.1 scenarios (four parts, constant force and depth control),
measures the centreline's RMS variation over the span the pad centre passes, sets it beside
the thesis's numbers and checks the contact cases that sec. 4.2-4.4 describe.

``teleosand validate --tools`` runs the scenarios like Table 4.1 for the other tools
(:data:`~teleosand.files.scenario.TOOL_VALIDATION`: a palm sander, a rotary polisher and a
belt sander on a flat part and three curved ones) and sets depth control beside constant
force with the same metric; there is no published reference for them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from .errors import FieldError
from .files.scenario import TABLE_4_1, TOOL_VALIDATION, Scenario, load_builtin
from .removal import ContactCase
from .sim import DepthControl, SimulationResult, Sinusoid
from .sim import metrics as m
from .sim.engine import Engine

__all__ = [
    "EXPECTED_CASES",
    "TOLERANCE",
    "Cell",
    "ToolCell",
    "all_within",
    "promised_depth",
    "record",
    "run_table_4_1",
    "run_tools",
    "table_text",
    "tools_table_text",
    "write_figures",
    "write_tool_figures",
]

TOLERANCE = 0.03  # relative, per cell: the acceptance of issue 3
_U, _P, _F = (
    ContactCase.UNCONSTRAINED,
    ContactCase.PARTIALLY_CONSTRAINED,
    ContactCase.FULLY_CONSTRAINED,
)
EXPECTED_CASES: dict[str, tuple[ContactCase, ...]] = {
    "flat": (ContactCase.FLAT,),
    "unconstrained": (_U,),  # sec. 4.2.1: "in the unconstrained case for the duration"
    "partial": (_U, _P),  # sec. 4.3.1, Fig. 4.17
    "full": (_U, _P, _F),  # sec. 4.4.1, Fig. 4.24: "utilizing all three cases"
}
"""Contact cases that depth control visits on each part, as the thesis narrates them."""


@dataclass(frozen=True, slots=True)
class Cell:
    """One simulated cell of Table 4.1."""

    part: str
    strategy: str
    scenario: Scenario
    result: SimulationResult
    region: m.Region
    centreline: m.Variation

    @property
    def thesis(self) -> float:
        """The thesis's number for this cell."""
        assert self.scenario.reference is not None
        return self.scenario.reference.rms

    @property
    def difference(self) -> float:
        """Relative difference from the thesis, ``rms / thesis - 1``."""
        return self.centreline.rms / self.thesis - 1.0

    @property
    def within_tolerance(self) -> bool:
        return abs(self.difference) <= TOLERANCE

    @property
    def cases_as_described(self) -> bool | None:
        """For depth control, whether the cases visited are those of the narrative."""
        if self.strategy != "depth":
            return None
        return self.result.cases_visited == EXPECTED_CASES[self.part]


def run_table_4_1(
    *,
    grid: float | None = None,
    overrides: Sequence[str] = (),
    engine: Engine = "fast",
    progress: Callable[[str], Callable[[int, int], None] | None] | None = None,
) -> list[Cell]:
    """Simulate the eight cells; ``progress(name)`` may return a per-sample callback."""
    cells = []
    for part, strategy, name in TABLE_4_1:
        scenario = load_builtin(name, overrides)
        if grid is not None:
            scenario = replace(scenario, grid=grid)
        result = scenario.run(engine=engine, progress=progress(name) if progress else None)
        where = m.region(result, "span")
        cells.append(
            Cell(part, strategy, scenario, result, where, m.centreline_variation(result, where))
        )
    return cells


def record(scenario: Scenario, result: SimulationResult) -> dict[str, Any]:
    """A JSON-ready summary of one simulation: metrics over every region, forces, cases."""
    where = m.region(result, scenario.region, band=scenario.band)
    line = m.centreline_variation(result, where)
    out: dict[str, Any] = {
        "scenario": scenario.name,
        "tool": scenario.tool_label,
        "part": scenario.part.label,
        "strategy": scenario.strategy.label,
        "part_label": scenario.part.label,
        "strategy_label": scenario.strategy.label,
        "trajectory": scenario.trajectory.label,
        "region": where.name,
        **_variation(line),
        "cases_visited": [c.name.lower() for c in result.cases_visited],
        "force_mean_N": float(result.force.mean()),
        "force_max_N": float(result.force.max()),
        "depth_max_m": float(result.depth.max()),
        "grid_m": result.spacing,
        "samples": int(result.t.size),
        "engine": result.info.get("engine", ""),
    }
    regions: dict[str, Any] = {}
    for name in m.REGION_NAMES:
        try:
            r = m.region(result, name, band=scenario.band)
        except FieldError:
            continue  # a path too short for the region
        entry = {
            "x_min_m": r.x_min,
            "x_max_m": r.x_max,
            "centreline": _variation(m.centreline_variation(result, r)),
            "mean_depth": _variation(m.mean_depth_variation(result, r)),
        }
        if result.y.size > 1:
            entry["area"] = _variation(m.area_variation(result, r))
        target = promised_depth(scenario)
        if target is not None:
            entry["mean_depth_error"] = m.mean_depth_error(result, r, target)
        regions[name] = entry
    out["regions"] = regions
    if scenario.wear is not None and result.efficiency is not None:
        eta = result.efficiency
        out["wear"] = {
            "model": scenario.wear.label,
            "unit": scenario.wear.unit,
            "used_start": scenario.paper_used,
            "used_end": result.paper_used,
            "efficiency_first": float(eta[0]),
            "efficiency_last": float(eta[-1]),
        }
    target = promised_depth(scenario)
    if target is not None:
        out["depth_promised_m"] = target
    if scenario.reference is not None:
        out["thesis_rms"] = scenario.reference.rms
        out["diff_percent"] = 100.0 * (line.rms / scenario.reference.rms - 1.0)
        out["reference_source"] = scenario.reference.source
    return out


def _variation(v: m.Variation) -> dict[str, float | None]:
    return {
        k: _finite_or_none(x)
        for k, x in (("rms", v.rms), ("rms_eq41", v.rms_eq41), ("minmax", v.minmax))
    }


def promised_depth(scenario: Scenario) -> float | None:
    """Mean depth (m) a depth controller promises mid-path: its depth times the passes."""
    passes = scenario.trajectory.passes
    if not isinstance(scenario.strategy, DepthControl) or passes is None:
        return None
    return passes * scenario.strategy.depth


def _cases(cell: Cell) -> str:
    return ", ".join(c.name.lower().replace("_constrained", "") for c in cell.result.cases_visited)


def table_text(cells: Sequence[Cell]) -> str:
    """The comparison with thesis Table 4.1, as printed by ``teleosand validate``."""
    lines = [
        "Thesis Table 4.1 (simulation): RMS variation of the centreline depth, normalised to",
        "its maximum, about the maximum, over the span the pad centre passes (|x| <= A).",
        "",
        f"{'part':<14}{'strategy':<9}{'rms':>8}{'thesis':>9}{'diff':>9}"
        f"{'eq. 4.1':>9}{'min-max':>9}   cases visited",
    ]
    for c in cells:
        mark = "" if c.within_tolerance else "  <-- outside 3 %"
        lines.append(
            f"{c.part:<14}{c.strategy:<9}{c.centreline.rms:>8.4f}{c.thesis:>9.4g}"
            f"{100 * c.difference:>+8.2f}%{c.centreline.rms_eq41:>9.4f}"
            f"{c.centreline.minmax:>9.4f}   {_cases(c)}{mark}"
        )
    lines.append("")
    by_key = {(c.part, c.strategy): c for c in cells}
    for part in dict.fromkeys(c.part for c in cells):
        force, depth = by_key.get((part, "force")), by_key.get((part, "depth"))
        if force is None or depth is None:
            continue
        ours = depth.centreline.rms / force.centreline.rms - 1.0
        theirs = depth.thesis / force.thesis - 1.0
        lines.append(
            f"depth control vs constant force, {part:<14} {100 * ours:+6.1f} %"
            f"   (thesis cells {100 * theirs:+5.1f} %)"
        )
    lines.append("")
    for label in dict.fromkeys(c.scenario.tool_label for c in cells):
        lines.append(f"tool {label}")
    lines.append("")
    n_ok = sum(c.within_tolerance for c in cells)
    lines.append(f"{n_ok} of {len(cells)} cells within {100 * TOLERANCE:g} % of the thesis.")
    wrong = [c.part for c in cells if c.cases_as_described is False]
    lines.append(
        "Contact cases under depth control as sec. 4.2-4.4 describe them."
        if not wrong
        else f"Contact cases differ from the thesis's account on: {', '.join(wrong)}."
    )
    eq = [abs(c.centreline.rms_eq41 / c.thesis - 1.0) for c in cells]
    lines.append(
        f"Eq. 4.1 as printed (RMS about the mean) is {100 * min(eq):.0f}-{100 * max(eq):.0f} % "
        "away from the table."
    )
    return "\n".join(lines)


def write_figures(cells: Sequence[Cell], folder: str | Path) -> list[Path]:
    """PNG figures per part, after thesis Figs 4.1-4.3, 4.10, 4.17 and 4.24.

    Raises
    ------
    MissingExtraError
        matplotlib is not installed (the ``plots`` extra); nothing is written.
    """
    from .sim import plots  # matplotlib: the [plots] extra

    out = Path(folder)
    written = []
    by_part: dict[str, list[Cell]] = {}
    for c in cells:
        by_part.setdefault(c.part, []).append(c)
    for part, group in by_part.items():
        labelled = [(f"{c.strategy}: {c.scenario.strategy.label}", c.result) for c in group]
        title = group[0].scenario.part.label
        written.append(plots.plot_depth_maps(labelled, out / f"{part}-depth-maps.png", title))
        written.append(
            plots.plot_centrelines(labelled, group[0].region, out / f"{part}-centreline.png", title)
        )
        targets = [promised_depth(c.scenario) for c in group]
        target = next((t for t in targets if t is not None), None)
        written.append(
            plots.plot_mean_depths(labelled, out / f"{part}-mean-depth.png", title, target)
        )
        written.append(plots.plot_forces(labelled, out / f"{part}-force.png", title))
    return written


def all_within(cells: Sequence[Cell]) -> bool:
    """Whether every cell is within tolerance and every case list matches the narrative."""
    return all(c.within_tolerance for c in cells) and not any(
        c.cases_as_described is False for c in cells
    )


def _finite_or_none(x: float) -> float | None:
    """JSON has no NaN (a profile with no removal): map it to null."""
    return x if math.isfinite(x) else None


# --- the other tools ---------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class ToolCell:
    """One tool on one part: constant force and depth control, measured alike."""

    tool: str
    part: str
    force: Cell
    depth: Cell
    mean_depth_error: float
    """RMS of the depth controller's mean depth across the part over the depth it promises,
    less 1, over the span less a pad's half-extent at each end (where every point is passed
    by the whole pad on each pass)."""
    force_inner: m.Variation
    """Constant force's centreline variation over that inner region."""
    depth_inner: m.Variation
    """Depth control's centreline variation over that inner region."""

    @property
    def ratio(self) -> float:
        """Depth control's RMS variation over constant force's."""
        return self.depth.centreline.rms / self.force.centreline.rms


def run_tools(
    *,
    grid: float | None = None,
    overrides: Sequence[str] = (),
    engine: Engine = "fast",
    progress: Callable[[str], Callable[[int, int], None] | None] | None = None,
) -> list[ToolCell]:
    """Simulate the scenarios of :data:`~teleosand.files.scenario.TOOL_VALIDATION`."""
    cells: dict[tuple[str, str, str], Cell] = {}
    for tool, part, strategy, name in TOOL_VALIDATION:
        scenario = load_builtin(name, overrides)
        if grid is not None:
            scenario = replace(scenario, grid=grid)
        result = scenario.run(engine=engine, progress=progress(name) if progress else None)
        where = m.region(result, "span")
        cells[(tool, part, strategy)] = Cell(
            part, strategy, scenario, result, where, m.centreline_variation(result, where)
        )
    out = []
    for tool, part in dict.fromkeys((tool, part) for tool, part, _, _ in TOOL_VALIDATION):
        depth = cells[(tool, part, "depth")]
        target = promised_depth(depth.scenario)
        assert target is not None
        force = cells[(tool, part, "force")]
        inner = m.region(depth.result, "span-less-radius")
        error = m.mean_depth_error(depth.result, inner, target)
        inner_force = m.centreline_variation(force.result, m.region(force.result, inner.name))
        inner_depth = m.centreline_variation(depth.result, inner)
        out.append(ToolCell(tool, part, force, depth, error, inner_force, inner_depth))
    return out


def tools_table_text(cells: Sequence[ToolCell]) -> str:
    """The table of ``teleosand validate --tools``."""
    lines = [
        "Scenarios like thesis Table 4.1 for other tools (sec. 8.2.8): RMS variation of the",
        "centreline depth, normalised to its maximum, about the maximum, over |x| <= A.",
        "No published reference: depth control is set beside constant force.",
        "",
        f"{'':<18}{'over |x| <= A':^24}{'less a half-pad':^18}".rstrip(),
        f"{'tool':<8}{'part':<10}{'force':>8}{'depth':>8}{'ratio':>8}{'force':>9}{'depth':>9}"
        f"{'mean err':>10}   cases (depth control)",
    ]
    tools: dict[str, str] = {}
    for c in cells:
        tools.setdefault(c.tool, c.depth.scenario.tool_label)
        lines.append(
            f"{c.tool:<8}{c.part:<10}{c.force.centreline.rms:>8.4f}{c.depth.centreline.rms:>8.4f}"
            f"{c.ratio:>8.3f}{c.force_inner.rms:>9.4f}{c.depth_inner.rms:>9.4f}"
            f"{100 * c.mean_depth_error:>9.2f}%   {_cases(c.depth)}"
        )
    lines.append("")
    lines += [
        "force, depth: RMS variation under constant force and depth control, over the span",
        "the pad centre passes and over it less the pad's half-extent along x at each end",
        "(where the whole pad passes every point each way); ratio: depth over force, span;",
        "mean err: RMS error of depth control's mean depth across the part against the",
        "depth it promises, over the span less a half-pad; cases: the contact cases depth",
        "control met (partially = partially constrained, fully = fully constrained). The",
        "constant force on each part is depth control's mean force there. The force and",
        "depth columns are fractions of the maximum depth (no unit).",
    ]
    lines.append("")
    lines += _part_lines(cells)
    lines.append("")
    runs = {c.tool: _run_on(c.depth) for c in cells}
    for tool, label in tools.items():
        lines += [f"{tool:<8}{label}", runs[tool]]
    return "\n".join(lines)


def _part_lines(cells: Sequence[ToolCell]) -> list[str]:
    """One line per part: its curvatures."""
    curvature: dict[str, str] = {}
    for c in cells:
        label = c.depth.scenario.part.label.split(", ", 1)
        curvature.setdefault(c.part, label[1] if len(label) > 1 else "k = 0")
    return [f"{name:<10}{k}" for name, k in curvature.items()]


def _run_on(cell: Cell) -> str:
    """``"  on 400 x 120 mm parts, A = 135 mm"``: the part's size and a sinusoid's amplitude."""
    part, traj = cell.scenario.part, cell.scenario.trajectory
    text = f"{'':<8}on {part.length * 1e3:g} x {part.width * 1e3:g} mm parts"
    return text + (f", A = {traj.amplitude * 1e3:g} mm" if isinstance(traj, Sinusoid) else "")


def write_tool_figures(cells: Sequence[ToolCell], folder: str | Path) -> list[Path]:
    """One PNG per tool: depth maps under constant force and depth control and the
    centreline profiles, one row per part.

    Raises
    ------
    MissingExtraError
        matplotlib is not installed (the ``plots`` extra); nothing is written.
    """
    from .sim import plots  # matplotlib: the [plots] extra

    out = Path(folder)
    by_tool: dict[str, list[ToolCell]] = {}
    for c in cells:
        by_tool.setdefault(c.tool, []).append(c)
    written = []
    for tool, group in by_tool.items():
        rows = [
            (
                c.force.scenario.part.label,
                (c.force.scenario.strategy.label, c.force.result),
                (c.depth.scenario.strategy.label, c.depth.result),
                c.force.region,
            )
            for c in group
        ]
        title = group[0].depth.scenario.tool_label
        written.append(plots.plot_tool_comparison(rows, out / f"tools-{tool}.png", title))
    return written
