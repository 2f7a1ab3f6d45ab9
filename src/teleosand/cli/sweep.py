"""``teleosand sweep``: a scenario over a grid of overrides, on a Dask cluster, into Parquet."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ..errors import InvalidParameterError
from ._options import command

#: Rows of the short table printed at the end; the rest are in the Parquet table.
SHOWN_ROWS = 20


@contextmanager
def _bar(enabled: bool) -> Iterator[Callable[[int, int], None]]:
    """A ``progress(done, total)`` callback drawing one tqdm bar on stderr."""
    from tqdm import tqdm

    # disable=None: no bar where stderr is not a terminal (logs, CI, pipes)
    disable = None if enabled else True
    bar = tqdm(total=0, desc="sweep", unit="run", file=sys.stderr, disable=disable)

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    try:
        yield update
    finally:
        bar.close()


def _sweep_of(name: str, axes: Sequence[Any], fixed: Sequence[str], centreline: bool) -> Any:
    from ..files.scenario import builtin_names
    from ..study.sweep import Sweep

    if Path(name).exists():
        return Sweep.from_file(name, axes, fixed, centreline_only=centreline)
    if name in builtin_names():
        return Sweep.builtin(name, axes, fixed, centreline_only=centreline)
    raise InvalidParameterError(
        "SCENARIO", name, f"a scenario file or a built-in name ({', '.join(builtin_names())})"
    )


def _cmd_sweep(args: argparse.Namespace) -> int:
    """Run a scenario over a grid of overrides on a Dask cluster.

    Run SCENARIO (a TOML file or a built-in name) once for every combination of the --grid
    values (the cartesian product), as tasks on a local cluster of worker processes or on the
    scheduler at --scheduler, and write one Parquet row per run (its overrides, metrics or
    error, wall time and worker) into --out as it finishes. Runs already in --out are
    skipped, so a sweep that was stopped resumes; runs that failed are run again only with
    --retry-failed. Exits 1 if a run of the grid failed.
    """
    from ..study.sweep import PARTS, RESULTS, finished_runs, parse_grid, read_results, run_sweep

    axes = parse_grid(args.grid)
    sweep = _sweep_of(args.scenario, axes, args.set, args.centreline_only)
    total = len(sweep.runs())
    try:
        with _bar(not args.no_progress) as progress:
            summary = run_sweep(
                sweep,
                args.out,
                workers=args.workers,
                scheduler=args.scheduler,
                zarr=args.zarr,
                retry_failed=args.retry_failed,
                progress=progress,
            )
    except KeyboardInterrupt:
        kept = finished_runs(sweep, args.out)
        print(
            f"teleosand sweep: interrupted: {kept} of {total} runs in {Path(args.out) / PARTS}/ "
            f"(no {RESULTS} yet); the same command resumes, running the {total - kept} left",
            file=sys.stderr,
        )
        return 130
    shape = " x ".join(f"{a.key} ({len(a.values)})" for a in axes) or "no axes"
    where = args.scheduler or f"{summary.workers} local worker processes"
    print(f"{'sweep':<12}{sweep.source}: {total} runs, {shape}")
    print(
        f"{'runs':<12}{summary.ran} run now on {where if summary.ran else 'no cluster'}, "
        f"{summary.skipped} finished before (skipped); {summary.failed} failed in all"
    )
    print(f"{'table':<12}{summary.results} ({total} rows)")
    if summary.zarr is not None:
        print(f"{'depth maps':<12}{summary.zarr} (one array per run id, m)")
    print(f"{'wall time':<12}{summary.wall_s:.1f} s")
    print()
    print(_short_table(read_results(args.out), [a.key for a in axes]))
    return 1 if summary.failed else 0


def _short_table(rows: Sequence[dict[str, Any]], keys: Sequence[str]) -> str:
    """The first rows: id, grid values, status, centreline RMS, mean force, or the error."""
    width = {k: max(len(k), *(len(str(r.get(k, ""))) for r in rows)) for k in keys}
    head = f"{'run id':<18}" + "".join(f"{k:<{width[k] + 2}}" for k in keys)
    lines = [head + f"{'status':<8}{'rms':>8}{'force N':>9}{'wall s':>8}"]
    for r in rows[:SHOWN_ROWS]:
        line = f"{r['run_id']:<18}" + "".join(f"{r.get(k, '')!s:<{width[k] + 2}}" for k in keys)
        if r["status"] == "ok":
            rms = "n/a" if r.get("rms") is None else f"{r['rms']:.4f}"
            line += f"{'ok':<8}{rms:>8}{r['force_mean_N']:>9.3f}{r['wall_s']:>8.2f}"
        else:
            message = str(r.get("error_message", ""))
            line += f"{'failed':<8}  {r['error_type']}: {message[:60]}"
            line += "..." if len(message) > 60 else ""
        lines.append(line)
    if len(rows) > SHOWN_ROWS:
        lines.append(f"... and {len(rows) - SHOWN_ROWS} more rows in the table")
    return "\n".join(lines)


def add_parsers(sub: Any) -> None:
    """Add ``sweep`` to the ``teleosand`` sub-command parser."""
    p = command(sub, "sweep", _cmd_sweep)
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file or built-in name")
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        required=True,
        metavar="KEY=V1,V2",
        help="an axis: a scenario key and its values, e.g. --grid strategy.force=20N,30N, "
        "--grid grid=1mm,2mm (the grid spacing) or --grid seed=0,1,2 (repeatable: the "
        "cartesian product)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario field in every run, e.g. --set grid=2mm (repeatable)",
    )
    p.add_argument(
        "--out",
        default="out/sweep",
        metavar="DIR",
        help="folder of the results (default out/sweep): parts/, results.parquet, depth.zarr",
    )
    cluster = p.add_mutually_exclusive_group()
    cluster.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the local cluster (default: one per core)",
    )
    cluster.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask scheduler at ADDRESS (e.g. tcp://host:8786) instead",
    )
    p.add_argument("--zarr", action="store_true", help="also store the depth maps (Zarr)")
    p.add_argument(
        "--retry-failed", action="store_true", help="run again the runs recorded as failed"
    )
    p.add_argument(
        "--centreline-only", action="store_true", help="simulate the centreline only (faster)"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
