"""``teleosand force`` and ``teleosand depth``: the removal law at one point, printed."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from typing import Any

from ..files.presets import DEFAULT_PRESET, load_preset, preset_names
from ..removal import ContactCase, LawResult, tool_depth_for_force, tool_force_for_depth
from ._options import command, quantity


def _add_law_arguments(p: argparse.ArgumentParser) -> None:
    quantity(
        p,
        "--speed",
        "m/s",
        required=True,
        help="travel speed of the sander, e.g. 0.1m/s or 100mm/s",
    )
    quantity(
        p, "--k1", "1/m", default=0.0, help="larger principal curvature, 1/m (default 0, flat)"
    )
    quantity(p, "--k2", "1/m", default=0.0, help="smaller principal curvature, 1/m (default 0)")
    quantity(
        p,
        "--heading",
        "rad",
        default="90deg",
        help="angle between travel and the k2 direction, e.g. 90deg (default)",
    )
    p.add_argument(
        "--preset",
        default=DEFAULT_PRESET,
        metavar="NAME|FILE.toml",
        help=f"tool and Preston coefficient: {', '.join(preset_names())}, or a preset file "
        f"such as calibrate --out writes (default {DEFAULT_PRESET})",
    )
    p.add_argument(
        "--width",
        default="exact",
        choices=("exact", "thesis"),
        help="removal-width model (default exact; thesis: round orbital sanders only)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _print_law(r: LawResult, preset: str, as_json: bool) -> None:
    case = ContactCase(int(r.case))
    solutions = int(r.solutions)
    if as_json:
        record = {
            "force_N": float(r.force),
            "depth_m": float(r.depth),
            "compression_m": float(r.compression),
            "width_m": float(r.width),
            "case": case.name.lower(),
            "thesis_case": case.thesis_code,
            "solutions": solutions,
            "preset": preset,
        }
        print(json.dumps(record))
        return
    print(f"force        {float(r.force):10.4f} N")
    print(f"depth        {float(r.depth) * 1e6:10.4f} um")
    print(f"contact case {case.name.lower().replace('_', ' '):>10}")
    print(f"compression  {float(r.compression) * 1e3:10.4f} mm")
    print(f"width        {float(r.width) * 1e3:10.4f} mm")
    if solutions > 1:  # split contact: depth is not monotonic in the force here
        print(f"note         {solutions} forces remove this depth; the smallest is shown")


def _run_law(args: argparse.Namespace, law: Callable[..., LawResult], value: float) -> int:
    """The law on the preset's tool (any shape and kind), printed."""
    preset = load_preset(args.preset)
    r = law(
        value,
        args.speed,
        args.k1,
        args.k2,
        args.heading,
        tool=preset.tool,
        preston=preset.preston,
        width=args.width,
    )
    _print_law(r, preset.name, args.json)
    return 0


def _cmd_force(args: argparse.Namespace) -> int:
    """Contact force that removes a given average depth.

    Contact force that removes --depth in one pass.
    """
    return _run_law(args, tool_force_for_depth, args.depth)


def _cmd_depth(args: argparse.Namespace) -> int:
    """Average depth one pass removes at a given force.

    Average depth one pass removes with contact --force.
    """
    return _run_law(args, tool_depth_for_force, args.force)


def add_parsers(sub: Any) -> None:
    """Add ``force`` and ``depth`` to the ``teleosand`` sub-command parser."""
    p = command(sub, "force", _cmd_force)
    quantity(
        p, "--depth", "m", example_unit="um", required=True, help="target average depth, e.g. 10um"
    )
    _add_law_arguments(p)
    p = command(sub, "depth", _cmd_depth)
    quantity(p, "--force", "N", required=True, help="contact force, e.g. 18.5N")
    _add_law_arguments(p)
