"""Figure: the contact region of a rectangular pad on a cylinder at several headings.

For a 114 x 102 mm palm-sander pad held with its length along the travel on a cylinder of
radius 0.2 m (k1 = 5 1/m), at one force, the pressure over the pad and the removal width
perpendicular to travel that the law reports, for travel at 0, 30, 60 and 90 degrees to the
cylinder's axis.

Run: ``.venv/bin/python scripts/tool_contact_figure.py [--out docs/img/tool-contact.png]``.
"""

from __future__ import annotations

import argparse
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from teleosand.removal import OrbitalMotion, RectangularPad, Tool, ToolLaw

FORCE = 30.0  # N
K1 = 5.0  # 1/m


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/img/tool-contact.png")
    args = parser.parse_args()
    pad = RectangularPad(0.114, 0.102)
    tool = Tool(pad, OrbitalMotion(0.0012, 1200.0), 672e3, 0.009)
    law = ToolLaw(tool, 1.362e-9)
    a, b = pad.length / 2, pad.width / 2
    u, v = np.meshgrid(np.linspace(-a, a, 400), np.linspace(-b, b, 360))
    fig, axes = plt.subplots(1, 4, figsize=(13, 3.6), constrained_layout=True)
    for ax, deg in zip(axes, (0, 30, 60, 90), strict=True):
        heading = math.radians(deg)
        r = law.depth_for_force(FORCE, 0.1, K1, 0.0, heading)
        offset = r.compression  # a cylinder's lowest point under the pad is at height 0
        # pad frame: u along travel (the pad's length), v across; the part's axis at -heading
        y = u * math.sin(heading) + v * math.cos(heading)
        p = tool.stiffness * np.maximum(offset - 0.5 * K1 * y * y, 0.0) / 1e3
        im = ax.pcolormesh(u * 1e3, v * 1e3, p, shading="auto", cmap="viridis")
        ax.set_aspect("equal")
        ax.set_title(f"travel {deg}° to the axis\nwidth {r.width * 1e3:.1f} mm, "
                     f"{r.depth * 1e6:.2f} µm")  # fmt: skip
        ax.annotate("", xy=(a * 1e3, -b * 1e3 - 8), xytext=(-a * 1e3, -b * 1e3 - 8),
                    arrowprops={"arrowstyle": "->"}, annotation_clip=False)  # fmt: skip
        ax.set_xlabel("u (travel), mm")
        ax.set_ylim(-b * 1e3 - 12, b * 1e3 + 2)
    axes[0].set_ylabel("v, mm")
    fig.colorbar(im, ax=axes, label="pressure, kPa", shrink=0.8)
    fig.suptitle(f"114 x 102 mm pad, {FORCE:.0f} N on a cylinder of radius {1 / K1:.1f} m")
    fig.savefig(args.out, dpi=110)
    print(args.out)


if __name__ == "__main__":
    main()
