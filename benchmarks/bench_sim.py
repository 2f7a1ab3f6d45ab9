"""Benchmark of the removal simulator: the fast engine against the straightforward one.

The straightforward engine (``engine="reference"``) evaluates the pad pressure over the whole
part grid at every sample; the fast engine visits only the grid points under the pad, in
compiled code. Both run here, in the same process, on the same scenarios, and must agree to
a relative difference of 1e-9 (they agree bit for bit). Reported: wall times, the speed-up
ratio (target >= 30x on the flat scenario), and how the fast engine's time grows with the
grid resolution and the duration.

Run::

    .venv/bin/python benchmarks/bench_sim.py [--json FILE] [--quick]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from _report import add_json_option, write_json
from teleosand.files.scenario import Scenario, load_builtin
from teleosand.sim import SimulationResult

TARGET_RATIO = 30.0
TOLERANCE = 1e-9


def _best_time(run: Callable[[], SimulationResult], repeat: int) -> tuple[float, SimulationResult]:
    best, result = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = run()
        best = min(best, time.perf_counter() - t0)
    assert result is not None
    return best, result


def _scenario(name: str, *overrides: str) -> Scenario:
    return load_builtin(name, list(overrides))


def compare(name: str, grid: str, repeat_fast: int, repeat_ref: int) -> dict[str, Any]:
    """Fast against reference on one scenario at ``grid``."""
    s = _scenario(name, f"grid={grid}")
    s.run(engine="fast")  # compile and warm the caches before timing
    t_fast, fast = _best_time(lambda: s.run(engine="fast"), repeat_fast)
    t_ref, ref = _best_time(lambda: s.run(engine="reference"), repeat_ref)
    diff = np.abs(fast.depth - ref.depth)
    scale = float(np.abs(ref.depth).max())
    nonzero = ref.depth != 0.0
    elementwise = (
        float((diff[nonzero] / np.abs(ref.depth[nonzero])).max()) if nonzero.any() else 0.0
    )
    n = int(fast.t.size)
    return {
        "scenario": name,
        "grid_m": fast.spacing,
        "grid_points": int(fast.depth.size),
        "samples": n,
        "time_step_s": float(fast.t[1] - fast.t[0]),
        "fast_s": t_fast,
        "reference_s": t_ref,
        "fast_us_per_step": 1e6 * t_fast / n,
        "reference_ms_per_step": 1e3 * t_ref / n,
        "speedup": t_ref / t_fast,
        "max_abs_diff_m": float(diff.max()),
        "max_rel_diff": float(diff.max()) / scale,
        "max_elementwise_rel_diff": elementwise,
        "bitwise_equal": bool(np.array_equal(fast.depth, ref.depth)),
        "equal_within_tolerance": float(diff.max()) / scale <= TOLERANCE,
    }


def scaling(name: str, grids: list[str], periods: list[int], repeat: int) -> dict[str, Any]:
    """Fast-engine time against grid spacing (one period) and duration (at 0.5 mm)."""
    by_grid = []
    for g in grids:
        s = _scenario(name, f"grid={g}")
        s.run()
        t, r = _best_time(s.run, repeat)
        by_grid.append(
            {
                "grid_m": r.spacing,
                "grid_points": int(r.depth.size),
                "fast_s": t,
                "fast_us_per_step": 1e6 * t / r.t.size,
            }
        )
    by_duration = []
    for p in periods:
        s = _scenario(name, "grid=0.5mm", f"trajectory.periods={p}")
        t, r = _best_time(s.run, repeat)
        by_duration.append(
            {
                "periods": p,
                "samples": int(r.t.size),
                "fast_s": t,
                "fast_us_per_step": 1e6 * t / r.t.size,
            }
        )
    return {"scenario": name, "by_grid": by_grid, "by_duration": by_duration}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_json_option(parser)
    parser.add_argument("--quick", action="store_true", help="fewer repeats and sizes")
    args = parser.parse_args(argv)
    rep_fast = 2 if args.quick else 5
    grids = ["1mm", "0.5mm", "0.25mm"] if args.quick else ["1mm", "0.5mm", "0.25mm", "0.125mm"]
    periods = [1, 2] if args.quick else [1, 2, 4]

    results: dict[str, Any] = {
        "machine": {
            "python": sys.version.split()[0],
            "platform": platform.platform(),
            "numpy": np.__version__,
        },
        "target_speedup": TARGET_RATIO,
        "tolerance": TOLERANCE,
        "comparisons": [
            compare("table41-flat-force", "0.5mm", rep_fast, 1),
            compare("table41-flat-depth", "0.5mm", rep_fast, 1),
            compare("table41-partial-depth", "0.5mm", rep_fast, 1),
        ],
        "scaling": [
            scaling("table41-flat-depth", grids, periods, 2 if args.quick else 3),
            scaling("table41-partial-depth", grids, periods, 2 if args.quick else 3),
        ],
    }
    for c in results["comparisons"]:
        flag = "ok" if c["equal_within_tolerance"] else "DIFFERENT"
        print(
            f"{c['scenario']:<24} {c['grid_points']:>7} points {c['samples']} steps: "
            f"fast {c['fast_s']:.3f} s, reference {c['reference_s']:.2f} s, "
            f"speed-up {c['speedup']:.0f}x, max rel diff {c['max_rel_diff']:.1e} ({flag})"
        )
    for sc in results["scaling"]:
        for g in sc["by_grid"]:
            print(
                f"{sc['scenario']:<24} grid {g['grid_m'] * 1e3:g} mm ({g['grid_points']} points): "
                f"{g['fast_s']:.3f} s, {g['fast_us_per_step']:.1f} us/step"
            )
        for d in sc["by_duration"]:
            print(
                f"{sc['scenario']:<24} {d['periods']} period(s) ({d['samples']} steps): "
                f"{d['fast_s']:.3f} s, {d['fast_us_per_step']:.1f} us/step"
            )
    if args.json:
        write_json(results, args.json)
    ok = all(c["equal_within_tolerance"] for c in results["comparisons"])
    ok = ok and results["comparisons"][0]["speedup"] >= TARGET_RATIO
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
