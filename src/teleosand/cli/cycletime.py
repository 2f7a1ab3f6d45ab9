"""``teleosand cycle-time``: the fastest settings to a depth and a quality, and the front."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from typing import Any

from ._options import command, load_any_scenario, quantity, write_json


def _cmd_cycle_time(args: argparse.Namespace) -> int:
    """Search the fastest settings that remove a mean depth within an RMS variation.

    For the part, sander and stroke of SCENARIO (a TOML file or a built-in name such as
    variable-curvature-depth), search depth control (its depth per pass) and constant force
    (its force), sinusoidal and trapezoidal speed profiles and the number of passes for the
    shortest sanding time whose mean centreline depth over the scenario's region is --depth
    and whose RMS variation about it is at most --tolerance, within the force unit's and the
    robot's limits. Print each strategy's fastest setting and the ratio of their times at
    equal RMS variation (thesis sec. 8.2.6); draw the Pareto front with --figure.
    """
    from tqdm import tqdm

    from ..errors import MissingExtraError
    from ..study import cycletime as ct

    scenario = load_any_scenario(args.scenario, args.set)
    limits = ct.Limits(
        max_force=args.max_force,
        min_force=args.min_force,
        max_speed=args.max_speed,
        max_acceleration=args.max_acceleration,
    )
    problem = ct.CycleProblem.from_scenario(
        scenario,
        depth=args.depth,
        tolerance=args.tolerance,
        limits=limits,
        grid=args.grid,
        sample_rate=args.sample_rate,
    )
    if args.region is not None:
        problem = dataclasses.replace(problem, region=args.region)
    profiles = ct.PROFILES if args.profile == "both" else (args.profile,)
    # disable=None: no bar where stderr is not a terminal (logs, CI, pipes)
    bar = tqdm(
        total=0, desc="cycle time", unit="setting", leave=False, file=sys.stderr,
        disable=True if args.no_progress else None,
    )  # fmt: skip

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    try:
        result = ct.cycle_time(
            problem, profiles=profiles, max_passes=args.max_passes, progress=update
        )
    finally:
        bar.close()
    print(ct.table_text(result))
    checks = []
    if not args.no_check:
        print(f"\nthe fastest settings again at a 0.25 mm grid and 1 kHz (the study's "
              f"{problem.grid * 1e3:g} mm, {problem.sample_rate:g} Hz):")  # fmt: skip
        for name, best in result.best.items():
            if best is None:
                continue
            c = ct.resolution_check(problem, best)
            checks.append(c)
            print(
                f"  {name:<15} RMS {c.rms * 1e6:.3f} um ({100 * c.rms_change:+.2f} %), "
                f"mean depth {c.mean_depth * 1e6:.3f} um ({100 * c.depth_change:+.3f} %)"
            )
    if args.figure:
        try:
            path = ct.plot_front(result, args.figure)
        except MissingExtraError as err:  # the table is the result; the figure is optional
            print(f"\nfigure skipped: {err}")
        else:
            print(f"\nfigure written to {path}")
    if args.json:
        payload: dict[str, Any] = result.as_dict()
        payload["resolution_checks"] = [
            {"strategy": c.evaluation.strategy, "grid_m": c.grid, "sample_rate_Hz": c.sample_rate,
             "rms_m": c.rms, "mean_depth_m": c.mean_depth, "rms_change": c.rms_change,
             "depth_change": c.depth_change}
            for c in checks
        ]  # fmt: skip
        write_json(args.json, payload)
    return 0


def _passes(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number >= 1")
    return n


def add_parsers(sub: Any) -> None:
    """Add ``cycle-time`` to the ``teleosand`` sub-command parser."""
    p = command(sub, "cycle-time", _cmd_cycle_time)
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file or built-in name")
    quantity(p, "--depth", "m", example_unit="um", required=True,
             help="target mean depth over the region, e.g. 30um")  # fmt: skip
    quantity(p, "--tolerance", "m", example_unit="um", required=True,
             help="largest RMS variation about the mean depth, e.g. 1.5um")  # fmt: skip
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario field, e.g. --set part.kx_right=3/m (repeatable)",
    )
    quantity(p, "--max-force", "N", default=60.0, help="force unit's maximum (default 60N)")
    quantity(p, "--min-force", "N", default=0.0,
             help="smallest force the unit holds in contact (default 0N)")  # fmt: skip
    quantity(p, "--max-speed", "m/s", default=0.3, help="robot's top speed (default 0.3m/s)")
    quantity(p, "--max-acceleration", "m/s^2", default=1.0,
             help="robot's largest acceleration (default 1m/s^2)")  # fmt: skip
    p.add_argument(
        "--profile",
        default="both",
        choices=("both", "sinusoid", "trapezoidal"),
        help="speed profiles searched (default both)",
    )
    p.add_argument(
        "--max-passes",
        type=_passes,
        default=8,
        metavar="N",
        help="most passes searched (default 8)",
    )
    p.add_argument(
        "--region",
        default=None,
        choices=("span", "span-less-radius", "span-less-diameter"),
        help="where the depth is judged (default: the scenario's)",
    )
    quantity(p, "--grid", "m", example_unit="mm", default=0.5e-3,
             help="grid spacing of the search (default 0.5mm)")  # fmt: skip
    quantity(p, "--sample-rate", "Hz", default=100.0,
             help="trajectory sample rate of the search (default 100Hz)")  # fmt: skip
    p.add_argument(
        "--no-check",
        action="store_true",
        help="skip re-running the fastest settings at 0.25 mm and 1 kHz",
    )
    p.add_argument("--figure", metavar="PNG", help="draw time against RMS variation to PNG")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON to FILE")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
