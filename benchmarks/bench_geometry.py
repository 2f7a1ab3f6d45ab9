"""Benchmark of the geometry layer: building a ScannedPart's grid, and querying it.

The scan: 300 x 300 mm at 1 mm spacing (90 601 points, an L515 at 0.5 m), 1 mm depth noise.

Grid build. ``ScannedPart`` fits every node from the neighbours' weighted moments in one
compiled pass (``teleosand.geometry._kernels``), nodes shared among numba's threads. The
baseline, run here on a sample of the same nodes, is the first implementation: per node a
KD-tree ball query, a PCA by ``eigh`` and two ``numpy.linalg.lstsq`` quadric fits over the
neighbours (kept verbatim below). Reported: nodes/s of both and the ratio.

Runtime query. ``ScannedPart.curvature(x, y)`` with scalar floats (the controller asks once per
tick; target <= 50 us), the same query as arrays, and the baseline of a direct fit per query
(``ScannedPart.fit_at``), with the ratio.

Compilation is excluded: numba caches the kernels on disk, and a warm-up call runs first.

Run::

    .venv/bin/python benchmarks/bench_geometry.py [--json FILE] [--quick]
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from typing import Any

import numba
import numpy as np
from scipy.spatial import cKDTree

from _report import add_json_option, write_json
from teleosand.geometry import DEFAULT_RADIUS, DEFAULT_SPACING, ScannedPart
from teleosand.geometry.synthetic import DepthCamera, Quadric

TARGET_QUERY_US = 50.0
HALF = 0.15  # m: the 300 x 300 mm scan


def baseline_fit(nbrs: np.ndarray, q: np.ndarray, radius: float) -> tuple[float, float]:
    """The first implementation's fit at one node (k1, k2), as it was."""

    def quadric(normal: np.ndarray, t1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t2 = np.cross(normal, t1)
        local = nbrs - q
        u, v, w = local @ t1, local @ t2, local @ normal
        sw = np.exp(-0.25 * (u * u + v * v) / (0.5 * radius) ** 2)
        design = np.column_stack([u * u, u * v, v * v, u, v, np.ones(u.size)])
        coef, *_ = np.linalg.lstsq(design * sw[:, None], w * sw, rcond=None)
        _ = float(np.sqrt(np.mean((design @ coef - w) ** 2)))
        return coef, t2

    centroid = nbrs.mean(axis=0)
    rel = nbrs - centroid
    _, evecs = np.linalg.eigh(rel.T @ rel / nbrs.shape[0])
    normal, t1 = evecs[:, 0], evecs[:, 2]
    if normal[2] < 0:
        normal = -normal
    coef, t2 = quadric(normal, t1)
    tilted = normal - coef[3] * t1 - coef[4] * t2
    normal = tilted / np.linalg.norm(tilted)
    t1 = t1 - np.dot(t1, normal) * normal
    coef, _ = quadric(normal, t1 / np.linalg.norm(t1))
    a, b, c, du, dv, _f = coef
    first = np.array([[1.0 + du * du, du * dv], [du * dv, 1.0 + dv * dv]])
    second = np.array([[2.0 * a, b], [b, 2.0 * c]]) / math.sqrt(1.0 + du * du + dv * dv)
    kappa = np.sort(np.linalg.eig(np.linalg.solve(first, second))[0].real)
    return float(-kappa[0]), float(-kappa[1])


def baseline_nodes_per_s(cloud: np.ndarray, nodes: np.ndarray, radius: float) -> float:
    tree = cKDTree(cloud)
    flat = cKDTree(cloud[:, :2])
    t0 = time.perf_counter()
    for x, y in nodes:
        _, near = flat.query((x, y), k=8)
        q = np.array([x, y, float(np.mean(cloud[near, 2]))])
        idx = tree.query_ball_point(q, radius)
        baseline_fit(cloud[idx], q, radius)
    return nodes.shape[0] / (time.perf_counter() - t0)


def build(cloud: np.ndarray, spacing: float, radius: float, parallel: bool) -> tuple[float, int]:
    best = math.inf
    part = None
    for _ in range(2):
        t0 = time.perf_counter()
        part = ScannedPart(cloud, 2 * HALF, 2 * HALF, radius=radius, spacing=spacing,
                           parallel=parallel)  # fmt: skip
        best = min(best, time.perf_counter() - t0)
    assert part is not None
    return best, int(part.grid.k1.size)


def query_times(part: ScannedPart, n: int, rng: np.random.Generator) -> dict[str, float]:
    xy = rng.uniform(-0.12, 0.12, (n, 2))
    xs, ys = xy[:, 0].tolist(), xy[:, 1].tolist()
    part.curvature(0.0, 0.0)
    t0 = time.perf_counter()
    for x, y in zip(xs, ys, strict=True):
        part.curvature(x, y)
    scalar = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    part.curvature(xy[:, 0], xy[:, 1])
    vector = (time.perf_counter() - t0) / n
    one_x, one_y = np.array([0.01]), np.array([0.0])
    reps = max(100, n // 20)
    t0 = time.perf_counter()
    for _ in range(reps):
        one = part.curvature(one_x, one_y)
    single_array = (time.perf_counter() - t0) / reps
    assert one.k1.shape == (1,)
    m = max(50, n // 100)
    t0 = time.perf_counter()
    for x, y in zip(xs[:m], ys[:m], strict=True):
        part.fit_at(x, y)
    direct = (time.perf_counter() - t0) / m
    return {
        "scalar_query_us": 1e6 * scalar,
        "array_query_us_per_point": 1e6 * vector,
        "one_element_array_query_us": 1e6 * single_array,
        "direct_fit_us": 1e6 * direct,
        "direct_over_scalar": direct / scalar,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    add_json_option(parser)
    parser.add_argument("--quick", action="store_true", help="fewer baseline nodes and queries")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    cloud = DepthCamera(sigma=1e-3).scan(Quadric(2.0, 1.33), HALF, HALF, rng=rng)
    ScannedPart(cloud[::7], 0.05, 0.05, spacing=0.05)  # warm-up: load the compiled kernels
    out: dict[str, Any] = {
        "python": sys.version.split()[0],
        "machine": platform.machine(),
        "numba_threads": numba.get_num_threads(),
        "scan_points": int(cloud.shape[0]),
        "scan": "300 x 300 mm, 1 mm spacing, 1 mm noise",
        "builds": [],
    }
    print(f"scan: {cloud.shape[0]} points, 300 x 300 mm at 1 mm; "
          f"numba threads: {numba.get_num_threads()}")  # fmt: skip
    print("\ngrid build (ScannedPart over the whole scan)")
    print(f"{'radius':>8}{'spacing':>9}{'nodes':>8}{'threads':>9}{'time s':>9}{'nodes/s':>10}"
          f"{'baseline nodes/s':>18}{'ratio':>8}")  # fmt: skip
    sample_n = 60 if args.quick else 300
    for radius, spacing, parallel in (
        (DEFAULT_RADIUS, DEFAULT_SPACING, True),
        (DEFAULT_RADIUS, DEFAULT_SPACING, False),
        (DEFAULT_RADIUS, 0.002, True),
        (0.04, 0.002, True),
    ):
        seconds, nodes = build(cloud, spacing, radius, parallel)
        sample = rng.uniform(-HALF, HALF, (sample_n, 2))
        base = baseline_nodes_per_s(cloud, sample, radius)
        rate = nodes / seconds
        threads = numba.get_num_threads() if parallel else 1
        print(f"{radius * 1e3:>6.0f}mm{spacing * 1e3:>7.0f}mm{nodes:>8}{threads:>9}"
              f"{seconds:>9.3f}{rate:>10.0f}{base:>18.0f}{rate / base:>8.1f}")  # fmt: skip
        out["builds"].append(
            {
                "radius_m": radius,
                "spacing_m": spacing,
                "nodes": nodes,
                "threads": threads,
                "seconds": seconds,
                "nodes_per_s": rate,
                "baseline_nodes_per_s": base,
                "baseline_sample_nodes": sample_n,
                "ratio": rate / base,
                "baseline_seconds_for_grid": nodes / base,
            }
        )
    part = ScannedPart(cloud, 0.25, 0.25)
    q = query_times(part, 2000 if args.quick else 20000, rng)
    out["query"] = q
    print("\nruntime query (ScannedPart with defaults)")
    print(f"  scalar  part.curvature(x, y)          {q['scalar_query_us']:8.2f} us"
          f"   (target <= {TARGET_QUERY_US:g} us)")  # fmt: skip
    print(f"  arrays  part.curvature(xs, ys)        {q['array_query_us_per_point']:8.3f} us/point")
    print(f"  one-element arrays                    {q['one_element_array_query_us']:8.2f} us")
    print(f"  baseline: direct fit per query        {q['direct_fit_us']:8.1f} us"
          f"   ratio {q['direct_over_scalar']:.0f}x")  # fmt: skip
    ok = q["scalar_query_us"] <= TARGET_QUERY_US
    out["query_within_target"] = ok
    if args.json:
        write_json(out, args.json)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
