"""``teleosand validate`` and ``teleosand simulate``: thesis Table 4.1 and scenario files."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ..errors import MissingExtraError
from ._options import command, load_any_scenario, quantity, sheet, write_json


@contextmanager
def _progress_bars(enabled: bool) -> Iterator[Callable[[str], Callable[[int, int], None] | None]]:
    """A factory of per-simulation progress callbacks drawing tqdm bars on stderr."""
    from tqdm import tqdm

    bars: list[Any] = []

    def make(name: str) -> Callable[[int, int], None] | None:
        if not enabled:
            return None
        # disable=None: no bars where stderr is not a terminal (logs, CI, pipes)
        bar = tqdm(total=0, desc=name, unit="sample", leave=False, file=sys.stderr, disable=None)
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


def _cmd_validate(args: argparse.Namespace) -> int:
    """Reproduce the simulations of thesis Table 4.1 (the main job).

    Run the eight Table 4.1 scenarios (four parts, constant force and depth control), print
    them beside the thesis's numbers and write figures. Exits 1 if a cell is more than 3 % off
    or the contact cases differ from the thesis's account. With --tools, run the scenarios
    like Table 4.1 for a palm sander, a rotary polisher and a belt sander instead.
    """
    from tqdm import tqdm

    from .. import validation
    from ..files.scenario import TABLE_4_1

    if args.tools:
        return _validate_tools(args)
    with _progress_bars(not args.no_progress) as make:
        overall = tqdm(
            total=len(TABLE_4_1),
            desc="Table 4.1",
            unit="cell",
            disable=True if args.no_progress else None,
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
        write_json(args.json, records)
    return 0 if validation.all_within(cells) else 1


def _validate_tools(args: argparse.Namespace) -> int:
    """``validate --tools``: the table of depth control against constant force per tool."""
    from .. import validation

    with _progress_bars(not args.no_progress) as make:
        cells = validation.run_tools(
            grid=args.grid, overrides=args.set, engine=args.engine, progress=make
        )
    print(validation.tools_table_text(cells))
    if not args.no_figures:
        try:
            written = validation.write_tool_figures(cells, args.out)
        except MissingExtraError as err:
            print(f"\nfigures skipped: {err}")
        else:
            print(f"\n{len(written)} figures in {args.out}/")
    if args.json:
        records = []
        for c in cells:
            for cell in (c.force, c.depth):
                rec = validation.record(cell.scenario, cell.result)
                rec.update(tool=c.tool, tool_label=cell.scenario.tool_label)
                records.append(rec)
        write_json(args.json, records)
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    """Run a scenario file.

    Simulate the scenario in SCENARIO (a TOML file, or the name of a built-in scenario such as
    table41-partial-depth) and print its metrics.
    """
    from .. import validation
    from ..sim import plots
    from ..sim.metrics import region

    scenario = load_any_scenario(args.scenario, args.set)
    if args.grid is not None:
        scenario = dataclasses.replace(scenario, grid=args.grid)
    with _progress_bars(not args.no_progress) as make:
        result = scenario.run(engine=args.engine, progress=make(scenario.name))
    rec = validation.record(scenario, result)
    print(f"scenario     {scenario.name}" + (f" ({scenario.source})" if scenario.source else ""))
    print(f"{'tool':<13}{scenario.tool_label}")
    for key in ("part", "trajectory", "strategy"):
        print(f"{key:<13}{rec[key]}")
    if scenario.actuation is not None:
        print(f"{'actuation':<13}{scenario.actuation.label}")
    print(
        f"{'force':<13}mean {rec['force_mean_N']:.3f} N, max {rec['force_max_N']:.3f} N; "
        f"cases visited: {', '.join(rec['cases_visited'])}"
    )
    print(f"{'max depth':<13}{rec['depth_max_m'] * 1e6:.4g} um")
    if "wear" in rec:
        print(f"{'sheet':<13}{sheet(rec['wear'])}")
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
        write_json(args.json, rec)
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
    quantity(
        p,
        "--grid",
        "m",
        example_unit="mm",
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


def add_parsers(sub: Any) -> None:
    """Add ``validate`` and ``simulate`` to the ``teleosand`` sub-command parser."""
    p = command(sub, "validate", _cmd_validate)
    p.add_argument(
        "--out",
        default="out/validate",
        metavar="DIR",
        help="folder for the PNG figures (default out/validate)",
    )
    p.add_argument("--no-figures", action="store_true", help="do not draw figures")
    p.add_argument(
        "--tools",
        action="store_true",
        help="the scenarios like Table 4.1 for a palm, a rotary and a belt sander instead",
    )
    _add_run_arguments(p)
    p = command(sub, "simulate", _cmd_simulate)
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file or built-in name")
    p.add_argument("--out", metavar="FILE.npz", help="save the result (depth map and series)")
    p.add_argument("--figures", metavar="DIR", help="write PNG figures into DIR")
    _add_run_arguments(p)
