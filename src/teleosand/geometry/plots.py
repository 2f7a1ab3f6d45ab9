"""Figures of curvature estimated over a scan: k1 and k2 maps with the principal directions.

Drawn with matplotlib's object interface (no pyplot, no global backend), as
:mod:`teleosand.sim.plots` does, so it is safe in servers and tests. Axes in mm, curvatures
in 1/m.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..extras import optional_imports
from .scanned import CurvatureGrid

with optional_imports("plots"):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

__all__ = ["plot_curvature_maps"]


def plot_curvature_maps(
    grid: CurvatureGrid,
    path: str | Path,
    title: str = "",
    *,
    marks: Sequence[tuple[float, float]] = (),
    arrows: int = 18,
    outline: tuple[float, float] | None = None,
) -> Path:
    """Two maps, k1 and k2, each with its principal direction drawn as short axes.

    A long, thin part's maps are stacked, so that each is wide enough to read.

    Parameters
    ----------
    grid : CurvatureGrid
        The estimates; rejected nodes are grey and hatched, their reasons counted in the
        title.
    path : str or Path
        PNG file to write; its folder is created.
    title : str
        Figure title.
    marks : sequence of (x, y)
        Points to mark, m (the query of ``teleosand curvature --at``).
    arrows : int
        About how many direction marks along the longer side.
    outline : (float, float), optional
        Length and width of the part, m, drawn as a dashed rectangle centred on the origin.
    """
    x_mm, y_mm = grid.x * 1e3, grid.y * 1e3
    step = max(1, round(max(grid.x.size, grid.y.size) / arrows))
    sub = (slice(None, None, step), slice(None, None, step))
    X, Y = np.meshgrid(x_mm, y_mm)
    angle2 = grid.k2_angle
    dirs = {
        "k1": (np.cos(angle2 + 0.5 * np.pi), np.sin(angle2 + 0.5 * np.pi)),
        "k2": (np.cos(angle2), np.sin(angle2)),
    }
    rejected = ~grid.ok
    span_x = max(x_mm[-1] - x_mm[0], 1e-9)
    aspect = (y_mm[-1] - y_mm[0]) / span_x
    # One map above the other when the part is long and thin, side by side otherwise.
    stacked = aspect < 0.6
    if stacked:
        size = (11.0, min(12.0, max(4.5, 2 * 8.5 * aspect + 2.6)))
    else:
        size = (12.0, max(3.5, 5.0 * aspect + 2.0))
    fig = Figure(figsize=size, constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1) if stacked else fig.subplots(1, 2)
    half = 0.5 * (x_mm[1] - x_mm[0] if x_mm.size > 1 else 1.0)
    for ax, name, field in ((axes[0], "k1", grid.k1), (axes[1], "k2", grid.k2)):
        # Colours span the part's own estimates (or the middle 98 % without an outline): the
        # rim's one-sided fits would otherwise wash out the variation the controller sees.
        inside = grid.ok & np.isfinite(field)
        if outline is not None:
            inside &= (np.abs(X) <= 0.5e3 * outline[0] + 1e-9) & (
                np.abs(Y) <= 0.5e3 * outline[1] + 1e-9
            )
        limits = {}
        if inside.any():
            lo, hi = np.percentile(field[inside], [0 if outline else 1, 100 if outline else 99])
            pad = max(0.05 * (hi - lo), 1e-3)
            limits = {"vmin": lo - pad, "vmax": hi + pad}
        mesh = ax.pcolormesh(X, Y, field, shading="nearest", cmap="viridis", **limits)
        fig.colorbar(mesh, ax=ax, label=f"{name} (1/m)", shrink=0.9, pad=0.01, extend="both")
        if rejected.any():
            ax.pcolormesh(X, Y, np.where(rejected, 1.0, np.nan), shading="nearest",
                          cmap="Greys", vmin=0.0, vmax=3.0)  # fmt: skip
            ax.contourf(X, Y, rejected.astype(float), levels=[0.5, 1.5], colors="none",
                        hatches=["xx"])  # fmt: skip
        u, v = dirs[name]
        ok = grid.ok[sub]
        ax.quiver(
            X[sub][ok], Y[sub][ok], u[sub][ok], v[sub][ok], pivot="middle", headwidth=0,
            headlength=0, headaxislength=0, color="white", scale=arrows * 1.1, width=0.003,
        )  # fmt: skip
        for mx, my in marks:
            ax.plot(mx * 1e3, my * 1e3, "r+", markersize=12, markeredgewidth=2)
        if outline is not None:
            lx, ly = 0.5e3 * outline[0], 0.5e3 * outline[1]
            ax.plot([-lx, lx, lx, -lx, -lx], [-ly, -ly, ly, ly, -ly], "--", color="tab:red",
                    linewidth=1.2, label="the part")  # fmt: skip
        ax.set_aspect("equal")
        ax.set_xlim(x_mm[0] - half, x_mm[-1] + half)
        ax.set_xlabel("x along the part (mm)")
        ax.set_ylabel("y across (mm)")
        ax.set_title(f"{name} (colour) and its principal direction (white)", fontsize=10)
    n_rej = int(rejected.sum())
    note = f"{int(grid.ok.sum())} estimates on a {grid.x.size} x {grid.y.size} grid"
    if n_rej:
        reasons = "; ".join(f"{why}: {n}" for why, n in grid.rejections().items())
        note += f", {n_rej} rejected (grey, hatched): {reasons}"
    note = "\n".join(textwrap.wrap(note, 150))
    title = "\n".join(textwrap.wrap(title, 150))
    fig.suptitle(f"{title}\n{note}" if title else note, fontsize=9)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    return p
