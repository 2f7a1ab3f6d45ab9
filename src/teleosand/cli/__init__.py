"""The ``teleosand`` command line: the one place that parses units and paths from people."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .. import __version__
from ..errors import (
    EnvironmentProblemError,
    InvalidInputError,
    MissingExtraError,
    TeleosandError,
)
from ..files.presets import DEFAULT_PRESET, load_preset, preset_names
from ..files.units import quantity_type
from ..removal import ContactCase, LawResult, depth_for_force, force_for_depth
from . import geometry as cli_geometry
from . import ros as cli_ros
from . import teleop as cli_teleop
from . import virtual as cli_virtual

__all__ = ["EXIT_BAD_INPUT", "EXIT_BUG", "EXIT_ENVIRONMENT", "build_parser", "exit_code", "main"]


def _add_law_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--speed",
        type=quantity_type("m/s", "--speed"),
        required=True,
        help="travel speed of the sander, e.g. 0.1m/s or 100mm/s",
    )
    p.add_argument(
        "--k1",
        type=quantity_type("1/m", "--k1"),
        default=0.0,
        help="larger principal curvature, 1/m (default 0, flat)",
    )
    p.add_argument(
        "--k2",
        type=quantity_type("1/m", "--k2"),
        default=0.0,
        help="smaller principal curvature, 1/m (default 0)",
    )
    p.add_argument(
        "--heading",
        type=quantity_type("rad", "--heading"),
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


def _run_law(args: argparse.Namespace, law: Callable[..., LawResult], value: float) -> int:
    """``force_for_depth`` or ``depth_for_force`` on the preset, printed."""
    preset = load_preset(args.preset)
    r = law(
        value,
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


def _cmd_force(args: argparse.Namespace) -> int:
    return _run_law(args, force_for_depth, args.depth)


def _cmd_depth(args: argparse.Namespace) -> int:
    return _run_law(args, depth_for_force, args.force)


@contextmanager
def _progress_bars(enabled: bool) -> Iterator[Callable[[str], Callable[[int, int], None] | None]]:
    """A factory of per-simulation progress callbacks drawing tqdm bars on stderr."""
    from tqdm import tqdm

    bars: list[Any] = []

    def make(name: str) -> Callable[[int, int], None] | None:
        if not enabled:
            return None
        bar = tqdm(total=0, desc=name, unit="sample", leave=False, file=sys.stderr)
        bars.append(bar)

        def update(done: int, total: int) -> None:
            bar.total = total
            bar.update(done - bar.n)
            if done >= total:
                bar.close()

        return update

    try:
        yield make
    finally:
        for bar in bars:
            bar.close()


def _write_json(path: str, payload: object) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")


def _cmd_validate(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .. import validation
    from ..files.scenario import TABLE_4_1

    with _progress_bars(not args.no_progress) as make:
        overall = tqdm(
            total=len(TABLE_4_1),
            desc="Table 4.1",
            unit="cell",
            disable=args.no_progress,
            file=sys.stderr,
        )

        def per_cell(name: str) -> Callable[[int, int], None] | None:
            overall.update(0)
            inner = make(name)

            def update(done: int, total: int) -> None:
                if inner is not None:
                    inner(done, total)
                if done >= total:
                    overall.update(1)

            return update

        try:
            cells = validation.run_table_4_1(
                grid=args.grid, overrides=args.set, engine=args.engine, progress=per_cell
            )
        finally:
            overall.close()
    print(validation.table_text(cells))
    if not args.no_figures:
        try:
            written = validation.write_figures(cells, args.out)
        except MissingExtraError as err:  # the table is the result; figures are optional
            print(f"\nfigures skipped: {err}")
        else:
            print(f"\n{len(written)} figures in {args.out}/")
    if args.json:
        records = []
        for c in cells:
            rec = validation.record(c.scenario, c.result)
            rec.update(part=c.part, strategy=c.strategy, within_tolerance=c.within_tolerance)
            records.append(rec)
        _write_json(args.json, records)
    return 0 if validation.all_within(cells) else 1


def _load_any_scenario(name: str, overrides: Sequence[str]) -> Any:
    from ..files.scenario import builtin_names, load_builtin, load_scenario

    if not Path(name).exists() and name in builtin_names():
        return load_builtin(name, overrides)
    return load_scenario(name, overrides)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .. import validation
    from ..sim import plots
    from ..sim.metrics import region

    scenario = _load_any_scenario(args.scenario, args.set)
    if args.grid is not None:
        scenario = dataclasses.replace(scenario, grid=args.grid)
    with _progress_bars(not args.no_progress) as make:
        result = scenario.run(engine=args.engine, progress=make(scenario.name))
    rec = validation.record(scenario, result)
    print(f"scenario     {scenario.name}" + (f" ({scenario.source})" if scenario.source else ""))
    for key in ("part", "trajectory", "strategy"):
        print(f"{key:<13}{rec[key]}")
    if scenario.actuation is not None:
        print(f"{'actuation':<13}{scenario.actuation.label}")
    print(
        f"{'force':<13}mean {rec['force_mean_N']:.3f} N, max {rec['force_max_N']:.3f} N; "
        f"cases visited: {', '.join(rec['cases_visited'])}"
    )
    print(f"{'max depth':<13}{rec['depth_max_m'] * 1e6:.4g} um")
    print()
    print(f"{'region':<20}{'profile':<12}{'rms':>9}{'eq. 4.1':>9}{'min-max':>9}")
    for name, entry in rec["regions"].items():
        for profile in ("centreline", "area", "mean_depth"):
            if profile in entry:
                v = entry[profile]
                print(
                    f"{name:<20}{profile:<12}{_fmt(v['rms']):>9}{_fmt(v['rms_eq41']):>9}"
                    f"{_fmt(v['minmax']):>9}"
                )
        if "mean_depth_error" in entry:
            print(
                f"{name:<20}mean depth vs {rec['depth_promised_m'] * 1e6:.4g} um promised: "
                f"RMS error {100 * entry['mean_depth_error']:.2f} %"
            )
    if "thesis_rms" in rec:
        print(
            f"\nrms {rec['rms']:.4f} vs {rec['thesis_rms']:.4g} ({rec['reference_source']}): "
            f"{rec['diff_percent']:+.2f} %"
        )
    if args.out:
        result.save(args.out)
        print(f"\nresult written to {args.out}")
    if args.figures:
        folder = Path(args.figures)
        labelled = [(scenario.strategy.label, result)]
        where = region(result, scenario.region, band=scenario.band)
        title = scenario.part.label
        plots.plot_depth_maps(labelled, folder / f"{scenario.name}-depth-map.png", title)
        plots.plot_centrelines(labelled, where, folder / f"{scenario.name}-centreline.png", title)
        plots.plot_mean_depths(
            labelled,
            folder / f"{scenario.name}-mean-depth.png",
            title,
            validation.promised_depth(scenario),
        )
        plots.plot_forces(labelled, folder / f"{scenario.name}-force.png", title)
        print(f"figures written to {folder}/")
    if args.json:
        _write_json(args.json, rec)
    return 0


def _fmt(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.4f}"


def _add_run_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario field, e.g. --set strategy.width=thesis (repeatable)",
    )
    p.add_argument(
        "--grid",
        type=quantity_type("m", "--grid"),
        default=None,
        help="grid spacing, e.g. 0.125mm (default: the scenario's)",
    )
    p.add_argument(
        "--engine",
        default="fast",
        choices=("fast", "window", "reference"),
        help="removal accumulation; all give the same result (default fast)",
    )
    p.add_argument("--json", metavar="FILE", help="write the results as JSON to FILE")
    p.add_argument("--no-progress", action="store_true", help="no progress bars on stderr")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="teleosand",
        description="Material-removal control for teleoperated robotic orbital sanding.",
    )
    parser.add_argument("--version", action="version", version=f"teleosand {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "force",
        help="contact force that removes a given average depth",
        description="Contact force that removes --depth in one pass.",
    )
    p.add_argument(
        "--depth",
        type=quantity_type("m", "--depth"),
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
        "--force",
        type=quantity_type("N", "--force"),
        required=True,
        help="contact force, e.g. 18.5N",
    )
    _add_law_arguments(p)
    p.set_defaults(run=_cmd_depth)

    p = sub.add_parser(
        "validate",
        help="reproduce the simulations of thesis Table 4.1 (the main job)",
        description="Run the eight Table 4.1 scenarios (four parts, constant force and depth "
        "control), print them beside the thesis's numbers and write figures. Exits 1 if a "
        "cell is more than 3 %% off or the contact cases differ from the thesis's account.",
    )
    p.add_argument(
        "--out",
        default="out/validate",
        metavar="DIR",
        help="folder for the PNG figures (default out/validate)",
    )
    p.add_argument("--no-figures", action="store_true", help="do not draw figures")
    _add_run_arguments(p)
    p.set_defaults(run=_cmd_validate)

    p = sub.add_parser(
        "simulate",
        help="run a scenario file",
        description="Simulate the scenario in SCENARIO (a TOML file, or the name of a "
        "built-in scenario such as table41-partial-depth) and print its metrics.",
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file or built-in name")
    p.add_argument("--out", metavar="FILE.npz", help="save the result (depth map and series)")
    p.add_argument("--figures", metavar="DIR", help="write PNG figures into DIR")
    _add_run_arguments(p)
    p.set_defaults(run=_cmd_simulate)
    cli_teleop.add_parsers(sub)
    cli_ros.add_parsers(sub)
    cli_geometry.add_parsers(sub)
    cli_virtual.add_parsers(sub)
    return parser


#: Exit codes of every command: what went wrong, by cause (see :mod:`teleosand.errors`).
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_ENVIRONMENT, EXIT_BUG = 0, 1, 2, 3, 4


def exit_code(err: BaseException) -> int:
    """The exit code for an error that reached the command line.

    2 for bad input (:class:`~teleosand.errors.InvalidInputError`), 3 for a problem of the
    machine (:class:`~teleosand.errors.EnvironmentProblemError`, or an ``OSError`` such as an
    unwritable output folder), 4 for anything else teleosand raised on purpose (a bug).
    """
    if isinstance(err, InvalidInputError):
        return EXIT_BAD_INPUT
    if isinstance(err, EnvironmentProblemError | OSError):
        return EXIT_ENVIRONMENT
    return EXIT_BUG


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``teleosand`` console script and of ``python -m teleosand``.

    Every error teleosand raises on purpose is caught here, once, and printed as one line
    naming the command; the exit code says its cause (:func:`exit_code`). ``argparse``
    itself exits with 2 on a malformed command line.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except (TeleosandError, OSError) as err:
        print(f"teleosand {args.command}: {err}", file=sys.stderr)
        return exit_code(err)
    except KeyboardInterrupt:
        return 130
