"""Latency of the tilted pad's contact: scalar solves on flat parts, and the curved path.

Each flat case is timed three ways in the same run: the public function
(``contact_for_moments`` / ``contact_for_tilt``, with its checks and named result), the
compiled kernel alone, and a baseline that solves the same three equations (force and two
moments) with the same closed-form region moments by ``scipy.optimize.root`` (MINPACK's
hybrid method), the general-purpose way. The level law's bound call on a flat part
(``BoundLaw.depth_for_force``) is timed beside them as the reference of a call the
controller already makes every tick. The target is at most 10 us per scalar solve on flat
parts.

Run: ``.venv/bin/python benchmarks/bench_tilt.py [--json]``.
"""

from __future__ import annotations

import argparse
import platform

import numpy as np
from scipy.optimize import root

from _report import add_json_option, write_json
from bench_law import per_call_us
from teleosand.removal import BoundLaw, Sander
from teleosand.removal import _tilt_kernels as kernels
from teleosand.removal.tilt import (
    contact_for_moments,
    contact_for_tilt,
    contact_on_curved,
    depth_for_force_tilted,
)

PAD = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
CURVED_PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
RECT = (0.093, 0.046)
KP = 1.362e-9

# (force N, M_x N m, M_y N m, rectangle)
MOMENT_CASES = {
    "round_full": (40.0, 0.05, -0.1, None),
    "round_lift_off": (30.0, 0.6, 0.5, None),
    "rectangle_full": (40.0, 0.02, -0.1, RECT),
    "rectangle_lift_off": (30.0, 0.25, -0.6, RECT),
}


def scipy_baseline(F: float, mx: float, my: float, rectangle: tuple[float, float] | None) -> None:
    """The plane by MINPACK's hybrid root on the resultant's three equations."""
    kind, p1, p2 = (
        (kernels.ROUND, PAD.pad_radius, 0.0)
        if rectangle is None
        else (kernels.RECTANGLE, rectangle[0], rectangle[1])
    )
    load = F / PAD.stiffness
    ex, ey = -my / F, mx / F
    z0 = load / kernels.pad_area(kind, p1, p2)

    def residual(u: np.ndarray) -> list[float]:
        d, a, b = u * z0
        A, sx, sy, sxx, sxy, syy = kernels.moments(kind, p1, p2, d, a, b)
        f = d * A + a * sx + b * sy
        return [
            f / load - 1.0,
            (d * sx + a * sxx + b * sxy) / load - ex,
            (d * sy + a * sxy + b * syy) / load - ey,
        ]

    sol = root(residual, np.array([1.0, 0.0, 0.0]), method="hybr", options={"xtol": 1e-13})
    if not sol.success:
        raise RuntimeError(f"the baseline failed: {sol.message}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_json_option(parser)
    args = parser.parse_args()

    level = BoundLaw(PAD, KP)
    reference = per_call_us(lambda: level.depth_for_force(40.0, 0.1, 0.0, 0.0, 0.0))
    flat: dict[str, dict[str, object]] = {}
    for name, (F, mx, my, rect) in MOMENT_CASES.items():
        c = contact_for_moments(F, mx, my, sander=PAD, rectangle=rect)
        if c.full_contact != name.endswith("full"):
            raise RuntimeError(f"benchmark point {name} has full_contact={c.full_contact}")
        kind, p1, p2 = (
            (kernels.ROUND, PAD.pad_radius, 0.0) if rect is None else (kernels.RECTANGLE, *rect)
        )
        ex, ey = -my / F, mx / F
        public = per_call_us(
            lambda F=F, mx=mx, my=my, rect=rect: contact_for_moments(
                F, mx, my, sander=PAD, rectangle=rect
            )
        )
        kernel = per_call_us(
            lambda kind=kind, p1=p1, p2=p2, ex=ex, ey=ey: kernels.solve_wrench(kind, p1, p2, ex, ey)
        )
        base = per_call_us(
            lambda F=F, mx=mx, my=my, rect=rect: scipy_baseline(F, mx, my, rect), seconds=0.3
        )
        flat[name] = {
            "public_us": round(public, 2),
            "kernel_us": round(kernel, 2),
            "scipy_root_us": round(base, 1),
            "speedup_vs_scipy_root": round(base / public, 1),
            "vs_level_law_call": round(public / reference, 2),
        }
    tilt = per_call_us(lambda: contact_for_tilt(30.0, 1e-3, -2e-3, sander=PAD))
    removal = per_call_us(
        lambda: depth_for_force_tilted(30.0, 0.1, moments=(0.6, 0.5), sander=PAD, preston=KP)
    )
    curved_tilt = per_call_us(
        lambda: contact_on_curved(20.0, 2.0, 1.33, tilt=(0.0, 0.002), sander=CURVED_PAD),
        seconds=0.5,
    )
    curved_moments = per_call_us(
        lambda: contact_on_curved(20.0, 2.0, 1.33, moments=(0.05, -0.08), sander=CURVED_PAD),
        seconds=0.5,
    )
    figures = {
        "machine": platform.processor() or platform.machine(),
        "level_law_flat_call_us": round(reference, 2),
        "contact_for_moments": flat,
        "contact_for_tilt_us": round(tilt, 2),
        "depth_for_force_tilted_us": round(removal, 2),
        "curved_tilt_us": round(curved_tilt, 1),
        "curved_moments_us": round(curved_moments, 1),
    }
    if args.json:
        write_json(figures, args.json)
        return
    print(f"level law, flat part (reference): {reference:.2f} us per call")
    for name, row in flat.items():
        print(
            f"{name:>20}: {row['public_us']} us public, {row['kernel_us']} us kernel, "
            f"{row['scipy_root_us']} us scipy root ({row['speedup_vs_scipy_root']}x), "
            f"{row['vs_level_law_call']}x the level law's call"
        )
    print(f"contact_for_tilt: {tilt:.2f} us; depth_for_force_tilted: {removal:.2f} us")
    print(f"curved, at a tilt: {curved_tilt:.0f} us; at moments: {curved_moments:.0f} us")


if __name__ == "__main__":
    main()
