"""Acceptance study of the Preston calibration: coverage of its 95 % interval, and its width.

Synthetic coupons (teleosand.study.calibrate.synthetic_coupons) are sanded by the simulator
with a known k_p = 1.5e-9 m s^2/kg on the flat part of thesis Table 4.1 (88 mm pad, sinusoid
A = 104 mm, 40.85 N) and read like the thesis's drop indicator (App. A.4): ruler marks every
5 mm with a 0.5 mm position error, 1 um of noise, readings rounded to 0.002 mm. Trial ``i``
draws its errors from ``numpy.random.default_rng([SEED, i])``: the seeds are the trials'
numbers, not chosen.

1. Coverage: in how many of 100 trials of 2 coupons (one at constant force, one under depth
   control; trial ``i`` seeded ``[2026, i]``, as tests/study/test_calibrate_coverage.py) the
   95 % interval holds the true k_p, with its Clopper-Pearson 95 % interval, and the mean and
   standard deviation of the standardised errors ``(k - k_true) / (half-width / t)`` (0 and
   1 for a correct interval), each with its 95 % interval.
2. Width: the interval's mean width over the trials for 1, 2, 4 and 8 constant-force
   coupons (seeded ``[20221, coupons, i]``), their coverage pooled with its Clopper-Pearson
   95 % interval; the width should shrink as 1/sqrt(coupons).
3. With ``--modulus``: the same coverage on curved coupons (the three curved parts of Table
   4.1 at constant force, 57 mm pad) with the pad modulus fitted too (true 500 kPa, the tool
   672 kPa): k_p's and the modulus's intervals, 100 trials of 3 coupons (``[20221, 3, i]``).

``--seed S`` replaces the declared seeds by ``[S, i]``, ``[S, coupons, i]`` and
``[S, 3, i]``: other trials, to study the method on without touching the declared ones.

Run from the repository root (about a minute; three with --modulus)::

    .venv/bin/python scripts/calibration_coverage.py [--trials 100] [--modulus] \
        [--seed S] [--figure docs/img/calibration-width.png]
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

SEED = 20221  # the width table's and the modulus study's: [SEED, coupons, i]
ACCEPTANCE = 2026  # the acceptance set's, as the slow test: [ACCEPTANCE, i]
TRUE_KP = 1.5e-9
TRUE_MODULUS = 500e3
POSITION_ERROR = 0.5e-3  # the ruler's, as synthetic_coupons draws it (its default)
COUNTS = (1, 2, 4, 8)
CURVED = ("table41-unconstrained-force", "table41-partial-force", "table41-full-force")


Trial = tuple[float, float, float, int, tuple[float, float] | None]


def trials(
    names: tuple[str, ...],
    count: int,
    runs: int,
    *,
    fit_modulus: bool = False,
    seed: list[int] | None = None,
) -> list[Trial]:
    """``runs`` calibrations of ``count`` coupons cycling through the scenarios ``names``:
    (k_p, low, high, degrees of freedom, modulus interval or None) each; trial ``i`` seeded
    ``seed + [i]`` (``[SEED, count, i]`` by default)."""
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
        out.append((cal.preston, lo, hi, cal.dof, cal.modulus_interval))
    return out


def _hits(rs: list[Trial]) -> int:
    return sum(lo <= TRUE_KP <= hi for _, lo, hi, _, _ in rs)


def _coverage(hits: int, runs: int) -> str:
    ci = stats.binomtest(hits, runs).proportion_ci(0.95)
    return f"{hits}/{runs} = {hits / runs:.3f} (95 % interval {ci.low:.3f} to {ci.high:.3f})"


def _standardised(rs: list[Trial]) -> str:
    """Mean and standard deviation of (k - k_true) / (half-width / t(dof)), with their 95 %
    intervals (t for the mean, chi-squared for the deviation)."""
    z = np.array(
        [(k - TRUE_KP) / (0.5 * (hi - lo)) * stats.t.ppf(0.975, dof) for k, lo, hi, dof, _ in rs]
    )
    m, sd, df = float(z.mean()), float(z.std(ddof=1)), z.size - 1
    dm = stats.t.ppf(0.975, df) * sd / math.sqrt(z.size)
    sd_lo = sd * math.sqrt(df / stats.chi2.ppf(0.975, df))
    sd_hi = sd * math.sqrt(df / stats.chi2.ppf(0.025, df))
    return (
        f"standardised errors: mean {m:+.3f} ({m - dm:+.3f} to {m + dm:+.3f}; 0 if unbiased), "
        f"sd {sd:.3f} ({sd_lo:.3f} to {sd_hi:.3f}; 1 if correct)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--modulus", action="store_true", help="also fit the pad modulus")
    parser.add_argument("--seed", type=int, default=None, help="other trials: [SEED, ...]")
    parser.add_argument("--figure", default="docs/img/calibration-width.png")
    args = parser.parse_args()
    runs = args.trials
    accept_seed = [ACCEPTANCE if args.seed is None else args.seed]

    def seed(count: int) -> list[int] | None:
        return None if args.seed is None else [args.seed, count]

    start = time.perf_counter()
    accept = trials(("table41-flat-force", "table41-flat-depth"), 2, runs, seed=accept_seed)
    print(
        f"k_p coverage, 2 flat coupons (constant force, depth control), seeds "
        f"[{accept_seed[0]}, i]: {_coverage(_hits(accept), runs)}"
    )
    print(f"  {_standardised(accept)}")
    print()
    flat = ("table41-flat-force",)
    rows = {n: trials(flat, n, runs, seed=seed(n)) for n in COUNTS}
    print(f"{'coupons':>8}{'covered':>9}{'mean k_p':>12}{'sd k_p':>10}"
          f"{'mean width':>12}{'width/k_p':>11}{'x sqrt(n)':>11}")  # fmt: skip
    widths = []
    for n, rs in rows.items():
        kp = np.array([r[0] for r in rs])
        width = np.array([r[2] - r[1] for r in rs])
        widths.append(float(width.mean()))
        print(
            f"{n:>8}{_hits(rs):>9}{kp.mean():>12.5g}{kp.std(ddof=1):>10.3g}"
            f"{width.mean():>12.4g}{width.mean() / TRUE_KP:>11.4f}"
            f"{width.mean() / TRUE_KP * math.sqrt(n):>11.4f}"
        )
    pooled = [r for rs in rows.values() for r in rs]
    print(f"pooled: {_coverage(_hits(pooled), len(pooled))}")
    print(f"  {_standardised(pooled)}")
    print(f"\n({time.perf_counter() - start:.0f} s)")

    if args.modulus:
        start = time.perf_counter()
        rs = trials(CURVED, 3, runs, fit_modulus=True, seed=seed(3))
        e_hits = sum(e is not None and e[0] <= TRUE_MODULUS <= e[1] for *_, e in rs)
        e_width = np.mean([e[1] - e[0] for *_, e in rs if e is not None])
        kp_width = np.mean([hi - lo for _, lo, hi, _, _ in rs])
        print(
            f"\nfit_modulus, 3 curved coupons: k_p covered {_coverage(_hits(rs), runs)}, "
            f"mean width {kp_width / TRUE_KP:.4f} k_p\n  {_standardised(rs)}\n"
            f"  modulus covered {_coverage(e_hits, runs)}, mean width {e_width / 1e3:.4g} kPa"
            f" ({time.perf_counter() - start:.0f} s)"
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
        f"k_p interval width, {runs} trials each (flat coupons, 1 um noise, 2 um steps)",
        fontsize=9,
    )
    ax.legend(fontsize=8)
    Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(args.figure, dpi=120)
    print(f"figure written to {args.figure}")


if __name__ == "__main__":
    main()
