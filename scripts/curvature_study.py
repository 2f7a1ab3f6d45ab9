"""How well do scans give curvature? Errors of the fit against neighbourhood radius and noise.

Synthetic scans of surfaces whose curvatures are known exactly (teleosand.geometry.synthetic)
are sampled like a consumer depth camera sees a part: one return per 1 mm on the part (an
Intel RealSense L515 at 0.5 m gives 0.7-1 mm), the camera 0.5 m above the part, each return
displaced along its viewing ray by Gaussian noise of standard deviation ``sigma`` at 0.5 m,
growing with the square of the range. At evaluation points the estimates of
``PointCloudCurvature`` are compared with the analytic values:

- sphere R = 500 mm (k = 2 1/m), cylinder R = 750 mm (1.33, 0), the ellipsoid with semi-axes
  400 x 600 x 300 mm (1.88, 0.83 at the apex), the saddle z = -(1.5 x^2 - y^2) / 2, at 17
  points within 60 mm of the apex (the apex and 16 random ones);
- the thesis's variable-curvature part (teleosand.sim.VariableCurvaturePart, 0.885 -> 2 1/m
  along x, as a surface whose centreline has exactly those curvatures), at 9 points of its
  centreline from x = -100 to +100 mm.

Reported per surface, noise and radius: the RMS error of k1 and k2 together (1/m and % of the
RMS of the true k1), the RMS error of the k1 direction (deg; where k1 - k2 > 0.2 1/m), the
share of rejected estimates, and how the reported standard error compares with the observed
error. Three noise realisations per cell.

Run::

    .venv/bin/python scripts/curvature_study.py [--out out/curvature_study.png] [--json FILE]
        [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from teleosand.geometry import DEFAULT_RADIUS, PointCloudCurvature
from teleosand.geometry.synthetic import (
    Cylinder,
    DepthCamera,
    Ellipsoid,
    Quadric,
    Sphere,
    Surface,
    surface_of,
)
from teleosand.parts import VariableCurvaturePart

RADII = (0.020, 0.030, 0.040, 0.050, 0.060, 0.080)
NOISES = (0.0, 0.5e-3, 1.0e-3, 2.0e-3)
SEEDS = 3


@dataclass(frozen=True)
class Case:
    name: str
    surface: Surface
    half_x: float
    half_y: float
    queries: np.ndarray  # (n, 2) x, y of the evaluation points, m


def cases() -> list[Case]:
    rng = np.random.default_rng(20240607)
    around = np.vstack([[0.0, 0.0], rng.uniform(-0.06, 0.06, (16, 2))])
    centreline = np.column_stack([np.linspace(-0.1, 0.1, 9), np.zeros(9)])
    return [
        Case("sphere", Sphere(0.5), 0.15, 0.15, around),
        Case("cylinder", Cylinder(0.75), 0.15, 0.15, around),
        Case("ellipsoid", Ellipsoid(0.4, 0.6, 0.3), 0.15, 0.15, around),
        Case("saddle", Quadric(1.5, -1.0), 0.15, 0.15, around),
        Case("variable", surface_of(VariableCurvaturePart(0.25, 0.06)), 0.225, 0.1, centreline),
    ]


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between axes (sign-free), deg."""
    c = np.abs(np.sum(a * b, axis=-1)) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.degrees(np.arccos(np.clip(c, 0.0, 1.0)))


def run_cell(
    case: Case, sigma: float, radii: tuple[float, ...], seeds: int
) -> list[dict[str, Any]]:
    """Errors at every radius for one surface and noise level."""
    truth = case.surface.principal(case.queries[:, 0], case.queries[:, 1])
    z = case.surface.height(case.queries[:, 0], case.queries[:, 1])
    q = np.column_stack([case.queries, z])
    per_radius: dict[float, dict[str, list[Any]]] = {
        r: {"dk": [], "dir": [], "std": [], "rejected": []} for r in radii
    }
    cam = DepthCamera(sigma=sigma)
    for seed in range(seeds):
        cloud = cam.scan(case.surface, case.half_x, case.half_y, rng=np.random.default_rng(seed))
        for r in radii:
            est = PointCloudCurvature(cloud, r).at_many(q, parallel=False)
            ok = est.ok
            cell = per_radius[r]
            cell["rejected"].append(int((~ok).sum()))
            dk = np.concatenate([est.k1[ok] - truth.k1[ok], est.k2[ok] - truth.k2[ok]])
            cell["dk"].append(dk)
            cell["std"].append(np.concatenate([est.k1_std[ok], est.k2_std[ok]]))
            aniso = ok & (truth.k1 - truth.k2 > 0.2)
            cell["dir"].append(_angle_deg(est.k1_direction[aniso], truth.k1_direction[aniso]))
    k_scale = float(np.sqrt(np.mean(truth.k1**2)))
    rows = []
    for r in radii:
        cell = per_radius[r]
        dk = np.concatenate(cell["dk"])
        std = np.concatenate(cell["std"])
        d = np.concatenate(cell["dir"])
        rms = float(np.sqrt(np.mean(dk**2))) if dk.size else math.nan
        rows.append(
            {
                "surface": case.name,
                "label": case.surface.label,
                "sigma_m": sigma,
                "radius_m": r,
                "k_rms": rms,
                "k_rms_percent": 100.0 * rms / k_scale,
                "k_max": float(np.max(np.abs(dk))) if dk.size else math.nan,
                "k_bias": float(np.mean(dk)) if dk.size else math.nan,
                "direction_rms_deg": float(np.sqrt(np.mean(d**2))) if d.size else math.nan,
                "reported_std_rms": float(np.sqrt(np.mean(std**2))) if std.size else math.nan,
                "rejected": int(sum(cell["rejected"])),
                "estimates": int(seeds * case.queries.shape[0]),
            }
        )
    return rows


def table(rows: list[dict[str, Any]], radii: tuple[float, ...], key: str, fmt: str) -> str:
    head = f"{'surface':<10}{'noise':>7}  " + "".join(f"{r * 1e3:>8.0f}mm" for r in radii)
    lines = [head]
    for name in dict.fromkeys(r["surface"] for r in rows):
        for sigma in dict.fromkeys(r["sigma_m"] for r in rows):
            cells = {
                r["radius_m"]: r for r in rows if r["surface"] == name and r["sigma_m"] == sigma
            }
            vals = "".join(f"{fmt.format(cells[r][key]):>10}" for r in radii)
            lines.append(f"{name:<10}{sigma * 1e3:>5.1f}mm  {vals}")
    return "\n".join(lines)


def figure(rows: list[dict[str, Any]], radii: tuple[float, ...], path: Path) -> None:
    names = list(dict.fromkeys(r["surface"] for r in rows))
    sigmas = list(dict.fromkeys(r["sigma_m"] for r in rows))
    fig = Figure(figsize=(13, 7.5), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 3)
    mm = [r * 1e3 for r in radii]
    for ax, name in zip(axes.ravel(), names, strict=False):
        for sigma in sigmas:
            ys = [
                next(
                    x["k_rms"]
                    for x in rows
                    if x["surface"] == name and x["sigma_m"] == sigma and x["radius_m"] == r
                )
                for r in radii
            ]
            ax.semilogy(mm, ys, "o-", label=f"noise {sigma * 1e3:g} mm")
        ax.set_title(next(x["label"] for x in rows if x["surface"] == name), fontsize=8)
        ax.axvline(DEFAULT_RADIUS * 1e3, color="0.5", linestyle=":", linewidth=1)
        ax.set_xlabel("neighbourhood radius (mm)")
        ax.set_ylabel("RMS error of k1, k2 (1/m)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    ax = axes.ravel()[-1]
    for sigma in sigmas:
        for name, style in (("ellipsoid", "o-"), ("saddle", "s--"), ("variable", "^:")):
            ys = [
                next(
                    x["direction_rms_deg"]
                    for x in rows
                    if x["surface"] == name and x["sigma_m"] == sigma and x["radius_m"] == r
                )
                for r in radii
            ]
            ax.semilogy(mm, ys, style, label=f"{name}, {sigma * 1e3:g} mm", markersize=4)
    ax.set_title("k1 direction", fontsize=9)
    ax.set_xlabel("neighbourhood radius (mm)")
    ax.set_ylabel("RMS angle error (deg)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    fig.suptitle(
        "Curvature from synthetic depth scans: 1 mm spacing, camera 0.5 m above, "
        "noise along the ray (1 sigma at 0.5 m, ~range^2)",
        fontsize=10,
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--out", default="out/curvature_study.png", help="PNG to write")
    parser.add_argument("--json", help="write the rows as JSON to this file")
    parser.add_argument("--quick", action="store_true", help="one seed, three radii")
    args = parser.parse_args()
    radii = (0.02, 0.04, 0.06) if args.quick else RADII
    seeds = 1 if args.quick else SEEDS
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    for case in cases():
        for sigma in NOISES:
            rows.extend(run_cell(case, sigma, radii, seeds))
    print(
        "Curvature errors on synthetic depth scans (1 mm spacing; noise = 1 sigma along the ray "
        "at 0.5 m, ~range^2)\n"
    )
    print("RMS error of k1 and k2, 1/m")
    print(table(rows, radii, "k_rms", "{:.4f}"))
    print("\nRMS error of k1 and k2, % of the RMS true k1")
    print(table(rows, radii, "k_rms_percent", "{:.2f}"))
    print("\nRMS error of the k1 direction, deg (where k1 - k2 > 0.2 1/m)")
    print(table([r for r in rows if r["surface"] != "sphere"], radii, "direction_rms_deg",
                "{:.2f}"))  # fmt: skip
    print("\nreported standard error (RMS) / observed RMS error")
    ratio = [
        dict(r, ratio=r["reported_std_rms"] / r["k_rms"] if r["k_rms"] > 0 else math.nan)
        for r in rows
        if r["sigma_m"] > 0
    ]
    print(table(ratio, radii, "ratio", "{:.2f}"))
    rejected = sum(r["rejected"] for r in rows)
    print(f"\nrejected estimates: {rejected} of {sum(r['estimates'] for r in rows)}")
    figure(rows, radii, Path(args.out))
    print(f"figure: {args.out}   ({time.perf_counter() - t0:.1f} s)")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
