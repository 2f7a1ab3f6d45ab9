"""The thesis's results from an experiment database (ch. 5-7).

Per trial, from its final depth map along the centreline (thesis Table 7.1):

- **RMS variation in the centre section** - the RMS of ``h - mean(h)`` over the centre
  section, :func:`centre_section`: "the center section of the part that the sander
  completely passes over (ignoring one diameter of the sanding pad from each end)" (Table
  7.1; Figs 5.3, 6.4, 7.3) - the visible window, the part less a pad diameter at each end,
  and never beyond the travel less a pad radius (the inner edge of the pad parked at an end
  of its travel) - *without* its ends. Where the two coincide (a part without overhang, as
  ch. 7's 250 mm part was) the end is where the parked pad dwells: that column is reached,
  not passed over. It is taken about the *mean* depth, not the goal, "as this eliminates
  any potential errors from misjudging the goal depth color" (sec. 5.3), and in metres,
  as Table 7.1 gives it in mm.
- **RMS variation over the whole part** - the same over the part's whole length (Fig. 5.4).
- **Min-max variation** - ``max(h) - min(h)`` in the centre section (Fig. 7.4).

Means are integrals over x (the trapezoidal rule), so the numbers do not depend on the grid;
the numbers are :func:`teleosand.sim.metrics.spread`'s, which the scripted participants judge
their own work by too.
On a part with filler (sanding to the surface, :mod:`teleosand.sim.residual`), per trial:

- **Time to finish** - the trial's duration, s: when the participant finished, or the time
  limit if they did not.
- **Residual excess RMS** - the RMS of ``max(excess - removal, 0)`` over the cells of the
  band the pad swept (within a pad radius of its travel) where there was filler.
- **Over-sanded area** - the area where the removal went deeper than the excess plus the
  part's tolerance, m^2 (and as a share of the swept band).

The excess is rebuilt from the filler the trial's settings record, on the depth map's grid;
:func:`surface_summaries` gives each condition's mean and spread of the three.

Per comparison (a part, and whether over-sanding was shown), the two methods are compared
within participants with the Wilcoxon signed-rank test (``scipy.stats.wilcoxon``) on the
paired values. Likert answers, stored about the participant's own test A, are normalised so
that test A is depth control (``points + 1 - value`` when A was constant force), as the
thesis normalises its figures; each statement is tested against the neutral answer with the
one-sample signed-rank test.
"""

from __future__ import annotations

import math
import warnings
from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from ..errors import FieldError
from ..files.filler import patch_from_table
from ..parts import ExcessMap
from ..parts.filler import filled_excess
from ..sim.metrics import columns_within, spread, trapezoid_weights
from ..sim.residual import ResidualMetrics, residual_metrics, swept_band
from .protocol import METHOD_LABELS
from .storage import DepthMap, Storage

__all__ = [
    "METRICS",
    "MIN_TEST_N",
    "SURFACE_METRICS",
    "LikertSummary",
    "PairedTest",
    "SurfaceSummary",
    "SurfaceTrialMetrics",
    "TrialMetrics",
    "centre_section",
    "depth_metrics",
    "likert_summaries",
    "paired_tests",
    "surface_metrics",
    "surface_summaries",
    "surface_trial_metrics",
    "trial_excess",
    "trial_metrics",
]

#: Fewest values a signed-rank test is taken of (with one, it cannot say anything).
MIN_TEST_N = 2

#: The per-trial metrics: attribute, title, thesis figures.
METRICS: dict[str, tuple[str, str]] = {
    "rms_centre": ("RMS variation from the mean depth, centre section", "Figs 5.3, 6.4, 7.3"),
    "rms_whole": ("RMS variation from the mean depth, whole part", "Fig. 5.4"),
    "minmax_centre": ("Min-max variation, centre section", "Fig. 7.4"),
}


@dataclass(frozen=True, slots=True)
class TrialMetrics:
    """The metrics of one stored trial; depths in m."""

    trial_id: int
    participant: int
    simulated: bool
    position: int
    part: str
    method: str
    comparison: str
    duration: float
    mean_centre: float
    rms_centre: float
    rms_whole: float
    minmax_centre: float

    @property
    def condition(self) -> str:
        """``comparison / method``, the label of the condition."""
        return f"{self.comparison} / {METHOD_LABELS[self.method]}"


def centre_section(
    window: tuple[float, float], travel: tuple[float, float], pad_radius: float
) -> tuple[float, float]:
    """The ends of the centre section, m: the visible ``window`` (m), and no wider than the
    ``travel`` of the pad's centre (m) less ``pad_radius`` (m) at each end.

    The section is the open interval between them (:func:`depth_metrics` leaves the grid
    points on the ends out).

    Examples
    --------
    >>> window = (-0.068, 0.068)  # a 250 mm part less a 57 mm pad at each end
    >>> [round(v, 4) for v in centre_section(window, (-0.0965, 0.0965), 0.0285)]
    [-0.068, 0.068]
    """
    return max(window[0], travel[0] + pad_radius), min(window[1], travel[1] - pad_radius)


def depth_metrics(depth: DepthMap, x_min: float, x_max: float) -> dict[str, float]:
    """Centre-section and whole-part metrics of a depth map's centreline, m.

    Parameters
    ----------
    depth : DepthMap
    x_min, x_max : float
        The ends of the centre section (:func:`centre_section`), m; the grid points on
        them are left out.

    Examples
    --------
    >>> x0, h = -0.1, 1e-3
    >>> line = np.where(np.abs(x0 + h * np.arange(201)) < 0.0505, 2e-6, 1e-6)
    >>> m = depth_metrics(DepthMap(line[None, :], x0, 0.0, h), -0.051, 0.051)  # 50.5 mm out
    >>> [round(m[k] * 1e6, 3) for k in ("rms_centre", "rms_whole", "minmax_centre")]  # um
    [0.0, 0.5, 0.0]
    """
    line = depth.centreline
    x = depth.x
    centre = columns_within(x, x_min, x_max, depth.spacing, ends=False)
    c = spread(line[centre], trapezoid_weights(x[centre]))
    return {
        "mean_centre": c.mean,
        "rms_centre": c.rms,
        "rms_whole": spread(line, trapezoid_weights(x)).rms,
        "minmax_centre": c.minmax,
    }


def trial_metrics(storage: Storage, *, include_simulated: bool = True) -> list[TrialMetrics]:
    """The metrics of every stored trial (practice excluded), by participant and position."""
    people = {p.id: p for p in storage.participants()}
    out = []
    for t in storage.trials():
        p = people[t.participant_id]
        if t.kind != "trial" or (p.simulated and not include_simulated):
            continue
        w, travel = t.settings["window"], t.settings["travel"]
        x_min, x_max = centre_section(
            (float(w["x_min"]), float(w["x_max"])),
            (float(travel[0]), float(travel[1])),
            float(t.settings["sander"]["pad_radius"]),
        )
        m = depth_metrics(storage.depth_map(t.id), x_min, x_max)
        out.append(
            TrialMetrics(
                t.id,
                p.number,
                p.simulated,
                t.position,
                t.part,
                t.method,
                t.comparison,
                t.duration,
                m["mean_centre"],
                m["rms_centre"],
                m["rms_whole"],
                m["minmax_centre"],
            )
        )
    return out


@dataclass(frozen=True, slots=True)
class PairedTest:
    """Depth control against constant force within participants, for one metric.

    Attributes
    ----------
    comparison, metric : str
    n : int
        Participants with both trials.
    mean_force, mean_depth : float
        Means over those participants, m.
    change_percent : float
        ``100 (mean_depth / mean_force - 1)``: negative is an improvement (Table 7.1).
    statistic, p_value : float
        Wilcoxon signed-rank (two-sided) on the paired values; NaN if it cannot be taken.
    note : str
        Why not, or what scipy warned about.
    """

    comparison: str
    metric: str
    n: int
    mean_force: float
    mean_depth: float
    change_percent: float
    statistic: float
    p_value: float
    note: str = ""


def _wilcoxon(d: NDArray[np.float64]) -> tuple[float, float, str]:
    if d.size == 0:
        return math.nan, math.nan, "no pairs"
    if d.size < MIN_TEST_N:  # scipy answers p = 1 for one value: no test at all
        return math.nan, math.nan, f"n = {d.size}: no test is possible"
    if not np.any(d != 0.0):
        return math.nan, math.nan, "every difference is zero"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = stats.wilcoxon(d, alternative="two-sided")
    note = "; ".join(sorted({str(w.message).split("\n")[0] for w in caught}))
    return float(r.statistic), float(r.pvalue), note


def paired_tests(metrics: list[TrialMetrics]) -> list[PairedTest]:
    """One :class:`PairedTest` per comparison and metric of :data:`METRICS`."""
    by: dict[str, dict[int, dict[str, TrialMetrics]]] = defaultdict(lambda: defaultdict(dict))
    for m in metrics:
        by[m.comparison][m.participant][m.method] = m
    out = []
    for comp in sorted(by):
        pairs = [v for v in by[comp].values() if "force" in v and "depth" in v]
        for metric in METRICS:
            f = np.array([float(getattr(v["force"], metric)) for v in pairs])
            d = np.array([float(getattr(v["depth"], metric)) for v in pairs])
            stat, p, note = _wilcoxon(d - f)
            mf = float(f.mean()) if f.size else math.nan
            md = float(d.mean()) if d.size else math.nan
            change = 100.0 * (md / mf - 1.0) if f.size and mf > 0.0 else math.nan
            out.append(PairedTest(comp, metric, len(pairs), mf, md, change, stat, p, note))
    return out


@dataclass(frozen=True, slots=True)
class LikertSummary:
    """Answers to one statement within one comparison, normalised so that A = depth control.

    Attributes
    ----------
    counts : tuple of int
        How many answered 1, 2, ..., ``points`` (disagree .. agree that the depth-control
        test was better, more precise, ...).
    median : float
        Median normalised answer.
    statistic, p_value : float
        One-sample Wilcoxon signed-rank of the answers against the neutral one.
    """

    statement_id: str
    statement: str
    comparison: str
    points: int
    counts: tuple[int, ...]
    median: float
    statistic: float
    p_value: float
    note: str = ""
    values: tuple[int, ...] = field(default=(), repr=False)

    @property
    def n(self) -> int:
        """Number of answers."""
        return sum(self.counts)


def likert_summaries(storage: Storage, *, include_simulated: bool = True) -> list[LikertSummary]:
    """Normalised Likert answers per statement and comparison."""
    simulated = {p.id: p.simulated for p in storage.participants()}
    groups: dict[tuple[str, str], list[int]] = defaultdict(list)
    meta: dict[tuple[str, str], tuple[str, int]] = {}
    for pid, r in storage.responses():
        if simulated[pid] and not include_simulated:
            continue
        value = r.value if r.test_a_method == "depth" else r.scale_points + 1 - r.value
        key = (r.statement_id, r.comparison)
        groups[key].append(value)
        meta[key] = (r.statement, r.scale_points)
    out = []
    for key in sorted(groups):
        values = np.array(groups[key])
        statement, points = meta[key]
        counts = tuple(int(np.sum(values == v)) for v in range(1, points + 1))
        stat, p, note = _wilcoxon(values - 0.5 * (points + 1))
        out.append(
            LikertSummary(
                key[0],
                statement,
                key[1],
                points,
                counts,
                float(np.median(values)),
                stat,
                p,
                note,
                tuple(int(v) for v in values),
            )
        )
    return out


#: The per-trial metrics of sanding to the surface: attribute, title, unit as reported.
SURFACE_METRICS: dict[str, tuple[str, str]] = {
    "duration": ("Time to finish", "s"),
    "residual_rms": ("Residual excess RMS over the filler", "um"),
    "over_sanded_area": ("Area sanded below the surface beyond the tolerance", "mm^2"),
}
# The factor from SI to the unit each is reported in.
_SURFACE_SCALE = {"duration": 1.0, "residual_rms": 1e6, "over_sanded_area": 1e6}


@dataclass(frozen=True, slots=True)
class SurfaceTrialMetrics:
    """The to-surface metrics of one stored trial of a part with filler; SI units.

    Attributes
    ----------
    duration : float
        Time to finish, s: the trial's duration (the time limit if not ``finished``).
    finished : bool
        Whether the participant ended the trial (rather than its time running out).
    residual_rms, over_sanded_area, over_sanded_share, max_over_sanding : float
        As :class:`~teleosand.sim.residual.ResidualMetrics`: m, m^2, 0 to 1, m.
    """

    trial_id: int
    participant: int
    simulated: bool
    position: int
    part: str
    method: str
    duration: float
    finished: bool
    residual_rms: float
    over_sanded_area: float
    over_sanded_share: float
    max_over_sanding: float

    @property
    def condition(self) -> str:
        """``part / method``."""
        return f"{self.part} / {METHOD_LABELS[self.method]}"


def trial_excess(settings: Mapping[str, Any], depth: DepthMap) -> tuple[ExcessMap, float] | None:
    """The excess map of a trial's part on its depth map's grid, and its tolerance (m); None
    if the part had no filler.

    Parameters
    ----------
    settings : mapping
        The trial's stored settings (its ``part`` record holds ``filler`` and ``tolerance``).
    depth : DepthMap
        The trial's depth map, whose grid the excess is rebuilt on.

    Raises
    ------
    FieldError
        If the rebuilt grid is not the depth map's.
    """
    part = settings["part"]
    if not part.get("filler"):
        return None
    patches = [patch_from_table(p) for p in part["filler"]]
    excess = filled_excess(float(part["length"]), float(part["width"]), patches, depth.spacing)
    if excess.shape != depth.depth.shape or not (
        np.allclose(excess.x, depth.x, atol=1e-9) and np.allclose(excess.y, depth.y, atol=1e-9)
    ):
        raise FieldError(
            "settings.part", f"a grid of {excess.shape}", f"the depth map's {depth.depth.shape}"
        )
    return excess, float(part["tolerance"])


def surface_metrics(
    depth: DepthMap,
    excess: ExcessMap,
    tolerance: float,
    travel: tuple[float, float],
    pad_radius: float,
) -> ResidualMetrics:
    """The residual excess and the over-sanding of a depth map against the excess (SI).

    Parameters
    ----------
    depth : DepthMap
        The removal, on the excess map's grid.
    excess : ExcessMap
    tolerance : float
        Removal allowed below the nominal surface, m.
    travel : (float, float)
        The ends of the pad centre's travel along x (at y = 0), m: the band within
        ``pad_radius`` (m) of it is the swept band (:func:`teleosand.sim.residual.swept_band`).
    pad_radius : float

    Examples
    --------
    >>> from teleosand.parts import ExcessMap
    >>> x0, h = -0.01, 1e-3
    >>> e = ExcessMap(x0 + h * np.arange(21), x0 + h * np.arange(21), np.full((21, 21), 5e-6))
    >>> m = surface_metrics(DepthMap(np.full((21, 21), 4e-6), x0, x0, h), e, 1e-6,
    ...                     (-0.002, 0.002), 0.005)
    >>> round(m.residual_rms * 1e6, 6), m.over_sanded_area  # 1 um left everywhere
    (1.0, 0.0)
    """
    band = swept_band(depth.x, depth.y, travel, pad_radius)
    return residual_metrics(excess, depth.depth, tolerance=tolerance, band=band)


def surface_trial_metrics(
    storage: Storage, *, include_simulated: bool = True
) -> list[SurfaceTrialMetrics]:
    """The to-surface metrics of every stored trial of a part with filler (practice
    excluded), by participant and position."""
    people = {p.id: p for p in storage.participants()}
    out = []
    for t in storage.trials():
        p = people[t.participant_id]
        if t.kind != "trial" or (p.simulated and not include_simulated):
            continue
        depth = storage.depth_map(t.id)
        found = trial_excess(t.settings, depth)
        if found is None:
            continue
        excess, tolerance = found
        travel = t.settings["travel"]
        m = surface_metrics(
            depth,
            excess,
            tolerance,
            (float(travel[0]), float(travel[1])),
            float(t.settings["sander"]["pad_radius"]),
        )
        out.append(
            SurfaceTrialMetrics(
                t.id,
                p.number,
                p.simulated,
                t.position,
                t.part,
                t.method,
                t.duration,
                t.end_reason == "finished",
                m.residual_rms,
                m.over_sanded_area,
                m.over_sanded_share,
                m.max_over_sanding,
            )
        )
    return out


@dataclass(frozen=True, slots=True)
class SurfaceSummary:
    """One condition's to-surface metrics over its trials, in the units of
    :data:`SURFACE_METRICS` (s, um, mm^2).

    Attributes
    ----------
    part, method : str
    n : int
        Trials.
    finished : int
        Trials the participant finished before the time limit.
    mean, sd : dict of str to float
        Per metric of :data:`SURFACE_METRICS`, the mean and the sample standard deviation
        (NaN for a single trial).
    """

    part: str
    method: str
    n: int
    finished: int
    mean: dict[str, float]
    sd: dict[str, float]

    @property
    def condition(self) -> str:
        """``part / method``."""
        return f"{self.part} / {METHOD_LABELS.get(self.method, self.method)}"


def surface_summaries(metrics: list[SurfaceTrialMetrics]) -> list[SurfaceSummary]:
    """Each condition's (part, method) mean and spread of :data:`SURFACE_METRICS`.

    Conditions are sorted by part, then force, depth, surface.
    """
    order = {m: k for k, m in enumerate(METHOD_LABELS)}
    groups: dict[tuple[str, str], list[SurfaceTrialMetrics]] = defaultdict(list)
    for m in metrics:
        groups[(m.part, m.method)].append(m)
    out = []
    for part, method in sorted(groups, key=lambda k: (k[0], order[k[1]])):
        rows = groups[(part, method)]
        mean, sd = {}, {}
        for key, scale in _SURFACE_SCALE.items():
            v = np.array([getattr(r, key) for r in rows], dtype=np.float64) * scale
            mean[key] = float(v.mean())
            sd[key] = float(v.std(ddof=1)) if v.size > 1 else math.nan
        finished = sum(r.finished for r in rows)
        out.append(SurfaceSummary(part, method, len(rows), finished, mean, sd))
    return out
