"""A measured coupon beside the simulation of the same run (thesis Figs 4.8, 4.14, 4.21).

The thesis sanded each Table 4.1 case on the robot, measured the removal along the coupon's
centreline with a drop indicator (sec. 4.1.2) and compared the RMS variation of the
measurement with the simulation's. :func:`compare` does that for any scenario: it simulates the
centreline, samples it at the measured positions, and takes the same metrics of both over the
scenario's region (:func:`teleosand.sim.metrics.region`), with trapezoidal weights on the
measured positions:

- ``rms``: the RMS about the maximum of the profile normalised to its maximum, the number of
  Table 4.1 (:class:`~teleosand.sim.metrics.Variation`);
- ``rms_eq41``: eq. 4.1 as printed, the RMS about the mean of the normalised profile;
- ``minmax``: the normalised min-max spread;
- the mean depth, its RMS about the mean and its min-max spread in m
  (:class:`~teleosand.sim.metrics.Spread`).

Their difference says how far the simulation is off: the RMS of measured minus simulated
(m), and the ratio of the mean depths, which is the factor the Preston coefficient is off by
if the pad model is right (the removal is proportional to it, eq. 3.1).

**The thesis's FFT filter.** Before the RMS the thesis filtered the raw measurement "using a
FFT based filter where all spectral components above 0.05 m^-1 were removed" (sec. 4.1.2).
As printed that keeps only the mean on any coupon shorter than 20 m (the lowest non-zero
spatial frequency of a 0.3 m profile is 3.3 m^-1), so the RMS would be zero; the unit is
likely per millimetre (a 20 mm wavelength, several ball tips of the indicator). The filter is
here as an option, off by default, with the cutoff given by the caller (``cutoff = 50.0``
1/m is 0.05 per mm); it is applied to the measured and the simulated profiles alike, so that
their difference is not the filter's (:func:`lowpass`).

Examples
--------
>>> from teleosand.files.scenario import load_builtin
>>> from teleosand.sim.measured import MeasuredProfile
>>> scenario = load_builtin("table41-flat-force")
>>> result = scenario.run(centreline_only=True)
>>> x = np.linspace(-0.14, 0.14, 57)
>>> truth = simulated_at(result, x)
>>> c = compare(scenario, MeasuredProfile(x, 1.1 * truth), result=result)
>>> round(c.mean_ratio, 6), round(c.measured.variation.rms - c.simulated.variation.rms, 12)
(1.1, 0.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import FieldError, InvalidParameterError
from ..files.scenario import Scenario
from ..sim.engine import Engine, SimulationResult
from ..sim.measured import MeasuredProfile
from ..sim.metrics import (
    Region,
    Spread,
    Variation,
    centreline_variation,
    columns_within,
    region,
    spread,
    trapezoid_weights,
    variation,
)

__all__ = [
    "Comparison",
    "ProfileMetrics",
    "compare",
    "lowpass",
    "plot_comparison",
    "simulated_at",
]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ProfileMetrics:
    """The thesis's metrics of one centreline profile over a region.

    Attributes
    ----------
    variation : Variation
        Of the profile normalised to its maximum in the region: ``rms`` (Table 4.1's),
        ``rms_eq41`` (eq. 4.1 as printed) and ``minmax``, no units.
    spread : Spread
        Mean depth, RMS about the mean and min-max spread, m.
    """

    variation: Variation
    spread: Spread

    def as_dict(self) -> dict[str, float | None]:
        """JSON-ready: normalised metrics without units, depths in m (None for NaN)."""
        values = {
            "rms": self.variation.rms,
            "rms_eq41": self.variation.rms_eq41,
            "minmax": self.variation.minmax,
            "mean_m": self.spread.mean,
            "rms_m": self.spread.rms,
            "minmax_m": self.spread.minmax,
        }
        return {k: (v if math.isfinite(v) else None) for k, v in values.items()}


def _metrics(values: Array, weights: Array) -> ProfileMetrics:
    return ProfileMetrics(variation(values, weights), spread(values, weights))


@dataclass(frozen=True, slots=True)
class Comparison:
    """A measured coupon beside the simulation of its run, over the scenario's region.

    Attributes
    ----------
    scenario : str
        The scenario's name.
    profile : MeasuredProfile
        The measurement as given (unfiltered).
    result : SimulationResult
        The simulation.
    region : Region
        Where the metrics are taken (the scenario's ``[metrics]`` region).
    inside : ndarray of bool
        Which measured positions lie in the region.
    measured_depth, simulated_depth : ndarray
        At every measured position, m: the measurement and the simulated centreline sampled
        there, both low-passed if ``cutoff`` is set.
    measured, simulated : ProfileMetrics
        The metrics of both over the region, with the same trapezoidal weights on the
        measured positions.
    simulated_grid : Variation
        The simulation's own centreline variation on its grid over the region (the number
        ``teleosand simulate`` prints): how much sampling at the measured positions changes it.
    rms_difference : float
        RMS over the region of measured minus simulated depth, m.
    mean_ratio : float
        Mean measured depth over mean simulated depth in the region: the factor the Preston
        coefficient is off by, if the pad model is right.
    cutoff : float or None
        The low-pass cutoff applied, 1/m (spatial frequency), or None.
    """

    scenario: str
    profile: MeasuredProfile
    result: SimulationResult
    region: Region
    inside: NDArray[np.bool_]
    measured_depth: Array
    simulated_depth: Array
    measured: ProfileMetrics
    simulated: ProfileMetrics
    simulated_grid: Variation
    rms_difference: float
    mean_ratio: float
    cutoff: float | None

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready summary: metrics side by side, the difference, where and how."""
        grid = self.simulated_grid
        return {
            "scenario": self.scenario,
            "measurement": self.profile.source,
            "readings": self.profile.size,
            "readings_in_region": int(self.inside.sum()),
            "resolution_m": self.profile.resolution,
            "region": self.region.name,
            "x_min_m": self.region.x_min,
            "x_max_m": self.region.x_max,
            "filter_cutoff_per_m": self.cutoff,
            "measured": self.measured.as_dict(),
            "simulated": self.simulated.as_dict(),
            "simulated_grid": {
                k: (v if math.isfinite(v) else None)
                for k, v in (
                    ("rms", grid.rms),
                    ("rms_eq41", grid.rms_eq41),
                    ("minmax", grid.minmax),
                )
            },
            "difference": {
                "rms_m": self.rms_difference,
                "mean_ratio": self.mean_ratio if math.isfinite(self.mean_ratio) else None,
            },
        }


def simulated_at(result: SimulationResult, x: ArrayLike) -> Array:
    """The simulated centreline depth (m) at the positions ``x`` (m), linearly interpolated.

    Raises
    ------
    InvalidParameterError
        A position lies outside the simulated part's grid.

    Examples
    --------
    >>> from teleosand.files.scenario import load_builtin
    >>> r = load_builtin("table41-flat-force").run(centreline_only=True)
    >>> bool(simulated_at(r, [r.x[10]])[0] == r.centreline[10])
    True
    """
    xs = np.asarray(x, dtype=np.float64).ravel()
    tol = 1e-9 + 1e-6 * result.spacing
    outside = (xs < result.x[0] - tol) | (xs > result.x[-1] + tol)
    if outside.any():
        raise InvalidParameterError(
            "x",
            f"{float(xs[np.argmax(outside)]) * 1e3:.6g} mm",
            f"a position on the simulated part, {result.x[0] * 1e3:.6g} to "
            f"{result.x[-1] * 1e3:.6g} mm along x (the part frame is centred on the part: "
            "from positions read off a ruler from one end, subtract the reading at the part's "
            "centre)",
        )
    return np.asarray(np.interp(xs, result.x, result.centreline), dtype=np.float64)


def lowpass(x: ArrayLike, values: ArrayLike, cutoff: float) -> Array:
    """``values`` at the positions ``x`` (m) with spatial frequencies above ``cutoff`` removed.

    The profile is interpolated onto a uniform grid of its median spacing; the straight line
    through its first and last readings is taken out, and the rest (zero at both ends)
    continued as an odd function over twice the span, so that the FFT's periodic continuation
    has neither a jump nor a kink (a sine series); the components above ``cutoff`` (cycles
    per metre) of its real FFT are set to zero, and the result, line added back, is
    interpolated at ``x``. A smooth shape well below the cutoff is kept, ends included (to
    rounding if it does not bend at the ends, else to a fraction of a percent at a quarter
    of the cutoff); the first and last readings are kept as they are, noise included, and
    the noise of each fades from the filtered profile over about a cutoff wavelength from
    its end (the thesis's regions leave a pad radius or more of the coupon's ends out).

    Parameters
    ----------
    x : array_like
        Positions, m, increasing.
    values : array_like
        The profile, any unit.
    cutoff : float
        Highest spatial frequency kept, 1/m (cycles per metre); at least ``1 / span`` (one
        wave over the profile), else hardly more than the line through the ends is left.

    Examples
    --------
    >>> x = np.linspace(0.0, 0.2, 201)
    >>> slow, fast = np.sin(2 * np.pi * 10 * x), 0.1 * np.sin(2 * np.pi * 200 * x)
    >>> bool(np.abs(lowpass(x, slow + fast, 50.0) - slow).max() < 1e-3)
    True
    """
    xs = np.asarray(x, dtype=np.float64).ravel()
    vs = np.asarray(values, dtype=np.float64).ravel()
    span = float(xs[-1] - xs[0])
    if not (math.isfinite(cutoff) and span > 0.0 and cutoff >= 1.0 / span):
        lowest = f"{1.0 / span:.4g}" if span > 0.0 else "1/span"
        raise InvalidParameterError(
            "cutoff",
            cutoff,
            f"a spatial frequency >= {lowest} 1/m (one wave over the {span * 1e3:.4g} mm "
            "profile): below it only the mean is left (the thesis's 0.05 m^-1 as printed is "
            "one such; 0.05 per mm is 50 1/m)",
        )
    step = float(np.median(np.diff(xs)))
    n = max(round(span / step) + 1, 3)
    u = np.linspace(xs[0], xs[-1], n)
    resampled = np.interp(u, xs, vs)
    line = vs[0] + (vs[-1] - vs[0]) * (u - u[0]) / span
    rest = resampled - line
    odd = np.concatenate([rest, -rest[-2:0:-1]])  # period 2 * span: a sine series
    spectrum = np.fft.rfft(odd)
    spectrum[np.fft.rfftfreq(odd.size, d=span / (n - 1)) > cutoff] = 0.0
    smooth = np.fft.irfft(spectrum, odd.size)[:n] + line
    return np.asarray(np.interp(xs, u, smooth), dtype=np.float64)


def compare(
    scenario: Scenario,
    profile: MeasuredProfile,
    *,
    cutoff: float | None = None,
    result: SimulationResult | None = None,
    engine: Engine = "fast",
) -> Comparison:
    """The measured coupon ``profile`` beside the simulation of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        The run the coupon was sanded with.
    profile : MeasuredProfile
        The removal measured along the centreline, part frame, m.
    cutoff : float, optional
        Low-pass both profiles before the metrics (:func:`lowpass`), 1/m; off by default.
    result : SimulationResult, optional
        The scenario's simulation, if already run (its centreline is all that is used);
        otherwise the centreline is simulated here.
    engine : {"fast", "window", "reference"}
        The simulator's engine, when it runs here.

    Returns
    -------
    Comparison

    Raises
    ------
    InvalidParameterError
        A measured position off the simulated part (a FieldError naming the measurement's
        source), fewer than two in the region, or a bad cutoff.
    """
    r = scenario.run(engine=engine, centreline_only=True) if result is None else result
    where = region(r, scenario.region, band=scenario.band)
    try:
        simulated = simulated_at(r, profile.x)
    except InvalidParameterError as err:  # name the file the position came from
        raise FieldError(err.name, err.value, err.allowed, source=profile.source or None) from None
    measured = np.asarray(profile.depth, dtype=np.float64)
    if cutoff is not None:
        measured = lowpass(profile.x, measured, cutoff)
        simulated = lowpass(profile.x, simulated, cutoff)
    inside = columns_within(profile.x, where.x_min, where.x_max, r.spacing)
    if int(inside.sum()) < 2:
        raise InvalidParameterError(
            "x",
            f"{int(inside.sum())} measured position(s) in the region",
            f"at least 2 positions in the region {where.name}, {where.x_min * 1e3:.4g} to "
            f"{where.x_max * 1e3:.4g} mm along x",
        )
    w = trapezoid_weights(profile.x[inside])
    m, s = measured[inside], simulated[inside]
    mean_s = float(np.dot(w, s))
    return Comparison(
        scenario=scenario.name,
        profile=profile,
        result=r,
        region=where,
        inside=np.asarray(inside),
        measured_depth=measured,
        simulated_depth=simulated,
        measured=_metrics(m, w),
        simulated=_metrics(s, w),
        simulated_grid=centreline_variation(r, where),
        rms_difference=math.sqrt(float(np.dot(w, (m - s) ** 2)) / float(w.sum())),
        mean_ratio=float(np.dot(w, m)) / mean_s if mean_s > 0.0 else math.nan,
        cutoff=cutoff,
    )


def plot_comparison(comparison: Comparison, path: str | Path, title: str = "") -> Path:
    """The measured points and the simulated centreline against x, the region shaded: each
    normalised to its maximum in the region (above, as Table 4.1 judges them) and in um
    (below). Needs the ``plots`` extra."""
    from ..extras import optional_imports

    with optional_imports("plots"):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

    c = comparison
    r = c.result
    fig = Figure(figsize=(7.0, 5.6), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    raw = np.asarray(c.profile.depth)
    grid_in = columns_within(r.x, c.region.x_min, c.region.x_max, r.spacing)
    peak_sim = float(r.centreline[grid_in].max()) or 1.0
    peak_meas = float(c.measured_depth[c.inside].max()) or 1.0
    filtered = c.cutoff is not None
    for ax, scale_sim, scale_meas in (
        (top, 1.0 / peak_sim, 1.0 / peak_meas),
        (bottom, 1e6, 1e6),
    ):
        ax.axvspan(c.region.x_min * 1e3, c.region.x_max * 1e3, color="0.92",
                   label=f"region: {c.region.name}")  # fmt: skip
        ax.plot(r.x * 1e3, r.centreline * scale_sim, color="tab:blue", label="simulated")
        ax.plot(c.profile.x * 1e3, raw * scale_meas, "o", color="tab:orange", markersize=3.5,
                label="measured" + (" (raw)" if filtered else ""))  # fmt: skip
        if filtered:
            ax.plot(c.profile.x * 1e3, c.measured_depth * scale_meas, "-", color="tab:red",
                    linewidth=1.0, label=f"measured, low-passed at {c.cutoff:.4g} 1/m")  # fmt: skip
        ax.set_ylim(bottom=0.0)
    top.set_ylabel("depth / max in region")
    bottom.set_ylabel("depth (um)")
    bottom.set_xlabel("x (mm)")
    text = (
        f"RMS about max: measured {c.measured.variation.rms:.3f}, "
        f"simulated {c.simulated.variation.rms:.3f}\n"
        f"mean depth: measured {c.measured.spread.mean * 1e6:.3g} um, simulated "
        f"{c.simulated.spread.mean * 1e6:.3g} um (ratio {c.mean_ratio:.3f})"
    )
    top.legend(fontsize=8, loc="lower center")
    bottom.text(0.5, 0.04, text, transform=bottom.transAxes, ha="center", va="bottom",
                fontsize=8, bbox={"facecolor": "white", "edgecolor": "0.8"})  # fmt: skip
    fig.suptitle(title or c.scenario, fontsize=10)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(p, dpi=120)
    return p
