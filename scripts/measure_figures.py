"""Figures of the measurements page: synthetic coupons beside the simulation of their runs.

Two coupons, as a drop indicator reads them (every 0.25 in off a ruler, 0.0001 in resolution,
1 um of noise): one sanded with constant force and 1.15 times the Preston coefficient
(table41-flat-force), one with depth control and 10 % more pressure towards +x, as the
thesis's gimbal gave (table41-flat-depth), compared with the FFT filter at 0.05 per mm. Each
coupon is written as a centreline file and compared by ``teleosand measure``.

Run: ``.venv/bin/python scripts/measure_figures.py [--out docs/img]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from teleosand.cli import main as teleosand
from teleosand.files.measurement import write_profile
from teleosand.files.scenario import load_builtin
from teleosand.sim.measured import MeasuredProfile

INCH = 0.0254
KP = 1.362e-9  # thesis ch. 4, m s^2/kg


def _coupon(name: str, overrides: list[str], tilt: float, seed: int, what: str) -> MeasuredProfile:
    result = load_builtin(name, overrides).run(centreline_only=True)
    x = np.arange(-5.5, 5.5001, 0.25) * INCH
    rng = np.random.default_rng(seed)
    depth = np.interp(x, result.x, result.centreline) * (1.0 + tilt * x / 0.1)
    depth = depth + rng.normal(0.0, 1e-6, x.size)
    depth = np.round(depth / (1e-4 * INCH)) * 1e-4 * INCH  # the indicator's resolution
    return MeasuredProfile(x, depth, resolution=1e-4 * INCH, source=f"synthetic coupon, {what}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/img")
    args = parser.parse_args()
    out = Path(args.out)
    cases = [
        ("table41-flat-force", [f"preston={1.15 * KP!r}"], 0.0, [], "measure-flat-force.png",
         "1.15 x the Preston coefficient"),
        ("table41-flat-depth", [], 0.1, ["--filter", "0.05/mm"], "measure-flat-depth.png",
         "10 % more pressure at x = 100 mm"),
    ]  # fmt: skip
    for seed, (name, overrides, tilt, options, png, what) in enumerate(cases):
        csv = out / png.replace(".png", ".csv")
        write_profile(csv, _coupon(name, overrides, tilt, seed, what))
        teleosand(["measure", str(csv), "--against", name, "--figure", str(out / png), *options])
        csv.unlink()


if __name__ == "__main__":
    main()
