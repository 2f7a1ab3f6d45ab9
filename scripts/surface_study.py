"""The acceptance study of sanding to the surface: scripted participants and the dwell bound.

Scripted participants (``teleosand.experiments.participants``) work through the built-in
``surface-virtual`` protocol - filler (a dome, a strip, a cluster) on a flat and on the
thesis's curved part, each sanded with constant force, depth control and the controller's
to-surface mode - and, for each part, the offline dwell-time bound (``teleosand.study.dwell``:
a constant-force raster along the travel planned by non-negative least squares, run through
the simulator) is computed on the same excess map. Every run is judged over the band the pad
swept by the residual excess RMS, the area sanded deeper than the tolerance below the nominal
surface, and the time to finish. The table goes to CSV and Markdown, the figures to PNG.

These participants are scripted: their numbers test the method, not people.

Run from the repository root (matplotlib is in the [plots] extra; about 2 minutes with the
defaults on these loaded 2-core machines)::

    .venv/bin/python scripts/surface_study.py [--participants 6] [--seed 0]
        [--out out/surface-study] [--figures docs/img] [--db FILE] [--grid 0.5mm] [--spacing 5mm]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from teleosand.experiments.analysis import surface_trial_metrics
from teleosand.experiments.participants import ScriptedOperator, run_simulated_participant
from teleosand.experiments.protocol import Condition, load_builtin_protocol
from teleosand.experiments.session import station_for
from teleosand.experiments.storage import Storage
from teleosand.files.units import quantity_type
from teleosand.study.surface import dwell_bound, plot_profiles, plot_study, study_rows, write_table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    q = quantity_type
    parser.add_argument("--participants", type=int, default=6,
                        help="scripted participants (6: one balanced block of orders)")  # fmt: skip
    parser.add_argument("--seed", type=int, default=0, help="seed of their habits")
    parser.add_argument("--protocol", default="surface-virtual", help="built-in protocol")
    parser.add_argument("--out", default="out/surface-study", help="folder of the table")
    parser.add_argument("--figures", default="docs/img", help="folder of the figures")
    parser.add_argument("--db", default=None, help="SQLite file to keep (default: temporary)")
    parser.add_argument("--grid", type=q("m", "--grid", require_unit=True), default=None,
                        help="removal grid instead of the protocol's (0.5mm)")  # fmt: skip
    parser.add_argument("--spacing", type=q("m", "--spacing", require_unit=True), default=5e-3,
                        help="dwell positions' spacing along the row (default 5mm)")  # fmt: skip
    parser.add_argument("--trial-duration", type=q("s", "--trial-duration", require_unit=True),
                        default=None, help="trial limit instead of the protocol's")  # fmt: skip
    args = parser.parse_args()
    if args.participants < 1:
        parser.error("--participants: at least 1")

    protocol = load_builtin_protocol(args.protocol)
    changes: dict[str, object] = {"practice": None}  # a practice is not analysed
    if args.grid is not None:
        changes["grid"] = args.grid
    if args.trial_duration is not None:
        changes["trial_duration"] = args.trial_duration
    protocol = dataclasses.replace(protocol, **changes)  # type: ignore[arg-type]
    filled = {n: s for n, s in protocol.parts.items() if s.has_filler}
    if not filled:
        parser.error(f"--protocol {args.protocol}: no part with filler")
    start = time.perf_counter()
    folder = Path(tempfile.mkdtemp(prefix="surface-study-"))
    db = Storage(Path(args.db) if args.db else folder / "study.sqlite")
    rng = np.random.default_rng(args.seed)
    for _ in tqdm(range(args.participants), desc="participants", unit="participant"):
        run_simulated_participant(db, protocol, ScriptedOperator.random(rng))
    trials = surface_trial_metrics(db)

    bounds = []
    for name, spec in tqdm(filled.items(), desc="dwell bound", unit="part"):
        excess = spec.excess(protocol.grid)
        assert excess is not None
        travel = station_for(protocol, Condition(name, "force")).travel
        bounds.append(
            dwell_bound(name, spec.part, excess, sander=protocol.sander,
                        preston=protocol.preston, force=spec.max_force,
                        tolerance=spec.tolerance, travel=travel, spacing=args.spacing,
                        max_speed=protocol.operator.max_speed)
        )  # fmt: skip
    rows = study_rows(trials, bounds)

    out = Path(args.out)
    write_table(rows, out / "surface_study.csv", out / "surface_study.md")
    figures = Path(args.figures)
    plot_study(rows, trials, figures / "surface_study.png",
               title=f"Sanding to the surface: {args.participants} scripted participants "
               "and the dwell-time bound")  # fmt: skip
    removals: dict[tuple[str, str], list[np.ndarray]] = {}
    for t in trials:
        removals.setdefault((t.part, t.method), []).append(db.depth_map(t.trial_id).depth)
    for b in bounds:
        removals[(b.part, "dwell")] = [b.removal]
    excesses = {b.part: b.plan.excess for b in bounds}
    plot_profiles(excesses, removals, {n: s.tolerance for n, s in filled.items()},
                  figures / "surface_study_profiles.png")  # fmt: skip
    db.close()

    print((out / "surface_study.md").read_text("utf-8"), end="")
    for b in bounds:
        used = int((b.plan.times > 0).sum())
        print(f"dwell bound, {b.part}: {used} of {b.plan.times.size} positions, "
              f"{b.plan.times.sum():.2f} s dwell + {b.plan.travel_time:.2f} s travel")  # fmt: skip
    print(f"wrote {out}/surface_study.{{csv,md}}, {figures}/surface_study{{,_profiles}}.png "
          f"in {time.perf_counter() - start:.0f} s", file=sys.stderr)  # fmt: skip


if __name__ == "__main__":
    main()
