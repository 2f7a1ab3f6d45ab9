"""The depth near the end of a part when 30 % of the pad runs over it (thesis ch. 5).

One stroke at 0.1 m/s from 4 pad radii inside the end out to where 30 % of the pad's diameter
hangs over it (the pad centre 0.4 R inside the end), and back, on the 300 x 60 mm flat part of
ch. 5 and on the unconstrained curved part of sec. 4.2 (k = 2, 1.33 1/m, travel along the
k1 axis), with the 57 mm pad of the thesis-curved preset. Three force strategies:

- constant force, 18.5 N;
- depth control, 7 um, with the law of the contact cut by the end (what the controller does);
- depth control, 7 um, with the law of the uncut pad (the force as if the part went on);
- depth control, 7 um, with the stroke turning where the pad's rim reaches the end (no
  overhang), for comparison.

Every run is simulated with the contact cut by the end (teleosand.removal.overhang). The figure
shows the mean depth over the removal width along the part (the grid's counterpart of the
average depth the law holds) and the centreline depth near the end, and the force and the
pad's offset against the pad centre's position; the table prints them at chosen points.

Run from the repository root (matplotlib is in the [plots] extra; about 10 s)::

    .venv/bin/python scripts/overhang_depth.py [--out overhang-depth.png]
"""

from __future__ import annotations

import argparse

import numpy as np

from teleosand.extras import require
from teleosand.files.presets import load_preset
from teleosand.parts import ConstantCurvaturePart, FlatPart, Part
from teleosand.removal import force_for_depth
from teleosand.sim import (
    ConstantForce,
    DepthControl,
    GivenForces,
    Recorded,
    SimulationResult,
    Strategy,
    simulate,
)

PRESET = load_preset("thesis-curved")
PAD, PRESTON = PRESET.sander, PRESET.preston
R = PAD.pad_radius
LENGTH, WIDTH = 0.3, 0.06
SPEED = 0.1  # m/s
DEPTH, FORCE = 7e-6, 18.5
X_TURN = 0.5 * LENGTH - 0.4 * R  # 30 % of the pad over the end
X_START = X_TURN - 4.0 * R
PARTS: dict[str, Part] = {
    "flat": FlatPart(LENGTH, WIDTH),
    "curved": ConstantCurvaturePart(LENGTH, WIDTH, kx=2.0, ky=1.33),
}


def stroke(turn: float = X_TURN, rate: float = 2000.0) -> Recorded:
    """Out to ``turn`` (m) and back at constant speed."""
    n = round((turn - X_START) / SPEED * rate)
    out = np.linspace(X_START, turn, n + 1)
    x = np.concatenate([out, out[-2::-1]])
    t = np.arange(x.size) / rate
    return Recorded(t, x, np.zeros(x.size), name="stroke over the end and back")


def uncut_depth_control(part: Part, path: Recorded) -> GivenForces:
    """The forces of depth control that ignores the end: the law of the whole pad."""
    s = path.samples()
    c = part.curvature(s.x, s.y)
    # travel along x; the k2 direction is x (flat) or y (curved): heading 0 or pi/2
    heading = np.where(np.abs(c.k2_direction[:, 0]) > 0.5, 0.0, 0.5 * np.pi)
    r = force_for_depth(DEPTH, s.speed, c.k1, c.k2, heading, sander=PAD, preston=PRESTON)
    return GivenForces(np.asarray(r.force), "depth control, law of the uncut pad")


def run(part: Part, strategy: Strategy, path: Recorded) -> SimulationResult:
    return simulate(part, path, strategy, sander=PAD, preston=PRESTON, grid=0.25e-3,
                    max_overhang=0.3)  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="overhang-depth.png", help="PNG to write")
    args = parser.parse_args()
    plt = require("plots", "matplotlib.pyplot")
    path = stroke()
    results: dict[tuple[str, str], SimulationResult] = {}
    for name, part in PARTS.items():
        results[name, "constant force"] = run(part, ConstantForce(FORCE), path)
        results[name, "depth control, cut law"] = run(part, DepthControl(DEPTH), path)
        results[name, "depth control, uncut law"] = run(part, uncut_depth_control(part, path), path)
        results[name, "depth control, no overhang"] = run(
            part, DepthControl(DEPTH), stroke(0.5 * LENGTH - R)
        )

    probes = {
        "L/2-2R": 0.5 * LENGTH - 2.0 * R,
        "L/2-R": 0.5 * LENGTH - R,
        "L/2-0.5R": 0.5 * LENGTH - 0.5 * R,
        "L/2": 0.5 * LENGTH,
    }
    print(f"pad R = {R * 1e3:g} mm; turn at x = {X_TURN * 1e3:.2f} mm (30 % over the end)")
    print("mean depth over the removal width, um, at x =", ", ".join(probes))
    for (name, label), r in results.items():
        profile = r.mean_depth_profile()
        values = [profile[int(np.argmin(abs(r.x - x)))] * 1e6 for x in probes.values()]
        k = int(np.argmax(r.pad_x)) - 1  # the last sample before the turn, still moving
        print(
            f"  {name:6s} {label:28s} "
            + "  ".join(f"{v:6.3f}" for v in values)
            + f"   before the turn: force {r.force[k]:6.3f} N ({r.force[k] / r.force[0]:.4f} x),"
            f" offset {r.offset[k] / r.offset[0]:.3f} x that on the part"
        )

    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True, constrained_layout=True)
    for col, name in enumerate(PARTS):
        for label, style in (
            ("constant force", "-"),
            ("depth control, cut law", "-"),
            ("depth control, uncut law", "--"),
            ("depth control, no overhang", ":"),
        ):
            r = results[name, label]
            near = r.x >= X_START
            kw = {"label": label, "ls": style}
            axes[0, col].plot(r.x[near] * 1e3, r.mean_depth_profile()[near] * 1e6, **kw)
            axes[1, col].plot(r.x[near] * 1e3, r.centreline[near] * 1e6, **kw)
            out = slice(0, int(np.argmax(r.pad_x)))  # the outward half of the stroke
            axes[2, col].plot(r.pad_x[out] * 1e3, r.force[out], **kw)
        for ax in axes[:, col]:
            ax.axvline(LENGTH * 500, color="k", lw=0.8)
            ax.axvline(X_TURN * 1e3, color="0.6", lw=0.8, ls=":")
            ax.grid(alpha=0.3)
        axes[0, col].set_title(f"{PARTS[name].label}")
        axes[0, col].axhline(2 * DEPTH * 1e6, color="0.5", lw=0.8, ls="--")
    axes[0, 0].set_ylabel("mean depth over width, um")
    axes[1, 0].set_ylabel("centreline depth, um")
    axes[2, 0].set_ylabel("force on the outward pass, N")
    for ax in axes[2]:
        ax.set_xlabel("x along the part (pad centre in the bottom row), mm")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(
        "Stroke over the end and back at 0.1 m/s, 30 % of the 57 mm pad over the end "
        "(end of the part: black line; turn of the pad centre: grey dotted line)",
        fontsize=10,
    )
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
