"""Figures of a teleoperation run."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..control import SAFE_REASONS
from ..extras import optional_imports
from .loop import REASONS

if TYPE_CHECKING:
    from .run import TeleopRun


def plot_teleop(run: TeleopRun, path: str | Path, title: str = "") -> Path:
    """A PNG of the run: removal map, centreline, speed and force, stationary probability."""
    with optional_imports("plots"):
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
    # the pad lifted: every reason of the safe state, the surface reached included
    safe = np.isin(s["reason"], [REASONS.index(r) for r in REASONS if r in SAFE_REASONS])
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
    axes[3].plot(t, s["stationary_p"], label="P(stationary), filtered")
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
