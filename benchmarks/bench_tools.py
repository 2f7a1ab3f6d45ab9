"""Latency of the law for other tools: one scalar call per pad shape x kind x surface class.

Each combination's time per call of :meth:`ToolLaw.force_for_depth` is reported against the
round orbital law (:class:`BoundLaw` on the thesis's sander, as the controller holds it)
measured on the same surface in the same run. A round orbital :class:`Tool` is that law, so
its ratio is about 1 (a Python call more).

Run: ``.venv/bin/python benchmarks/bench_tools.py [--json]``.
"""

from __future__ import annotations

import argparse
import platform

from _report import add_json_option, write_json
from bench_law import per_call_us
from teleosand.removal import (
    BeltMotion,
    BoundLaw,
    OrbitalMotion,
    RectangularPad,
    RotaryMotion,
    RoundPad,
    Sander,
    Tool,
    ToolLaw,
)

KP = 1.362e-9
E_PAD, TAU = 672e3, 0.009
PAD = Sander(0.0285, 0.0047, 350.0, E_PAD, TAU)

TOOLS = {
    "round-orbital": Tool.from_sander(PAD),
    "round-rotary": Tool(RoundPad(0.04), RotaryMotion(300.0), E_PAD, TAU),
    "rect-orbital": Tool(
        RectangularPad(0.114, 0.102, 0.3), OrbitalMotion(0.0012, 1200.0), E_PAD, TAU
    ),
    "rect-rotary": Tool(RectangularPad(0.09, 0.06, 1.1), RotaryMotion(250.0), E_PAD, TAU),
    "rect-belt": Tool(RectangularPad(0.15, 0.075, 0.5), BeltMotion(5.0), E_PAD, TAU),
    "square-orbital": Tool(
        RectangularPad.square(0.1, -0.7), OrbitalMotion(0.001, 1300.0), E_PAD, TAU
    ),
}

# (depth m, speed m/s, k1, k2, heading rad)
SURFACES = {
    "flat": (5e-6, 0.1, 0.0, 0.0, 0.7),
    "convex": (5e-6, 0.1, 6.0, 2.5, 0.7),
    "cylinder": (5e-6, 0.1, 5.0, 0.0, 0.7),
    "saddle": (5e-6, 0.1, 10.0, -3.0, 0.7),
    "concave": (5e-6, 0.1, -2.0, -4.0, 0.7),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_json_option(parser)
    args = parser.parse_args()
    base_law = BoundLaw(PAD, KP, beyond_model="flag")
    figures: dict[str, dict[str, dict[str, float | str]]] = {}
    for surface, point in SURFACES.items():
        base = per_call_us(lambda p=point: base_law.force_for_depth(*p), seconds=0.3)
        row: dict[str, dict[str, float | str]] = {"round-orbital-BoundLaw": {"us": round(base, 2)}}
        for name, tool in TOOLS.items():
            law = ToolLaw(tool, KP, beyond_model="flag")
            r = law.force_for_depth(*point)
            us = per_call_us(lambda law=law, p=point: law.force_for_depth(*p), seconds=0.3)
            row[name] = {
                "us": round(us, 2),
                "vs_round_orbital": round(us / base, 2),
                "case": r.case.name.lower(),
            }
        figures[surface] = row
    if args.json:
        write_json({"machine": platform.processor() or platform.machine(), **figures}, args.json)
        return
    names = ["round-orbital-BoundLaw", *TOOLS]
    print(f"{'us per call':<16}" + "".join(f"{n:>24}" for n in names))
    for surface, row in figures.items():
        cells = []
        for n in names:
            cell = row[n]
            ratio = cell.get("vs_round_orbital")
            cells.append(f"{cell['us']:>12.2f}" + (f" ({ratio:>6.1f}x)" if ratio else " " * 10))
        print(f"{surface:<16}" + "".join(f"{c:>24}" for c in cells))


if __name__ == "__main__":
    main()
