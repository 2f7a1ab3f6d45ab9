"""``teleosand measure``: a measured coupon beside the simulation of its run.

The measurement is a centreline file (:mod:`teleosand.files.measurement`), a coupon file
naming two scans and their registration, or two scans already in the part frame; the work is
:func:`teleosand.study.measure.compare`.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from typing import Any

from ..errors import InvalidParameterError
from ..files.scan import SCAN_UNITS
from ._options import command, load_any_scenario, quantity, write_json

__all__ = ["add_parsers"]


def _measurement(args: argparse.Namespace) -> Any:
    from ..files import measurement

    given = [
        name
        for name, present in (
            ("FILE", args.file is not None),
            ("--scans", args.scans is not None),
            ("--before/--after", args.before is not None or args.after is not None),
        )
        if present
    ]
    if len(given) != 1:
        raise InvalidParameterError(
            "measurement",
            ", ".join(given) or "none",
            "exactly one of FILE (a centreline CSV), --scans COUPON.toml, or --before SCAN "
            "--after SCAN",
        )
    if args.file is not None:
        return measurement.read_profile(args.file)
    if args.scans is not None:
        return measurement.read_scan_difference(args.scans)
    if args.before is None or args.after is None:
        missing = "--after" if args.after is None else "--before"
        raise InvalidParameterError(missing, None, "given with the other scan")
    return measurement.read_scan_pair(
        args.before, args.after, unit=args.unit, spacing=args.spacing, band=args.band
    )


def _um(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{x * 1e6:.4g}"


def _num(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.4f}"


def _percent(a: float, b: float) -> str:
    if not (math.isfinite(a) and math.isfinite(b)) or b == 0.0:
        return ""
    return f"{100.0 * (a / b - 1.0):+.1f} %"


def _cmd_measure(args: argparse.Namespace) -> int:
    """Compare a measured coupon with the simulation of its run.

    Read the removal measured along a coupon's centreline (FILE, a CSV with units in its
    header; or --scans, a coupon file naming scans before and after sanding; or --before and
    --after, two scans in the part frame), simulate the centreline of SCENARIO (a TOML file
    or a built-in name), and print the thesis's metrics of both over the scenario's region
    side by side: the RMS about the maximum (Table 4.1), eq. 4.1's RMS about the mean, the
    min-max spread, the mean depth, and the ratio of the mean depths (how far the Preston
    coefficient is off).
    """
    from ..study import measure

    profile = _measurement(args)
    scenario = load_any_scenario(args.against, args.set)
    if args.grid is not None:
        scenario = dataclasses.replace(scenario, grid=args.grid)
    c = measure.compare(scenario, profile, cutoff=args.filter, engine=args.engine)
    where = c.region
    res = "" if profile.resolution is None else f", resolution {profile.resolution * 1e6:.4g} um"
    print(f"scenario     {scenario.name}" + (f" ({scenario.source})" if scenario.source else ""))
    print(f"measurement  {profile.source}: {profile.size} readings{res}")
    print(
        f"region       {where.name}, {where.x_min * 1e3:.4g} to {where.x_max * 1e3:.4g} mm: "
        f"{int(c.inside.sum())} readings"
    )
    cut = "none" if c.cutoff is None else f"FFT low-pass at {c.cutoff:.4g} 1/m, both profiles"
    print(f"filter       {cut}")
    print()
    print(f"{'':<30}{'measured':>10}{'simulated':>11}{'difference':>12}")
    m, s = c.measured, c.simulated
    rows = [
        ("RMS about max (Table 4.1)", m.variation.rms, s.variation.rms, _num),
        ("RMS about mean (eq. 4.1)", m.variation.rms_eq41, s.variation.rms_eq41, _num),
        ("min-max / max", m.variation.minmax, s.variation.minmax, _num),
        ("mean depth (um)", m.spread.mean, s.spread.mean, _um),
        ("RMS about mean (um)", m.spread.rms, s.spread.rms, _um),
        ("min-max (um)", m.spread.minmax, s.spread.minmax, _um),
    ]
    for label, a, b, fmt in rows:
        print(f"{label:<30}{fmt(a):>10}{fmt(b):>11}{_percent(a, b):>12}")
    print()
    print(f"RMS of measured - simulated    {_um(c.rms_difference)} um")
    print(
        f"mean measured / simulated      {_num(c.mean_ratio)} (the factor the Preston "
        "coefficient is off by, if the pad model holds)"
    )
    print(f"simulated on its grid          RMS about max {_num(c.simulated_grid.rms)}")
    if args.figure:
        written = measure.plot_comparison(c, args.figure, f"{scenario.name}: {profile.source}")
        print(f"\nfigure written to {written}")
    if args.json:
        write_json(args.json, c.as_dict())
    return 0


def add_parsers(sub: Any) -> None:
    """Add ``measure`` to the ``teleosand`` sub-command parser."""
    p = command(sub, "measure", _cmd_measure)
    p.add_argument(
        "file", metavar="FILE", nargs="?", default=None,
        help="centreline CSV, e.g. with the header 'x [mm],depth [um]'",
    )  # fmt: skip
    p.add_argument(
        "--against", required=True, metavar="SCENARIO",
        help="the run's scenario: a TOML file or a built-in name, e.g. table41-flat-force",
    )  # fmt: skip
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="override a scenario field, e.g. --set strategy.force=30N (repeatable)",
    )  # fmt: skip
    quantity(
        p, "--grid", "m", example_unit="mm", default=None,
        help="the simulation's grid spacing, e.g. 0.125mm (default: the scenario's)",
    )  # fmt: skip
    p.add_argument(
        "--engine", default="fast", choices=("fast", "window", "reference"),
        help="removal accumulation; all give the same result (default fast)",
    )  # fmt: skip
    quantity(
        p, "--filter", "1/m", example_unit="/mm", default=None, metavar="CUTOFF",
        help="FFT low-pass of both profiles before the metrics, highest spatial frequency "
        "kept, e.g. 0.05/mm (default: none; the thesis printed 0.05 m^-1)",
    )  # fmt: skip
    p.add_argument(
        "--scans", metavar="COUPON.toml",
        help="a coupon file naming the scans before and after sanding and their registration",
    )  # fmt: skip
    p.add_argument("--before", metavar="SCAN", help="scan before sanding, in the part frame")
    p.add_argument("--after", metavar="SCAN", help="scan after sanding, in the part frame")
    p.add_argument(
        "--unit", default="m", choices=SCAN_UNITS,
        help="length unit of --before and --after (default m)",
    )  # fmt: skip
    quantity(p, "--spacing", "m", example_unit="mm", default=2e-3,
             help="positions of the scans' profile (default 2mm)")  # fmt: skip
    quantity(p, "--band", "m", example_unit="mm", default=3e-3,
             help="half-width about y = 0 of the scans fitted (default 3mm)")  # fmt: skip
    p.add_argument("--figure", metavar="PNG", help="draw the comparison into PNG")
    p.add_argument("--json", metavar="FILE", help="write the comparison as JSON to FILE")
