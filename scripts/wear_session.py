"""A 30-minute session of depth control on one sheet that dulls, with and without compensation.

The sheet wears as the literature's volume form has it, ``eta(V) = floor + (1 - floor)
exp(-V / V0)``, by default to 40 % over 10 cm^3 removed. The session sands the thesis's
unconstrained part (250 x 60 mm, k = (2, 1.33) 1/m, the 57 mm pad, travel along k1) pass after
pass along an 85 mm, 4 s sinusoid (a pass is two strokes) with depth control at 5 um a stroke,
the controller ticking at the simulator's sample rate, three ways:

- the controller without a wear model;
- the controller fed the sheet's own model;
- the controller fed a model fitted (``teleosand.study.wear.fit_wear``) to ten coupons sanded
  one after another on another sheet of the same paper, simulated, their volumes with 1 %
  noise, so with the fit's parameter error (its Preston coefficient included).

It prints the fit with its 95 % intervals and, per case, the depth error of the first and the
last pass and the mean |error| over the session, and draws the depth error of each pass against
time (``--out``).

Run from the repository root (matplotlib is in the [plots] extra; about 10 s)::

    .venv/bin/python scripts/wear_session.py [--out docs/img/wear-session.png]
        [--duration 30min] [--depth 5um] [--floor 0.4] [--volume-scale 10cm^3]
        [--sample-rate 50Hz] [--grid 1mm]
"""

from __future__ import annotations

import argparse
import time

from teleosand.errors import InvalidParameterError
from teleosand.files.units import quantity_type
from teleosand.removal import Preston, VolumeWear
from teleosand.study.wear import fit_wear, plot_wear_session, synthetic_coupons, wear_session

KP = Preston(1.362e-9)  # thesis ch. 4


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    q = quantity_type
    parser.add_argument("--out", default="docs/img/wear-session.png", help="PNG to write")
    parser.add_argument("--duration", type=q("s", "--duration", require_unit=True),
                        default=1800.0, help="session length (default 30min)")  # fmt: skip
    parser.add_argument("--depth", type=q("m", "--depth", require_unit=True), default=5e-6,
                        help="depth asked of a stroke (default 5um)")  # fmt: skip
    parser.add_argument("--floor", type=float, default=0.4, help="worn sheet's efficiency")
    parser.add_argument("--volume-scale", type=q("m^3", "--volume-scale", require_unit=True),
                        default=10e-6, help="volume V0 of the decay (default 10cm^3)")  # fmt: skip
    parser.add_argument("--sample-rate", type=q("Hz", "--sample-rate", require_unit=True),
                        default=50.0, help="controller ticks a second (default 50Hz)")  # fmt: skip
    parser.add_argument("--grid", type=q("m", "--grid", require_unit=True), default=1e-3,
                        help="simulator grid (default 1mm)")  # fmt: skip
    args = parser.parse_args()

    try:
        truth = VolumeWear(args.floor, args.volume_scale)
    except InvalidParameterError as err:  # a floor outside 0 to 1: a usage error, not a crash
        parser.error(str(err))
    start = time.perf_counter()
    coupons = synthetic_coupons(truth, KP, count=10, minutes=1.0, noise=0.01, seed=1)
    fit = fit_wear(coupons)
    print(f"fit to {len(coupons)} one-minute coupons at 30 N, volumes with 1 % noise:")
    for name, value, (lo, hi), scale, unit, true in (
        ("floor", fit.wear.floor, fit.floor_interval, 1.0, "", truth.floor),
        ("V0", fit.wear.volume_scale, fit.volume_scale_interval, 1e6, " cm^3", truth.volume_scale),
        ("k_p", fit.preston.coefficient, fit.preston_interval, 1e9, "e-9", KP.coefficient),
    ):
        print(f"  {name:6s} {value * scale:.4g}{unit}  95 % [{lo * scale:.4g}, {hi * scale:.4g}]"
              f"  (true {true * scale:.4g})")  # fmt: skip
    print(f"  relative residual RMS {100 * fit.residual_rms:.2f} %")
    session = wear_session(truth, preston=KP, minutes=args.duration / 60.0, depth=args.depth,
                           sample_rate=args.sample_rate, grid=args.grid, fit=fit)  # fmt: skip
    print(f"{session.t.size} passes of {2e6 * args.depth:g} um, {session.info['part']}:")
    print(f"  {'case':22s} {'first pass':>11s} {'last pass':>10s} {'mean |error|':>13s}"
          f" {'sheet at end':>13s}")  # fmt: skip
    for name, case in session.cases.items():
        print(f"  {name:22s} {100 * case.error[0]:10.2f}% {100 * case.error[-1]:9.2f}%"
              f" {100 * case.mean_abs_error:12.2f}% {case.efficiency[-1]:13.3f}")  # fmt: skip
    print(f"wrote {plot_wear_session(session, args.out)} "
          f"({time.perf_counter() - start:.1f} s)")  # fmt: skip


if __name__ == "__main__":
    main()
