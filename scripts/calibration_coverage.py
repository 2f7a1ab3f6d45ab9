"""Acceptance study of the Preston calibration: coverage of its 95 % interval, and its width.

Synthetic coupons (teleosand.study.calibrate.synthetic_coupons) are sanded by the simulator
with a known k_p = 1.5e-9 m s^2/kg on the flat part of thesis Table 4.1 (88 mm pad, sinusoid
A = 104 mm, 40.85 N) and read like the thesis's drop indicator (App. A.4): ruler marks every
5 mm with a 0.5 mm position error, 1 um of noise, readings rounded to 0.002 mm. Trial ``i``
draws its errors from ``numpy.random.default_rng([SEED, i])``: the seeds are the trials'
numbers, not chosen.

1. Coverage: in how many of 100 trials of 2 coupons (one at constant force, one under depth
   control; trial ``i`` seeded ``[2026, i]``, as tests/study/test_calibrate_coverage.py) the
   95 % interval holds the true k_p, and the standard deviation of the standardised errors
   (1 for a correct interval).
2. Width: the interval's mean width over the trials for 1, 2, 4 and 8 constant-force
   coupons (seeded ``[SEED, coupons, i]``), their coverage pooled with its Clopper-Pearson
   95 % interval; the width should shrink as 1/sqrt(coupons).
3. With ``--modulus``: the same coverage on curved coupons (the three curved parts of Table
   4.1 at constant force, 57 mm pad) with the pad modulus fitted too (true 500 kPa, the tool
   672 kPa): k_p's and the modulus's intervals, 100 trials of 3 coupons.

Run from the repository root (about a minute; three with --modulus)::

    .venv/bin/python scripts/calibration_coverage.py [--trials 100] [--modulus] \
        [--figure docs/img/calibration-width.png]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from scipy import stats

from teleosand.files.scenario import load_builtin
from teleosand.study.calibrate import calibrate, synthetic_coupons

SEED = 20221
TRUE_KP = 1.5e-9
TRUE_MODULUS = 500e3
POSITION_ERROR = 0.5e-3  # the ruler's, as synthetic_coupons draws it (its default)
COUNTS = (1, 2, 4, 8)
CURVED = ("table41-unconstrained-force", "table41-partial-force", "table41-full-force")


Trial = tuple[float, float, float, tuple[float, float] | None]


def trials(
    names: tuple[str, ...],
    count: int,
    runs: int,
    *,
    fit_modulus: bool = False,
    seed: list[int] | None = None,
) -> list[Trial]:
    """``runs`` calibrations of ``count`` coupons cycling through the scenarios ``names``:
    (k_p, low, high, modulus interval or None) each; trial ``i`` seeded ``seed + [i]``
    (``[SEED, count, i]`` by default)."""
    scenarios = [load_builtin(names[i % len(names)]) for i in range(count)]
    base = [SEED, count] if seed is None else seed
    out = []
    for i in range(runs):
        coupons = synthetic_coupons(
            scenarios,
            preston=TRUE_KP,
            modulus=TRUE_MODULUS if fit_modulus else None,
            rng=np.random.default_rng([*base, i]),
        )
        cal = calibrate(coupons, fit_modulus=fit_modulus, position_error=POSITION_ERROR)
        lo, hi = cal.preston_interval
        out.append((cal.preston, lo, hi, cal.modulus_interval))
    return out


def _z_sd(rs: list[Trial]) -> float:
    """Standard deviation of (k - k_true) / (half-width / t), over the trials."""
    t = stats.t.ppf(0.975, 100)  # the trials' degrees of freedom are ~100 or more
    return float(np.std([(k - TRUE_KP) / (0.5 * (hi - lo) / t) for k, lo, hi, _ in rs], ddof=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--modulus", action="store_true", help="also fit the pad modulus")
    parser.add_argument("--figure", default="docs/img/calibration-width.png")
    args = parser.parse_args()

    start = time.perf_counter()
    accept = trials(("table41-flat-force", "table41-flat-depth"), 2, args.trials, seed=[2026])
    covered = sum(lo <= TRUE_KP <= hi for _, lo, hi, _ in accept)
    print(
        f"k_p coverage, 2 flat coupons (constant force, depth control): {covered}/{args.trials}"
        f" trials hold the true k_p; standardised errors: sd {_z_sd(accept):.3f} (1 if correct)"
    )
    print()
    flat = ("table41-flat-force",)
    rows = {n: trials(flat, n, args.trials) for n in COUNTS}
    print(f"{'coupons':>8}{'covered':>9}{'mean k_p':>12}{'sd k_p':>10}"
          f"{'mean width':>12}{'width/k_p':>11}{'x sqrt(n)':>11}")  # fmt: skip
    widths = []
    for n, rs in rows.items():
        kp = np.array([r[0] for r in rs])
        width = np.array([r[2] - r[1] for r in rs])
        hits = sum(lo <= TRUE_KP <= hi for _, lo, hi, _ in rs)
        widths.append(float(width.mean()))
        print(
            f"{n:>8}{hits:>9}{kp.mean():>12.5g}{kp.std(ddof=1):>10.3g}"
            f"{width.mean():>12.4g}{width.mean() / TRUE_KP:>11.4f}"
            f"{width.mean() / TRUE_KP * math.sqrt(n):>11.4f}"
        )
    pooled = sum(lo <= TRUE_KP <= hi for rs in rows.values() for _, lo, hi, _ in rs)
    total = len(COUNTS) * args.trials
    ci = stats.binomtest(pooled, total).proportion_ci(0.95)
    print(
        f"pooled: {pooled}/{total} = {pooled / total:.3f} (95 % interval "
        f"{ci.low:.3f} to {ci.high:.3f})"
    )
    print(f"\n({time.perf_counter() - start:.0f} s)")

    if args.modulus:
        start = time.perf_counter()
        rs = trials(CURVED, 3, args.trials, fit_modulus=True)
        kp_hits = sum(lo <= TRUE_KP <= hi for _, lo, hi, _ in rs)
        e_hits = sum(e is not None and e[0] <= TRUE_MODULUS <= e[1] for *_, e in rs)
        e_width = np.mean([e[1] - e[0] for *_, e in rs if e is not None])
        kp_width = np.mean([hi - lo for _, lo, hi, _ in rs])
        print(
            f"\nfit_modulus, 3 curved coupons: k_p covered {kp_hits}/{args.trials} "
            f"(mean width {kp_width / TRUE_KP:.4f} k_p), modulus covered "
            f"{e_hits}/{args.trials} (mean width {e_width / 1e3:.4g} kPa) "
            f"({time.perf_counter() - start:.0f} s)"
        )

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    fig = Figure(figsize=(6.0, 3.6), layout="constrained")
    ax = fig.subplots()
    n = np.array(COUNTS, dtype=float)
    ax.plot(n, np.array(widths) / TRUE_KP * 100, "o-", label="mean 95 % interval width")
    ax.plot(n, widths[0] / TRUE_KP * 100 / np.sqrt(n), "k:", label="1 / sqrt(coupons)")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xticks(n, [str(c) for c in COUNTS])
    ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 1.5, 2.0, 3.0, 5.0, 7.0)))
    ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("coupons")
    ax.set_ylabel("interval width (% of k_p)")
    ax.set_title(
        f"k_p interval width, {args.trials} trials each (flat coupons, 1 um noise, 2 um steps)",
        fontsize=9,
    )
    ax.legend(fontsize=8)
    Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(args.figure, dpi=120)
    print(f"figure written to {args.figure}")


if __name__ == "__main__":
    main()
