"""Benchmark of the removal simulator for every tool: the fast engine against the
straightforward one, per step, measured in the same run.

For each pad shape x tool kind (the three tool presets, a rectangular rotary pad and a
square palm pad) on a flat part and on curved parts (doubly convex, cylinder, saddle), the
two engines run the same scenario; reported are the accumulation's time per step of each
engine (the pressure over the grid: the part the engines differ in), the whole run's (with
the contact offsets and the depth control's law, which both share), their ratios, and the
largest difference of the depth maps relative to the deepest point (must be <= 1e-9).

Run::

    .venv/bin/python benchmarks/bench_sim_tools.py [--json FILE] [--quick]
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from _report import add_json_option, write_json
from teleosand.files.presets import load_preset
from teleosand.parts import ConstantCurvaturePart, FlatPart, Part
from teleosand.removal import OrbitalMotion, RectangularPad, RotaryMotion, Tool
from teleosand.sim import ConstantForce, DepthControl, Sinusoid, Strategy, simulate
from teleosand.sim import engine as _engine

TARGET_RATIO = 30.0
TOLERANCE = 1e-9
KP = 1.362e-9


def _tools() -> dict[str, Tool]:
    presets = ("palm-quarter-sheet", "rotary-polisher-125", "belt-75")
    tools = {name: load_preset(name).tool for name in presets}
    tools["rotary-rectangle"] = Tool(
        RectangularPad(0.1, 0.06, math.radians(30)), RotaryMotion(209.0), 672e3, 0.009
    )
    tools["palm-square-45deg"] = Tool(
        RectangularPad.square(0.09, math.radians(45)), OrbitalMotion(0.0008, 1466.0), 672e3, 0.009
    )
    return tools


PARTS: dict[str, Part] = {
    "flat": FlatPart(0.5, 0.2),
    "doubly convex": ConstantCurvaturePart(0.5, 0.2, 2.0, 1.0, math.radians(20)),
    "cylinder": ConstantCurvaturePart(0.5, 0.2, 0.0, 3.0),
    "saddle": ConstantCurvaturePart(0.5, 0.2, 1.5, -0.8, math.radians(30)),
}


def _best(run: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = run()
        best = min(best, time.perf_counter() - t0)
    return best, out


def compare(
    tool_name: str, tool: Tool, part_name: str, grid: float, rate: float, repeat: int
) -> dict[str, Any]:
    part = PARTS[part_name]
    traj = Sinusoid(0.1, 4.0, 1, rate)
    strategy: Strategy = DepthControl(5e-6) if part_name != "saddle" else ConstantForce(20.0)
    run: Callable[[str], Any] = lambda e: simulate(  # noqa: E731
        part, traj, strategy, tool=tool, preston=KP, grid=grid, engine=e
    )
    run("fast")  # compile and warm the caches before timing
    t_fast, fast = _best(lambda: run("fast"), repeat)
    t_ref, ref = _best(lambda: run("reference"), 1)
    # the accumulation alone, on the same plan
    plan = _engine._tool_plan(part, traj, strategy, tool, KP, _engine.Actuation())
    x, y = fast.x, fast.y

    def fast_acc() -> None:
        _engine._accumulate_tool_fast(np.zeros((y.size, x.size)), x, y, grid, plan, tool, None)

    def ref_acc() -> None:
        _engine._accumulate_tool_numpy(np.zeros((y.size, x.size)), x, y, plan, tool, False, None)

    a_fast, _ = _best(fast_acc, repeat)
    a_ref, _ = _best(ref_acc, 1)
    n = int(fast.t.size)
    diff = float(np.abs(fast.depth - ref.depth).max()) / float(ref.depth.max())
    return {
        "tool": tool_name,
        "description": fast.info["tool"],
        "part": part_name,
        "strategy": strategy.label,
        "grid_m": grid,
        "grid_points": int(fast.depth.size),
        "steps": n,
        "cases": sorted({int(c) for c in fast.case}),
        "fast_accumulate_us_per_step": 1e6 * a_fast / n,
        "reference_accumulate_ms_per_step": 1e3 * a_ref / n,
        "accumulate_speedup": a_ref / a_fast,
        "fast_run_us_per_step": 1e6 * t_fast / n,
        "reference_run_ms_per_step": 1e3 * t_ref / n,
        "run_speedup": t_ref / t_fast,
        "max_rel_diff": diff,
        "equal_within_tolerance": diff <= TOLERANCE,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_json_option(parser)
    parser.add_argument("--quick", action="store_true", help="a coarser grid, fewer steps")
    args = parser.parse_args(argv)
    grid, rate, repeat = (1e-3, 100.0, 2) if args.quick else (0.5e-3, 250.0, 3)
    rows = [
        compare(tool_name, tool, part_name, grid, rate, repeat)
        for tool_name, tool in _tools().items()
        for part_name in PARTS
    ]
    for r in rows:
        flag = "ok" if r["equal_within_tolerance"] else "DIFFERENT"
        print(
            f"{r['tool']:<20} {r['part']:<14} {r['grid_points']} points x {r['steps']} steps: "
            f"accumulate fast {r['fast_accumulate_us_per_step']:.1f} us/step, reference "
            f"{r['reference_accumulate_ms_per_step']:.2f} ms/step, {r['accumulate_speedup']:.0f}x;"
            f" whole run {r['fast_run_us_per_step']:.0f} us vs "
            f"{r['reference_run_ms_per_step']:.2f} ms/step, {r['run_speedup']:.0f}x; "
            f"max rel diff {r['max_rel_diff']:.1e} ({flag})"
        )
    worst = min(r["accumulate_speedup"] for r in rows)
    print(f"smallest accumulation speed-up {worst:.0f}x (target >= {TARGET_RATIO:g}x)")
    if args.json:
        write_json(
            {
                "machine": {
                    "python": sys.version.split()[0],
                    "platform": platform.platform(),
                    "numpy": np.__version__,
                },
                "target_speedup": TARGET_RATIO,
                "tolerance": TOLERANCE,
                "comparisons": rows,
            },
            args.json,
        )
    ok = all(r["equal_within_tolerance"] for r in rows) and worst >= TARGET_RATIO
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
