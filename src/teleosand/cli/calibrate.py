"""``teleosand calibrate``: the Preston coefficient (and pad modulus) fitted to coupons.

The coupons are listed in a coupon file (:func:`teleosand.study.calibrate.load_coupons`);
the work is :func:`teleosand.study.calibrate.calibrate`.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..errors import InvalidParameterError, MissingExtraError
from ._options import command, quantity, write_json

__all__ = ["add_parsers"]


def _cmd_calibrate(args: argparse.Namespace) -> int:
    """Fit the Preston coefficient (and the pad modulus) to measured coupons.

    Read the coupon file COUPONS (TOML: [[coupon]] tables, each a scenario and a centreline
    measurement CSV), simulate each coupon's run and fit k_p by least squares of the readings
    against the simulated centreline, with its profile-likelihood interval; with
    --fit-modulus, the pad modulus too (curved coupons only). --out writes the fitted preset
    (the coupons' tool, modulus replaced if fitted), which --preset options and scenarios'
    preset fields accept. --demo DIR writes synthetic coupon files to try it on.
    """
    from ..study import calibrate as cal

    if args.demo is not None:
        if args.coupons is not None:
            raise InvalidParameterError(
                "COUPONS", args.coupons, "absent with --demo (which writes a coupon file)"
            )
        path = cal.write_demo(args.demo, seed=args.seed)
        print(f"demo coupons written to {path} (k_p = 1.5e-9 m s^2/kg, pad 500 kPa); try")
        print(f"    teleosand calibrate {path} --fit-modulus")
        return 0
    if args.coupons is None:
        raise InvalidParameterError(
            "COUPONS", "missing", "given: a coupon file to fit (or --demo DIR to write one)"
        )
    file = cal.load_coupons(args.coupons)
    position_error = file.position_error if args.position_error is None else args.position_error
    bounds = None
    if args.modulus_min is not None or args.modulus_max is not None:
        if not args.fit_modulus:
            raise InvalidParameterError(
                "--modulus-min/--modulus-max", "given", "given with --fit-modulus only"
            )
        nominal = file.coupons[0].scenario.preset.tool.pad_modulus
        low = nominal / 5.0 if args.modulus_min is None else args.modulus_min
        high = nominal * 5.0 if args.modulus_max is None else args.modulus_max
        bounds = (low, high)
    result = cal.calibrate(
        file.coupons,
        fit_modulus=args.fit_modulus,
        level=args.level,
        modulus_bounds=bounds,
        position_error=position_error,
    )
    print(f"coupons      {file.source}: {len(file.coupons)}, position error "
          f"{position_error * 1e3:g} mm")  # fmt: skip
    print()
    print(result.summary())
    if args.out:
        written = result.write_preset(args.out)
        print(f"\npreset written to {written} (use it as --preset {written})")
    if args.figures:
        folder = Path(args.figures)
        try:
            drawn = [cal.plot_residuals(result, folder / "calibration-residuals.png")]
            if result.fit_modulus:
                drawn.append(cal.plot_modulus_profile(result, folder / "calibration-modulus.png"))
        except MissingExtraError as err:  # the fit is the result; figures are optional
            print(f"\nfigures skipped: {err}")
        else:
            print(f"\n{len(drawn)} figure{'s' if len(drawn) > 1 else ''} in {folder}/")
    if args.json:
        write_json(args.json, result.record())
    return 0


def _level(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number, e.g. 0.95") from None
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"{text} is not > 0 and < 1, e.g. 0.95")
    return value


def add_parsers(sub: Any) -> None:
    """Add ``calibrate`` to the ``teleosand`` sub-command parser."""
    p = command(sub, "calibrate", _cmd_calibrate)
    p.add_argument(
        "coupons", metavar="COUPONS", nargs="?", default=None,
        help="coupon file: [[coupon]] tables with scenario, set and measurement",
    )  # fmt: skip
    p.add_argument(
        "--fit-modulus", action="store_true",
        help="fit the pad modulus too (it sets the contact width on curved parts)",
    )  # fmt: skip
    p.add_argument(
        "--level", type=_level, default=0.95,
        help="confidence level of the intervals (default 0.95)",
    )  # fmt: skip
    quantity(
        p, "--position-error", "m", example_unit="mm", default=None,
        help="standard deviation of the readings' positions about those recorded, e.g. "
        "0.5mm for a ruler (default: the coupon file's position_error, else 0)",
    )  # fmt: skip
    quantity(p, "--modulus-min", "Pa", example_unit="kPa", default=None,
             help="lower bound of the modulus search (default: the tool's / 5)")  # fmt: skip
    quantity(p, "--modulus-max", "Pa", example_unit="kPa", default=None,
             help="upper bound of the modulus search (default: the tool's x 5)")  # fmt: skip
    p.add_argument("--out", metavar="PRESET.toml", help="write the fitted preset to a file")
    p.add_argument("--figures", metavar="DIR", help="write the residual (and profile) figures")
    p.add_argument("--json", metavar="FILE", help="write the fit as JSON to FILE")
    p.add_argument(
        "--demo", metavar="DIR",
        help="write synthetic coupon files (and their coupon file) into DIR, and stop",
    )  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="seed of --demo's errors (default 0)")
