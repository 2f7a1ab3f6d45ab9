"""Per-tick cost of the to-surface mode against depth control on the same ticks.

One to-surface tick is a depth-control tick plus the lookup of what remains under the pad
(``SurfaceTarget.target_depth`` over the pad's window of the excess map), the look-ahead on
the tolerance and the tracked removal's update (the simulator's kernel over the pad's rows).
The inputs are the thesis's back-and-forth pass (x = A sin(2 pi t / 4 s), A = 85 mm) at
1 kHz of simulated time on the 2/m x 1.33/m part, over filler thick enough that the mode
keeps sanding. The baseline, measured in the same run on the same inputs, is a depth-control
controller. Two maps show that the cost is the pad's window, not the map: the virtual part's
300 x 90 mm at 0.5 mm, and a 1 x 1 m panel at 1 mm. Wall time per call by
``time.perf_counter_ns``.

    .venv/bin/python benchmarks/bench_surface_tick.py [--ticks 20000] [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import math
import platform
import time

import numpy as np

from _report import add_json_option, write_json
from teleosand.control import (
    ControlInputs,
    ControllerConfig,
    Mode,
    SurfaceTarget,
    TeleopController,
    TriggerScale,
)
from teleosand.files.presets import load_preset
from teleosand.parts import ExcessMap
from teleosand.sim import grid_axis

MAPS = {"300x90mm@0.5mm": (0.3, 0.09, 0.5e-3), "1x1m@1mm": (1.0, 1.0, 1e-3)}


def stats(ns: np.ndarray) -> dict[str, float]:
    us = ns / 1e3
    return {"mean_us": float(us.mean()), "p50_us": float(np.percentile(us, 50)),
            "p99_us": float(np.percentile(us, 99)), "max_us": float(us.max())}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=20_000)
    add_json_option(parser)
    args = parser.parse_args()

    preset = load_preset("thesis-curved")
    base = ControllerConfig(preset.sander, preset.preston, targets=TriggerScale(10e-6, 26.0),
                            max_force=80.0, detector=None)  # fmt: skip
    n = args.ticks
    t = np.arange(n) * 1e-3
    omega = 2.0 * math.pi / 4.0
    x = 0.085 * np.sin(omega * t)
    v = 0.085 * omega * np.cos(omega * t)
    out: dict[str, object] = {"ticks": n, "rate_hz": 1000.0, "maps": {}}
    for name, (length, width, grid) in MAPS.items():
        xs, ys = grid_axis(length, grid), grid_axis(width, grid)
        excess = ExcessMap(xs, ys, np.full((ys.size, xs.size), 1e-3))  # 1 mm: never done
        surface = dataclasses.replace(base, surface=SurfaceTarget(excess, 4e-6))
        controllers = {Mode.DEPTH: TeleopController(base), Mode.SURFACE: TeleopController(surface)}
        inputs = {mode: _inputs(mode, t, x, v) for mode in controllers}
        for mode, ctl in controllers.items():  # warm up caches and the compiled kernels
            for k in range(1000):
                ctl.step(float(t[k]) - 10.0, inputs[mode][k])
            ctl.reset()
        ns = {mode: np.empty(n, dtype=np.int64) for mode in controllers}
        reasons: dict[str, int] = {}
        clock = time.perf_counter_ns
        gc.disable()
        try:
            for k in range(n):  # interleaved, so that both see the same machine
                for mode, ctl in controllers.items():
                    a = clock()
                    cmd = ctl.step(float(t[k]), inputs[mode][k])
                    ns[mode][k] = clock() - a
                    if mode is Mode.SURFACE:
                        reasons[cmd.reason.value] = reasons.get(cmd.reason.value, 0) + 1
        finally:
            gc.enable()
        depth, to_surface = stats(ns[Mode.DEPTH]), stats(ns[Mode.SURFACE])
        out["maps"][name] = {  # type: ignore[index]
            "cells": int(excess.thickness.size),
            "depth_control": depth,
            "to_surface": to_surface,
            "ratio_mean": to_surface["mean_us"] / depth["mean_us"],
            "ratio_p99": to_surface["p99_us"] / depth["p99_us"],
            "reasons": reasons,
        }
    out["python"] = platform.python_version()
    out["machine"] = platform.machine()
    if args.json:
        write_json(out, args.json)
        if args.json == "-":
            return
    print(f"{n} ticks at 1 kHz (simulated), 2/m x 1.33/m part, depth control vs to-surface")
    print(f"{'map':16}{'cells':>10}{'mode':>14}{'mean':>9}{'p50':>9}{'p99':>9}  (us)")
    for name, m in out["maps"].items():  # type: ignore[attr-defined]
        for mode in ("depth_control", "to_surface"):
            s = m[mode]
            print(f"{name:16}{m['cells']:10d}{mode:>14}{s['mean_us']:9.2f}{s['p50_us']:9.2f}"
                  f"{s['p99_us']:9.2f}")  # fmt: skip
        print(f"{'':16}to-surface / depth control: mean {m['ratio_mean']:.2f}x, "
              f"p99 {m['ratio_p99']:.2f}x; reasons {m['reasons']}")  # fmt: skip


def _inputs(mode: Mode, t: np.ndarray, x: np.ndarray, v: np.ndarray) -> list[ControlInputs]:
    return [
        ControlInputs((float(vk), 0.0), 2.0, 1.33, (0.0, 1.0), 1.0, mode, float(tk),
                      position=(float(xk), 0.0))
        for tk, xk, vk in zip(t, x, v, strict=True)
    ]  # fmt: skip


if __name__ == "__main__":
    main()
