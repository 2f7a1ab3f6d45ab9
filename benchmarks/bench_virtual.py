"""Benchmark of the virtual environment's server step: controller + simulation per frame.

One frame of ``teleosand virtual`` (60 per second) is one
:meth:`~teleosand.teleop.station.SandingStation.step` - the stick mapping's limits, the
runtime controller (stationary detection, the removal law in depth mode) and the removal
over the frame with the simulator's engine - plus encoding the visible window's depth for
the page. Measured here on the default part of the default protocol (``ch7-virtual``: flat
250 x 60 mm, 57 mm pad, 0.5 mm grid) and on its variable-curvature part, driven by a
scripted operator (strokes, reversals, pauses with the trigger held), in both control
modes. The target is a mean of at most 5 ms per frame.

The baseline, run in the same process on the same frames, is the straightforward engine
(``engine="reference"``: the pad pressure evaluated over the whole part grid at every
sample); the two must give the same depth map (relative difference <= 1e-9).

Run::

    .venv/bin/python benchmarks/bench_virtual.py [--json FILE] [--quick]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from typing import Any

import numpy as np

from _report import add_json_option, write_json
from teleosand.experiments.participants import ScriptedOperator
from teleosand.experiments.protocol import Protocol, load_builtin_protocol
from teleosand.sim.engine import Engine
from teleosand.teleop.operators import DeviceInput
from teleosand.teleop.station import SandingStation
from teleosand.virtual.views import display_stride, encode_depth

TARGET_MEAN = 5e-3  # s per frame
TOLERANCE = 1e-9


def _station(protocol: Protocol, part: str, method: str, engine: Engine) -> SandingStation:
    spec = protocol.parts[part]
    condition = next(c for c in protocol.conditions if c.part == part and c.method == method)
    return SandingStation(
        spec.build(),
        sander=protocol.sander,
        preston=protocol.preston,
        mode=condition.mode,
        targets=spec.targets,
        profile=protocol.operator,
        frame_rate=protocol.frame_rate,
        grid=protocol.grid,
        input_timeout=protocol.input_timeout,
        band=protocol.window_band,
        engine=engine,
    )


def run(
    protocol: Protocol, part: str, method: str, engine: Engine, frames: int
) -> tuple[np.ndarray, SandingStation]:
    """Per-frame wall times (s) of ``frames`` frames: station step + depth encoding."""
    st = _station(protocol, part, method, engine)
    op = ScriptedOperator(device="gamepad", speed=0.9, trigger=0.9, pause_chance=0.3, seed=7)
    op.reset()
    scale = 2.0 * protocol.parts[part].oversanded_depth / 65535
    stride = display_stride(st.grid)
    times = np.empty(frames)
    for k in range(frames):
        stick, target, trigger = op.act(st)
        t0 = time.perf_counter()
        st.step(DeviceInput(stick, target, trigger, st.t))
        if k % 2 == 0:
            encode_depth(st.window_depth(stride), scale)
        times[k] = time.perf_counter() - t0
    return times, st


def stats(times: np.ndarray) -> dict[str, float]:
    """Mean, median, p99 and max, ms."""
    return {
        "mean_ms": float(times.mean() * 1e3),
        "median_ms": float(np.median(times) * 1e3),
        "p99_ms": float(np.percentile(times, 99) * 1e3),
        "max_ms": float(times.max() * 1e3),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_json_option(parser)
    parser.add_argument("--quick", action="store_true", help="fewer frames (a smoke run)")
    args = parser.parse_args(argv)
    protocol = load_builtin_protocol()
    frames = 600 if args.quick else 3600  # 10 s or 60 s of a trial at 60 Hz
    ref_frames = 120 if args.quick else 600
    run(protocol, "flat", "depth", "fast", 30)  # compile and warm the caches before timing

    rows: list[dict[str, Any]] = []
    ok = True
    for part in ("flat", "variable"):
        for method in ("depth", "force"):
            t_fast, fast = run(protocol, part, method, "fast", frames)
            t_ref, ref = run(protocol, part, method, "reference", ref_frames)
            # The baseline's frames again with the fast engine (the operator is seeded).
            _, replay = run(protocol, part, method, "fast", ref_frames)
            scale = float(np.abs(ref.depth).max()) or 1.0
            diff = float(np.abs(replay.depth - ref.depth).max()) / scale
            row = {
                "part": part,
                "method": method,
                "frames": frames,
                "fast": stats(t_fast),
                "reference": stats(t_ref) | {"frames": ref_frames},
                "ratio_mean": float(t_ref.mean() / t_fast.mean()),
                "max_relative_difference": diff,
                "default_part": part == "flat",
                "stationary_frames": int(sum(f.stationary for f in fast.frames)),
                "depth_max_um": float(fast.depth.max() * 1e6),
            }
            rows.append(row)
            ok &= diff <= TOLERANCE
            if part == "flat":
                ok &= row["fast"]["mean_ms"] <= TARGET_MEAN * 1e3
    print(
        f"{'part':<10}{'method':<8}{'mean ms':>9}{'p99 ms':>9}{'max ms':>9}"
        f"{'ref mean':>10}{'ref p99':>9}{'ratio':>8}{'rel diff':>10}"
    )
    for r in rows:
        f, b = r["fast"], r["reference"]
        print(
            f"{r['part']:<10}{r['method']:<8}{f['mean_ms']:>9.3f}{f['p99_ms']:>9.3f}"
            f"{f['max_ms']:>9.3f}{b['mean_ms']:>10.3f}{b['p99_ms']:>9.3f}"
            f"{r['ratio_mean']:>7.1f}x{r['max_relative_difference']:>10.1e}"
        )
    print(f"\ntarget: mean <= {TARGET_MEAN * 1e3:g} ms per frame on the default part (flat)")
    print("PASS" if ok else "FAIL")
    if args.json:
        payload = {
            "benchmark": "virtual server step (controller + simulation + depth encoding)",
            "protocol": protocol.name,
            "frame_rate_hz": protocol.frame_rate,
            "grid_m": protocol.grid,
            "target_mean_ms": TARGET_MEAN * 1e3,
            "passed": bool(ok),
            "machine": {"python": sys.version.split()[0], "platform": platform.platform()},
            "results": rows,
        }
        write_json(payload, args.json)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
