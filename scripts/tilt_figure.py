"""The pressure under a rigid pad pressed by a force and a growing moment, with lift-off.

Top row: the 88 mm round pad of the thesis-flat preset at 40 N with the centre of pressure
moved 0, R/4 (the onset of lift-off), R/2 and 3R/4 along x; bottom row: a 93 x 46 mm
rectangular face at 40 N, the centre of pressure moved along the diagonal. Each panel shows
the pressure (kPa, one colour scale per row), the lift-off line (dashed), the centre of
pressure (cross) and the contact share; a last column plots the contact share and the
largest pressure against the centre of pressure's distance.

Run from the repository root (matplotlib is in the [plots] extra)::

    .venv/bin/python scripts/tilt_figure.py [--out docs/img/tilt-pressure.png]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from teleosand.extras import require
from teleosand.removal import Sander
from teleosand.removal.tilt import contact_for_moments

PAD = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
RECT = (0.093, 0.046)
FORCE = 40.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/img/tilt-pressure.png", help="PNG to write")
    args = parser.parse_args()
    plt = require("plots", "matplotlib.pyplot")
    R = PAD.pad_radius
    rows = {
        "round": [(e * R, 0.0) for e in (0.0, 0.25, 0.5, 0.75)],
        "rectangle": [(t * RECT[0] / 2, t * RECT[1] / 2) for t in (0.0, 1.0 / 3.0, 0.55, 0.75)],
    }
    fig, axes = plt.subplots(2, 5, figsize=(17, 6.6), layout="constrained")
    vmax = [0.0, 0.0]
    panels = []
    for row, (kind, points) in enumerate(rows.items()):
        rect = None if kind == "round" else RECT
        half_x = R if rect is None else rect[0] / 2
        half_y = R if rect is None else rect[1] / 2
        gx = np.linspace(-half_x, half_x, 401)
        gy = np.linspace(-half_y, half_y, int(401 * half_y / half_x) | 1)
        xx, yy = np.meshgrid(gx, gy)
        for col, (ex, ey) in enumerate(points):
            c = contact_for_moments(FORCE, ey * FORCE, -ex * FORCE, sander=PAD, rectangle=rect,
                                    beyond_model="flag")  # fmt: skip
            p = c.pressure(xx, yy) / 1e3
            if rect is None:
                p = np.where(xx**2 + yy**2 <= R * R, p, np.nan)
            vmax[row] = max(vmax[row], float(np.nanmax(p)))
            panels.append((row, axes[row, col], gx, gy, p, c, rect))
    meshes = {}
    for row, ax, gx, gy, p, c, rect in panels:
        meshes[row] = ax.pcolormesh(gx * 1e3, gy * 1e3, p, vmin=0.0, vmax=vmax[row], cmap="viridis")
        if rect is None:
            t = np.linspace(0, 2 * math.pi, 200)
            ax.plot(R * 1e3 * np.cos(t), R * 1e3 * np.sin(t), "k", lw=0.8)
        else:
            hx, hy = rect[0] / 2 * 1e3, rect[1] / 2 * 1e3
            ax.plot([-hx, hx, hx, -hx, -hx], [-hy, -hy, hy, hy, -hy], "k", lw=0.8)
        line = c.lift_line
        if line is not None:
            angle, distance = line
            n = np.array([math.cos(angle), math.sin(angle)])
            foot = -distance * n
            s = np.linspace(-0.1, 0.1, 2)
            ax.plot((foot[0] - s * n[1]) * 1e3, (foot[1] + s * n[0]) * 1e3, "w--", lw=1.2)
        cx, cy = c.centre_of_pressure
        ax.plot(cx * 1e3, cy * 1e3, "r+", ms=12, mew=2)
        lim_x = (gx[0] * 1e3 * 1.05, gx[-1] * 1e3 * 1.05)
        lim_y = (gy[0] * 1e3 * 1.05, gy[-1] * 1e3 * 1.05)
        ax.set_xlim(*lim_x)
        ax.set_ylim(*lim_y)
        ax.set_aspect("equal")
        ax.set_title(
            f"CoP ({cx * 1e3:.1f}, {cy * 1e3:.1f}) mm\ncontact {100 * c.contact_share:.1f} %, "
            f"max {c.max_pressure / 1e3:.0f} kPa",
            fontsize=9,
        )
        ax.set_xlabel("x, mm")
    axes[0, 0].set_ylabel("round 88 mm pad\ny, mm")
    axes[1, 0].set_ylabel("93 x 46 mm face\ny, mm")
    for row, mesh in meshes.items():
        fig.colorbar(mesh, ax=axes[row, :4], label="pressure, kPa", shrink=0.9)
    for row, kind in enumerate(rows):
        ax = axes[row, 4]
        rect = None if kind == "round" else RECT
        edge = R if rect is None else math.hypot(*rect) / 2
        t = np.linspace(0.0, 0.95, 200)
        share, peak = [], []
        for f in t:
            if rect is None:
                ex, ey = f * R, 0.0
            else:
                ex, ey = f * rect[0] / 2, f * rect[1] / 2
            c = contact_for_moments(FORCE, ey * FORCE, -ex * FORCE, sander=PAD, rectangle=rect,
                                    beyond_model="flag")  # fmt: skip
            share.append(c.contact_share)
            peak.append(c.max_pressure / 1e3)
        ax.plot(t * edge * 1e3, share, "C0")
        ax.set_ylabel("contact share", color="C0")
        ax.set_xlabel("distance of the centre of pressure, mm")
        twin = ax.twinx()
        twin.semilogy(t * edge * 1e3, peak, "C3")
        twin.set_ylabel("largest pressure, kPa", color="C3")
        ax.set_title(f"{FORCE:.0f} N, CoP moved {'along x' if rect is None else 'diagonally'}",
                     fontsize=9)  # fmt: skip
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
