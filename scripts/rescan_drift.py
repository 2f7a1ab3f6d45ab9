"""A re-scan against a wrong Preston coefficient in the to-surface mode: the drift and its fix.

A flat 200 x 120 mm part carries a skim coat of fairing compound, 0.25 mm at its centre and
0.2 mm at the rim of the band the pad's centre covers (an elliptical patch larger than the
part). The whole teleoperation loop sands it in surface mode: the 57 mm pad, a scripted
operator holding the trigger, strokes along x at 40 mm/s, rows 10 mm apart across the part,
five sweeps up and down, 30 um at most a pass, the controller ticking at 50 Hz. The
controller's Preston coefficient is the thesis's, and the part is sanded with ``factor``
times it: 0.7 (the controller believes it removes more than it does) and 1.3 (less). For each
factor four sessions: the true coefficient (what the mode leaves without drift); no re-scan;
a re-scan once the controller believes half the filler gone (a synthetic scan of the part as
it then is, 0.5 mm range noise on 0.5 mm pixels, made into an excess map by local quadric fits
over a ``--window`` square with their sigma); and the same re-scan without noise.

It prints, per factor and session, the true filler left on the judged cells (max and mean),
the deepest point below the nominal surface and the area past the tolerance, the re-scan
map's sigma and its error against the truth, and the controller's reasons; it draws the true
remaining excess and the centreline (``--out``).

Run from the repository root (matplotlib is in the [plots] extra; about 10 minutes on a
loaded 2-core machine, most of it in the 40 mm fits)::

    .venv/bin/python scripts/rescan_drift.py [--out docs/img/rescan_drift.png]
        [--factors 0.7,1.3] [--sweeps 5] [--rescan-left 0.5] [--tolerance 30um]
        [--max-depth 30um] [--noise 0.5mm] [--window 40mm] [--rate 50Hz]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from teleosand.files.units import quantity_type
from teleosand.parts import FlatPart
from teleosand.parts.filler import Strip
from teleosand.removal import Preston, Sander
from teleosand.study.rescan import DriftSession, DriftSetting, Raster, drift_study, plot_drift

KP = Preston(1.362e-9)  # thesis ch. 4
PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)  # the 57 mm pad of thesis sec. 4.2
PART = FlatPart(0.2, 0.12)
FILLER = (Strip(0.0, 0.0, length=0.6, width=0.36, height=0.25e-3),)  # a skim coat


def _line(s: DriftSession) -> str:
    return (
        f"  {s.label:<31} residual max {s.residual_max * 1e6:6.1f} um, mean "
        f"{s.residual_mean * 1e6:5.1f} um; deepest below {s.deepest * 1e6:5.1f} um; past the "
        f"tolerance {s.crossed_area * 1e6:6.0f} mm^2; ticks {s.reasons}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    q = quantity_type
    parser.add_argument("--out", default="docs/img/rescan_drift.png", help="PNG to write")
    parser.add_argument("--factors", default="0.7,1.3",
                        help="true over believed coefficients, comma-separated")  # fmt: skip
    parser.add_argument("--sweeps", type=int, default=5, help="sweeps of the raster")
    parser.add_argument("--rescan-left", type=float, default=0.5,
                        help="re-scan when the controller believes this share is left")  # fmt: skip
    parser.add_argument("--tolerance", type=q("m", "--tolerance", require_unit=True),
                        default=30e-6, help="below the surface allowed (default 30um)")  # fmt: skip
    parser.add_argument("--max-depth", type=q("m", "--max-depth", require_unit=True),
                        default=30e-6, help="depth of a pass at full trigger (30um)")  # fmt: skip
    parser.add_argument("--noise", type=q("m", "--noise", require_unit=True), default=0.5e-3,
                        help="the re-scan's range noise (default 0.5mm)")  # fmt: skip
    parser.add_argument("--rate", type=q("Hz", "--rate", require_unit=True), default=50.0,
                        help="controller ticks a second (default 50Hz)")  # fmt: skip
    parser.add_argument("--window", type=q("m", "--window", require_unit=True), default=40e-3,
                        help="the re-scan map's fitting window (default 40mm)")  # fmt: skip
    args = parser.parse_args()
    try:
        factors = [float(f) for f in args.factors.split(",")]
    except ValueError:
        parser.error(f"--factors: {args.factors!r} is not a comma-separated list of numbers")

    raster = Raster.over(PART, PAD, row_step=0.01, speed=0.04, margin=1.5e-3)
    studies = []
    start = time.perf_counter()
    for factor in factors:
        setting = DriftSetting(
            PART, FILLER, PAD, KP, factor, raster, args.sweeps, args.max_depth,
            args.tolerance, noise=args.noise, window=args.window, rate=args.rate,
        )  # fmt: skip
        study = drift_study(setting, rescan_left=args.rescan_left, noiseless=True, refit=True)
        studies.append(study)
        b = study.with_rescan
        assert b.rescan is not None
        assert b.remaining_at_rescan is not None
        assert b.believed_at_rescan is not None
        known = b.filled & b.rescan.known
        err = (b.rescan.thickness - b.remaining_at_rescan)[known]
        drift = (b.believed_at_rescan - b.remaining_at_rescan)[b.filled]
        print(f"true / believed Preston coefficient {factor:g} ({setting.duration:.0f} s, "
              f"re-scan at {b.rescan_at:.0f} s):")  # fmt: skip
        print(f"  before the re-scan the controller's belief was off by {drift.mean() * 1e6:+.1f}"
              f" um on average ({np.abs(drift).max() * 1e6:.1f} um at most)")  # fmt: skip
        print(f"  re-scan map: sigma {study.sigma * 1e6:.1f} um (median), error against the "
              f"truth {err.mean() * 1e6:+.1f} um mean, {err.std() * 1e6:.1f} um sd, "
              f"{np.abs(err).max() * 1e6:.1f} um at most")  # fmt: skip
        for session in (study.reference, study.without, b, study.noiseless, study.refitted):
            assert session is not None
            print(_line(session))
        fit = study.refitted.fit if study.refitted is not None else None
        if fit is not None:
            print(f"  refitted: measured over tracked removal {fit.factor:.3f} "
                  f"± {fit.standard_error:.3f}, {fit.cells} cells (true {factor:g})")  # fmt: skip
    out = plot_drift(studies, args.out)
    print(f"wrote {out} in {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
