"""Closed-loop study: depth control against constant force on the curved parts of Table 4.1.

The teleoperation loop (controller, simulated force unit and robot) drives the thesis's
back-and-forth pass, x = A sin(2 pi t / 4 s) with A = 85 mm along the part's k1 axis
(heading pi/2), on the three curved parts of thesis Table 4.1 with the 57 mm pad, full
trigger (10 um / 18.5 N, 12 um / 22.5 N, 13 um / 26 N). Each plant runs the robot's delay
plus two periods; the removal of the second whole period of the robot's motion is mapped
(the first lets the force unit and the detector settle) and judged by the Table 4.1 metric,
the RMS of h/h_max - 1 along the centreline over |x| <= A (teleosand.sim.metrics).

Run from the repository root (about a minute)::

    .venv/bin/python scripts/closed_loop_table41.py [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import math

from teleosand.control import ControllerConfig, Mode, TriggerScale
from teleosand.files.presets import load_preset
from teleosand.parts import ConstantCurvaturePart
from teleosand.sim.metrics import centreline_variation, region
from teleosand.teleop.operators import ScriptedOperator, constant_trigger, sinusoid_motion
from teleosand.teleop.plants import PLANTS
from teleosand.teleop.run import removal_map, run_teleop_sim

PARTS = {
    "unconstrained": (2.0, 1.33, 10e-6, 18.5),
    "partial": (1.328, 0.855, 12e-6, 22.5),
    "full": (0.885, 0.59, 13e-6, 26.0),
}
A, PERIOD = 0.085, 4.0
TAU = 1.0 / (2.0 * math.pi * 6.0)  # the force unit's time constant, s
# (plant, velocity feed, label of the feed)
CASES = [
    ("ideal", "measured", "measured"),
    ("lag", "measured", "measured"),
    ("delay", "measured", "measured"),
    ("lag+delay", "measured", "measured"),
    ("full", "measured", "measured"),
    ("lag+delay", 0.0, "operator command (ignores the delay)"),
    ("lag+delay", 0.25 - TAU, "command preview by the lag"),
]


def rms(part_name: str, plant_name: str, feed: str | float, mode: Mode) -> tuple[float, float, int]:
    kx, ky, depth, force = PARTS[part_name]
    part = ConstantCurvaturePart(0.25, 0.06, kx, ky)
    preset = load_preset("thesis-curved")
    config = ControllerConfig(
        preset.sander, preset.preston, targets=TriggerScale(depth, force), max_force=80.0
    )
    plant = PLANTS[plant_name]
    t0 = plant.delay + PERIOD
    run = run_teleop_sim(
        part,
        config,
        ScriptedOperator(constant_trigger(1.0, mode)),
        sinusoid_motion(A, PERIOD),
        plant=plant,
        duration=t0 + PERIOD,
        window=(t0, t0 + PERIOD),
        centreline_only=True,
        velocity_feed=feed,
    )
    assert run.removal is not None
    v = centreline_variation(run.removal, region(run.removal, "span"))
    # One pass alone (the middle half-period, -A to +A): the two passes of a period do not
    # get to average out each other's lead or lag.
    one = removal_map(
        run, part, config, (t0 - 0.25 * PERIOD, t0 + 0.25 * PERIOD), 0.25e-3, centreline_only=True
    )
    v1 = centreline_variation(one, region(one, "span-less-diameter"))
    start = round(t0 * 1000)
    stationary = sum(r.name == "STATIONARY" for r in run.reasons()[start:])
    return v.rms, v1.rms, stationary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", metavar="FILE")
    args = parser.parse_args()
    rows = []
    for part in PARTS:
        ideal = None
        for plant, feed, feed_label in CASES:
            depth, depth_pass, stationary = rms(part, plant, feed, Mode.DEPTH)
            force, force_pass, _ = rms(part, plant, feed, Mode.FORCE)
            ideal = depth if ideal is None else ideal
            rows.append(
                {
                    "part": part,
                    "plant": PLANTS[plant].name,
                    "velocity_feed": feed_label,
                    "rms_depth_control": depth,
                    "rms_constant_force": force,
                    "reduction_percent": 100.0 * (1.0 - depth / force),
                    "depth_rms_vs_ideal_percent": 100.0 * (depth / ideal - 1.0),
                    "rms_one_pass_depth_control": depth_pass,
                    "rms_one_pass_constant_force": force_pass,
                    "stationary_ticks": stationary,
                }
            )
            r = rows[-1]
            print(
                f"| {part} | {r['plant']} | {feed_label} | {depth:.4f} | {force:.4f} | "
                f"{r['reduction_percent']:.1f} % | {r['depth_rms_vs_ideal_percent']:+.1f} % | "
                f"{depth_pass:.4f} | {force_pass:.4f} | {stationary} |",
                flush=True,
            )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
