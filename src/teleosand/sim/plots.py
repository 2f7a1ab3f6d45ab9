"""Figures of simulation results, after thesis Figs 4.1-4.3, 4.10, 4.17 and 4.24.

Each function draws one PNG file with matplotlib's object interface (no pyplot, no global
backend), so it is safe in servers and tests. Axes are in mm, depths in um, forces in N.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..extras import optional_imports
from ..removal import ContactCase
from .engine import SimulationResult
from .metrics import Region

with optional_imports("plots"):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

__all__ = [
    "plot_centrelines",
    "plot_depth_maps",
    "plot_forces",
    "plot_mean_depths",
    "plot_tool_comparison",
]

Labelled = Sequence[tuple[str, SimulationResult]]

_CASE_COLOURS = {
    ContactCase.FLAT: "tab:gray",
    ContactCase.UNCONSTRAINED: "tab:blue",
    ContactCase.PARTIALLY_CONSTRAINED: "tab:orange",
    ContactCase.FULLY_CONSTRAINED: "tab:red",
}


def _finish_line_plot(
    fig: Figure, ax: Any, path: str | Path, title: str, xlabel: str, ylabel: str, **legend: Any
) -> Path:
    """Label the axes, start y at 0, add the legend and the title, and save."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=8, **legend)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, path)


def _save(fig: Figure, path: str | Path) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(p, dpi=120)
    return p


def _case_name(case: ContactCase) -> str:
    return case.name.lower().replace("_", " ")


def plot_depth_maps(results: Labelled, path: str | Path, title: str = "") -> Path:
    """Heatmaps of the depth removed over the part, one panel per result (Figs 4.1, 4.2)."""
    fig = Figure(figsize=(7.0, 2.2 * len(results) + 0.6), layout="constrained")
    axes = fig.subplots(len(results), 1, squeeze=False)[:, 0]
    for ax, (label, r) in zip(axes, results, strict=True):
        extent = (r.x[0] * 1e3, r.x[-1] * 1e3, r.y[0] * 1e3, r.y[-1] * 1e3)
        image = ax.imshow(
            r.depth * 1e6, origin="lower", extent=extent, aspect="equal", cmap="viridis"
        )
        ax.set_title(label, fontsize=9)
        ax.set_ylabel("y (mm)")
        fig.colorbar(image, ax=ax, label="depth (um)", shrink=0.9)
    axes[-1].set_xlabel("x (mm)")
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def plot_centrelines(results: Labelled, where: Region, path: str | Path, title: str = "") -> Path:
    """Centreline depth normalised to its maximum in the region, region shaded (Fig. 4.3)."""
    fig = Figure(figsize=(7.0, 3.4), layout="constrained")
    ax = fig.subplots()
    ax.axvspan(where.x_min * 1e3, where.x_max * 1e3, color="0.9", label=f"region: {where.name}")
    for label, r in results:
        inside = (r.x >= where.x_min - 1e-9) & (r.x <= where.x_max + 1e-9)
        top = float(r.centreline[inside].max()) or 1.0
        ax.plot(r.x * 1e3, r.centreline / top, label=label)
    return _finish_line_plot(
        fig, ax, path, title, "x (mm)", "depth / max depth in region", loc="lower center"
    )


def plot_mean_depths(
    results: Labelled, path: str | Path, title: str = "", target: float | None = None
) -> Path:
    """Mean depth across the part at each x (Figs 4.10, 4.18, 4.25); ``target`` in m."""
    fig = Figure(figsize=(7.0, 3.4), layout="constrained")
    ax = fig.subplots()
    for label, r in results:
        ax.plot(r.x * 1e3, r.mean_depth_profile() * 1e6, label=label)
    if target is not None:
        ax.axhline(target * 1e6, color="k", linestyle=":", label="depth promised")
    return _finish_line_plot(
        fig, ax, path, title, "x (mm)", "mean depth across the part (um)", loc="lower center"
    )


def plot_forces(results: Labelled, path: str | Path, title: str = "") -> Path:
    """Force over time, coloured by contact case (Figs 4.17, 4.24)."""
    fig = Figure(figsize=(7.0, 3.4), layout="constrained")
    ax = fig.subplots()
    seen: set[ContactCase] = set()
    for label, r in results:
        ax.plot(r.t, r.force, color="0.6", linewidth=0.8, zorder=1)
        for case in r.cases_visited:
            mask = r.case == int(case)
            ax.scatter(
                r.t[mask],
                r.force[mask],
                s=2,
                color=_CASE_COLOURS[case],
                label=_case_name(case) if case not in seen else None,
                zorder=2,
            )
            seen.add(case)
        ax.annotate(label, (r.t[np.argmax(r.force)], float(r.force.max())), fontsize=7)
    return _finish_line_plot(
        fig, ax, path, title, "t (s)", "contact force (N)", markerscale=4, loc="lower right"
    )


def plot_tool_comparison(
    rows: Sequence[tuple[str, tuple[str, SimulationResult], tuple[str, SimulationResult], Region]],
    path: str | Path,
    title: str = "",
) -> Path:
    """Constant force against depth control, one row per part: the two depth maps (one
    colour scale per row) and the two centrelines, each normalised to its maximum in the
    region (shaded), as thesis Table 4.1 measures them.

    ``rows`` holds ``(part label, (label, force result), (label, depth result), region)``.
    """
    fig = Figure(figsize=(13.0, 2.3 * len(rows) + 0.7), layout="constrained")
    axes = fig.subplots(len(rows), 3, squeeze=False, width_ratios=(1.0, 1.0, 0.9))
    for (part, force, depth, where), (ax_f, ax_d, ax_c) in zip(rows, axes, strict=True):
        top = max(float(force[1].depth.max()), float(depth[1].depth.max())) * 1e6
        image = None
        for ax, (label, r) in ((ax_f, force), (ax_d, depth)):
            extent = (r.x[0] * 1e3, r.x[-1] * 1e3, r.y[0] * 1e3, r.y[-1] * 1e3)
            image = ax.imshow(
                r.depth * 1e6, origin="lower", extent=extent, aspect="equal", cmap="viridis",
                vmin=0.0, vmax=top,
            )  # fmt: skip
            ax.set_title(f"{part}\n{label}", fontsize=8)
            ax.set_ylabel("y (mm)", fontsize=8)
            ax.tick_params(labelsize=7)
        assert image is not None
        fig.colorbar(image, ax=[ax_f, ax_d], label="depth (um)", shrink=0.9)
        ax_c.axvspan(where.x_min * 1e3, where.x_max * 1e3, color="0.92")
        for (label, r), style in ((force, "-"), (depth, "--")):
            inside = (r.x >= where.x_min - 1e-9) & (r.x <= where.x_max + 1e-9)
            peak = float(r.centreline[inside].max()) or 1.0
            ax_c.plot(r.x * 1e3, r.centreline / peak, style, label=label)
        ax_c.set_ylim(0.0, 1.05)
        ax_c.set_ylabel("depth / max", fontsize=8)
        ax_c.tick_params(labelsize=7)
        ax_c.legend(fontsize=7, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("x (mm)", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path)
