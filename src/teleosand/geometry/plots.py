"""Figures of curvature estimated over a scan: k1 and k2 maps with the principal directions.

Drawn with matplotlib's object interface (no pyplot, no global backend), as
:mod:`teleosand.sim.plots` does, so it is safe in servers and tests. Axes in mm, curvatures
in 1/m.
"""

from __future__ import annotations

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
) -> Path:
    """Two maps, k1 and k2, each with its principal direction drawn as short axes.

    Parameters
    ----------
    grid : CurvatureGrid
        The estimates (rejected nodes are left blank).
    path : str or Path
        PNG file to write; its folder is created.
    title : str
        Figure title.
    marks : sequence of (x, y)
        Points to mark, m (the query of ``teleosand curvature --at``).
    arrows : int
        About how many direction marks along the longer side.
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
    aspect = (y_mm[-1] - y_mm[0]) / max(x_mm[-1] - x_mm[0], 1e-9)
    fig = Figure(figsize=(12.0, max(3.0, 5.5 * aspect + 1.5)), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    for ax, name, field in ((axes[0], "k1", grid.k1), (axes[1], "k2", grid.k2)):
        mesh = ax.pcolormesh(X, Y, field, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=f"{name} (1/m)", shrink=0.85)
        u, v = dirs[name]
        ax.quiver(
            X[sub], Y[sub], u[sub], v[sub], pivot="middle", headwidth=0, headlength=0,
            headaxislength=0, color="white", scale=arrows * 1.3, width=0.004,
        )  # fmt: skip
        for mx, my in marks:
            ax.plot(mx * 1e3, my * 1e3, "r+", markersize=12, markeredgewidth=2)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_title(f"{name} and its principal direction", fontsize=10)
    rejected = int((~grid.ok).sum())
    note = f"{grid.ok.sum()} estimates" + (f", {rejected} rejected (blank)" if rejected else "")
    fig.suptitle(f"{title}\n{note}" if title else note, fontsize=10)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    return p
