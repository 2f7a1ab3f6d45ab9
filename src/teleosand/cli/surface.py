"""``teleosand excess`` and ``teleosand dwell``: sanding to the surface, from files.

The work is :mod:`teleosand.study.excess`: the excess map of a registered scan of the filled
part over its nominal part, written with :func:`teleosand.files.excess.write_excess`, and the
offline dwell-time bound on such a map.
"""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import InvalidParameterError, MissingExtraError
from ._options import command, quantity

__all__ = ["add_parsers"]


def _cmd_excess(args: argparse.Namespace) -> int:
    """Make the excess map of a filled part's scan over its nominal part.

    Read the nominal part (--nominal: a part table or scenario TOML, a built-in scenario or
    the part's CAD mesh) and the scan of the filled part (--scan: a TOML file with a [part]
    table of kind "scan", its file and registration), fit the scan's heights above the
    nominal surface on a grid of --spacing, print what the map holds and write it to --out
    (an .npz archive the controller's [surface] table and `teleosand dwell` read); --figure
    draws it. A registration whose residual is above --max-residual, or a scan that is not in
    the part frame, is refused. --demo DIR writes a synthetic filled part's scan and its
    tables to try it on.
    """
    from ..files.excess import write_excess
    from ..geometry.excess import plot_excess_map
    from ..study import excess as study

    if args.demo is not None:
        given = [f for f in ("nominal", "scan", "out") if getattr(args, f) is not None]
        if given:
            raise InvalidParameterError(
                f"--{given[0]}", getattr(args, given[0]), "absent with --demo (which writes them)"
            )
        files = study.write_demo(args.demo, seed=args.seed)
        d = files.part.parent
        print(f"demo files written to {d}/: a filled part (40 and 30 um of filler), its scan "
              "with 5 um of noise in a scanner's frame, the scan's table with its transform, "
              "a controller configuration; try")  # fmt: skip
        print(f"    teleosand excess --nominal {files.part} --scan {files.scan_table} "
              f"--spacing 2mm --out {d / 'map.npz'} --figure {d / 'map.png'}")  # fmt: skip
        print(f"    teleosand dwell {d / 'map.npz'} --part {files.part} --force 10N --raster 5mm")
        print(f"    teleosand teleop --sim --part {files.part} --mode surface --config "
              f"{files.controller} --duration 20s")  # fmt: skip
        return 0
    for flag in ("nominal", "scan", "out"):
        if getattr(args, flag) is None:
            raise InvalidParameterError(f"--{flag}", "missing", "given (or --demo DIR)")
    nominal = study.load_nominal(args.nominal, unit=args.nominal_unit)
    excess, scan = study.excess_from_files(
        nominal, args.scan, spacing=args.spacing, window=args.window,
        min_points=args.min_points, max_residual=args.max_residual,
    )  # fmt: skip
    print(f"nominal       {nominal.label}")
    print(f"scan          {args.scan}")
    print(scan.summary())
    print("\n".join(study.summarize_excess(excess).lines()))
    written = write_excess(args.out, excess)
    print(f"written to    {written}")
    if args.figure:
        try:
            print(f"figure        {plot_excess_map(excess, args.figure)}")
        except MissingExtraError as err:  # the map is the result; the figure is optional
            print(f"figure skipped: {err}")
    return 0


def _cmd_dwell(args: argparse.Namespace) -> int:
    """Plan the offline dwell-time bound on an excess map, and check it in the simulator.

    Plan a constant-force raster over the filled region of MAP (an excess map of `teleosand
    excess`) on the nominal part --part, its dwell times by non-negative least squares on the
    simulator's footprints, run the plan through the simulator, and print the total time,
    the residual excess RMS, the area over-sanded beyond --tolerance and the deepest
    over-sanding, planned and simulated: the bound to judge teleoperation against.
    """
    from ..files.excess import read_excess
    from ..files.presets import load_preset
    from ..parts import Part
    from ..study import excess as study
    from ..study.dwell import plot_dwell

    excess = read_excess(args.map)
    nominal = study.load_nominal(args.part)
    if not isinstance(nominal.surface, Part):
        raise InvalidParameterError(
            "--part", args.part, "a part table, a scenario or a built-in scenario (the "
            "simulator's footprints need a part, not a mesh)",
        )  # fmt: skip
    preset = nominal.preset if args.preset is None else load_preset(args.preset)
    bound = study.dwell_on_map(
        nominal.surface, excess, preset, force=args.force, spacing=args.raster,
        row_step=args.row_step, max_speed=args.max_speed, tolerance=args.tolerance,
        penalty=args.penalty,
    )  # fmt: skip
    ny, nx = excess.shape
    print(f"map           {args.map}: {excess.source or 'no source'} ({nx} x {ny} at "
          f"{excess.spacing[0] * 1e3:g} mm)")  # fmt: skip
    print(f"part          {nominal.label}; {preset.name}")
    print("\n".join(bound.lines()))
    if args.figure:
        try:
            print(f"figure        {plot_dwell(bound.plan, args.figure, nominal.label)}")
        except MissingExtraError as err:
            print(f"figure skipped: {err}")
    return 0


def _penalty(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number, e.g. 10") from None
    if not value > 1.0:
        raise argparse.ArgumentTypeError(f"{text} is not > 1 (a weight), e.g. 10")
    return value


def add_parsers(sub: Any) -> None:
    """Add ``excess`` and ``dwell`` to the ``teleosand`` sub-command parser."""
    p = command(sub, "excess", _cmd_excess)
    p.add_argument(
        "--nominal", metavar="PART",
        help="the nominal part: a [part] table or scenario TOML, a built-in scenario, or the "
        "part's CAD mesh (.stl, .obj, .ply) in the part frame",
    )  # fmt: skip
    p.add_argument(
        "--nominal-unit", default="m", choices=("m", "mm", "cm", "in"),
        help="length unit of a mesh given as --nominal (default m)",
    )  # fmt: skip
    p.add_argument(
        "--scan", metavar="SCAN.toml",
        help='the filled part\'s scan: a TOML file with a [part] table of kind "scan" (file, '
        "unit, length, width, [part.transform] or [[part.fiducials]])",
    )  # fmt: skip
    quantity(p, "--spacing", "m", example_unit="mm", default=2e-3,
             help="grid step of the map, e.g. 1mm (default 2mm)")  # fmt: skip
    quantity(p, "--window", "m", example_unit="mm", default=None,
             help="side of the square fitted about a grid point (default 2 spacings)")  # fmt: skip
    p.add_argument("--min-points", type=int, default=12,
                   help="fewest scan points a grid point's fit takes (default 12)")  # fmt: skip
    quantity(p, "--max-residual", "m", example_unit="mm", default=1e-3,
             help="largest registration RMS residual accepted (default 1mm)")  # fmt: skip
    p.add_argument("--out", metavar="MAP.npz", help="write the map to this file")
    p.add_argument("--figure", metavar="PNG", help="draw the map and its sigma")
    p.add_argument(
        "--demo", metavar="DIR",
        help="write a synthetic filled part's scan and its tables into DIR, and stop",
    )  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="seed of --demo's noise (default 0)")

    p = command(sub, "dwell", _cmd_dwell)
    p.add_argument("map", metavar="MAP.npz", help="an excess map of `teleosand excess`")
    p.add_argument(
        "--part", required=True, metavar="PART",
        help="the nominal part: a [part] table or scenario TOML, or a built-in scenario",
    )  # fmt: skip
    p.add_argument(
        "--preset", default=None,
        help="round orbital sander and Preston coefficient (default: the scenario's, else "
        "thesis-curved)",
    )  # fmt: skip
    quantity(p, "--force", "N", required=True, help="the raster's constant force, e.g. 30N")
    quantity(p, "--raster", "m", example_unit="mm", default=5e-3,
             help="dwell positions' step along a row, e.g. 5mm (default)")  # fmt: skip
    quantity(p, "--row-step", "m", example_unit="mm", default=None,
             help="between rows (default: --raster)")  # fmt: skip
    quantity(p, "--max-speed", "m/s", example_unit="mm/s", default=0.3,
             help="travel speed between positions (default 300mm/s)")  # fmt: skip
    quantity(p, "--tolerance", "m", example_unit="um", default=2e-6,
             help="removal beyond the excess that is over-sanding (default 2um)")  # fmt: skip
    p.add_argument("--penalty", type=_penalty, default=None,
                   help="weight of over-sanded cells (> 1; default plain NNLS)")  # fmt: skip
    p.add_argument("--figure", metavar="PNG", help="draw excess, planned removal and residual")
