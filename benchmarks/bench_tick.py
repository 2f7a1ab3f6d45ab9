"""Per-tick latency of the full teleoperation controller against the bare law call.

One tick is ``TeleopController.step``: the watchdog's checks, the stationary detector (the
operator's commands, 250 ms ahead of the robot, and the mixture's closed-form posterior and
filter beside them as the fallback), the removal law, the range and slew limits. The inputs
are the thesis's back-and-forth pass (x = A sin(2 pi t / 4 s), A = 85 mm) at 1 kHz of
simulated time on one Table 4.1 part, with a pause in the middle so that the stationary
branch runs too. The baseline, measured in the same run on the same samples, is the bare
scalar ``force_for_depth`` call. Wall time per call by ``time.perf_counter_ns``.

    .venv/bin/python benchmarks/bench_tick.py [--ticks 100000] [--part unconstrained] [--json]
"""

from __future__ import annotations

import argparse
import gc
import math
import platform
import time

import numpy as np

from _report import add_json_option, write_json
from teleosand.control import ControlInputs, ControllerConfig, Mode, TeleopController, TriggerScale
from teleosand.files.presets import load_preset
from teleosand.removal import force_for_depth

PARTS = {"unconstrained": (2.0, 1.33, 10e-6), "partial": (1.328, 0.855, 12e-6),
         "full": (0.885, 0.59, 13e-6)}  # fmt: skip


def stats(ns: np.ndarray) -> dict[str, float]:
    us = ns / 1e3
    return {"mean_us": float(us.mean()), "p50_us": float(np.percentile(us, 50)),
            "p99_us": float(np.percentile(us, 99)), "max_us": float(us.max())}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=100_000)
    parser.add_argument("--part", choices=sorted(PARTS), default="unconstrained")
    add_json_option(parser)
    args = parser.parse_args()

    k1, k2, depth = PARTS[args.part]
    preset = load_preset("thesis-curved")
    config = ControllerConfig(preset.sander, preset.preston, targets=TriggerScale(depth, 26.0),
                              max_force=80.0)  # fmt: skip
    n = args.ticks
    t = np.arange(n) * 1e-3
    omega = 2.0 * math.pi / 4.0
    v = 0.085 * omega * np.cos(omega * t)
    v[(t % 20.0 > 10.0) & (t % 20.0 < 11.0)] = 0.0  # a one-second pause every 20 s
    lead = round(config.cues.command_lead / 1e-3)  # the operator's commands lead the robot
    command = np.concatenate([v[lead:], np.full(lead, v[-1])])
    inputs = [
        ControlInputs((float(vk), 0.0), k1, k2, (0.0, 1.0), 1.0, Mode.DEPTH, float(tk),
                      commanded_velocity=(float(ck), 0.0), command_stamp=float(tk))
        for tk, vk, ck in zip(t, v, command, strict=True)
    ]  # fmt: skip
    ctl = TeleopController(config)
    sander, kp = config.sander, config.preston
    for k in range(2000):  # warm up caches and the compiled kernels
        ctl.step(float(t[k]), inputs[k])
        force_for_depth(depth, abs(float(v[k])), k1, k2, math.pi / 2, sander=sander, preston=kp)
    ctl.reset()

    tick_ns = np.empty(n, dtype=np.int64)
    law_ns = np.empty(n, dtype=np.int64)
    reasons: dict[str, int] = {}
    clock = time.perf_counter_ns
    gc.disable()  # the collector's pauses are the runtime's, not the controller's
    try:
        for k in range(n):
            u = inputs[k]
            s = abs(float(v[k]))
            a = clock()
            force_for_depth(depth, s, k1, k2, math.pi / 2, sander=sander, preston=kp)
            b = clock()
            cmd = ctl.step(float(t[k]), u)
            c = clock()
            law_ns[k], tick_ns[k] = b - a, c - b
            reasons[cmd.reason.value] = reasons.get(cmd.reason.value, 0) + 1
    finally:
        gc.enable()
    tick, law = stats(tick_ns), stats(law_ns)
    out = {
        "ticks": n,
        "rate_hz": 1000.0,
        "part": args.part,
        "tick": tick,
        "baseline_law": law,
        "ratio_mean": tick["mean_us"] / law["mean_us"],
        "ratio_p99": tick["p99_us"] / law["p99_us"],
        "target_p99_us": 100.0,
        "meets_target": tick["p99_us"] <= 100.0,
        "reasons": reasons,
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    if args.json:
        write_json(out, args.json)
        if args.json == "-":
            return
    print(f"{n} ticks at 1 kHz (simulated), {args.part} part; reasons {reasons}")
    print(f"{'':14}{'mean':>9}{'p50':>9}{'p99':>9}{'max':>9}  (us)")
    for name, s in (("controller", tick), ("bare law", law)):
        print(f"{name:14}{s['mean_us']:9.2f}{s['p50_us']:9.2f}{s['p99_us']:9.2f}{s['max_us']:9.1f}")
    print(f"ratio: mean {out['ratio_mean']:.2f}x, p99 {out['ratio_p99']:.2f}x; "
          f"p99 target 100 us: {'met' if out['meets_target'] else 'MISSED'}")  # fmt: skip


if __name__ == "__main__":
    main()
