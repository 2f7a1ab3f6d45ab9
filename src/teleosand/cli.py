"""The ``teleosand`` command line: the one place that parses units and paths from people."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence

from .presets import DEFAULT_PRESET, load_preset, preset_names
from .removal import ContactCase, InvalidParameterError, depth_for_force, force_for_depth
from .units import parse_quantity

__all__ = ["main"]


def _quantity(unit: str, name: str) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            return parse_quantity(text, unit, name=name)
        except InvalidParameterError as err:
            raise argparse.ArgumentTypeError(str(err)) from None

    parse.__name__ = f"quantity in {unit}"
    return parse


def _add_law_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--speed",
        type=_quantity("m/s", "--speed"),
        required=True,
        help="travel speed of the sander, e.g. 0.1m/s or 100mm/s",
    )
    p.add_argument(
        "--k1",
        type=_quantity("1/m", "--k1"),
        default=0.0,
        help="larger principal curvature, 1/m (default 0, flat)",
    )
    p.add_argument(
        "--k2",
        type=_quantity("1/m", "--k2"),
        default=0.0,
        help="smaller principal curvature, 1/m (default 0)",
    )
    p.add_argument(
        "--heading",
        type=_quantity("rad", "--heading"),
        default="90deg",
        help="angle between travel and the k2 direction, e.g. 90deg (default)",
    )
    p.add_argument(
        "--preset",
        default=DEFAULT_PRESET,
        choices=preset_names(),
        help=f"sander and Preston coefficient (default {DEFAULT_PRESET})",
    )
    p.add_argument(
        "--width",
        default="exact",
        choices=("exact", "thesis"),
        help="removal-width model (default exact)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _print_law(
    result_force: float,
    depth: float,
    compression: float,
    width: float,
    case: ContactCase,
    preset: str,
    as_json: bool,
) -> None:
    if as_json:
        print(
            json.dumps(
                {
                    "force_N": result_force,
                    "depth_m": depth,
                    "compression_m": compression,
                    "width_m": width,
                    "case": case.name.lower(),
                    "thesis_case": case.thesis_code,
                    "preset": preset,
                }
            )
        )
        return
    print(f"force        {result_force:10.4f} N")
    print(f"depth        {depth * 1e6:10.4f} um")
    print(f"contact case {case.name.lower().replace('_', ' '):>10}")
    print(f"compression  {compression * 1e3:10.4f} mm")
    print(f"width        {width * 1e3:10.4f} mm")


def _cmd_force(args: argparse.Namespace) -> int:
    preset = load_preset(args.preset)
    r = force_for_depth(
        args.depth,
        args.speed,
        args.k1,
        args.k2,
        args.heading,
        sander=preset.sander,
        preston=preset.preston,
        width=args.width,
    )
    _print_law(
        float(r.force),
        float(r.depth),
        float(r.compression),
        float(r.width),
        ContactCase(int(r.case)),
        preset.name,
        args.json,
    )
    return 0


def _cmd_depth(args: argparse.Namespace) -> int:
    preset = load_preset(args.preset)
    r = depth_for_force(
        args.force,
        args.speed,
        args.k1,
        args.k2,
        args.heading,
        sander=preset.sander,
        preston=preset.preston,
        width=args.width,
    )
    _print_law(
        float(r.force),
        float(r.depth),
        float(r.compression),
        float(r.width),
        ContactCase(int(r.case)),
        preset.name,
        args.json,
    )
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="teleosand",
        description="Material-removal control for teleoperated robotic orbital sanding.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "force",
        help="contact force that removes a given average depth",
        description="Contact force that removes --depth in one pass.",
    )
    p.add_argument(
        "--depth",
        type=_quantity("m", "--depth"),
        required=True,
        help="target average depth, e.g. 10um",
    )
    _add_law_arguments(p)
    p.set_defaults(run=_cmd_force)

    p = sub.add_parser(
        "depth",
        help="average depth one pass removes at a given force",
        description="Average depth one pass removes with contact --force.",
    )
    p.add_argument(
        "--force", type=_quantity("N", "--force"), required=True, help="contact force, e.g. 18.5N"
    )
    _add_law_arguments(p)
    p.set_defaults(run=_cmd_depth)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``teleosand`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except InvalidParameterError as err:
        print(f"teleosand {args.command}: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
