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
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from ..sim.metrics import columns_within, spread, trapezoid_weights
from .protocol import METHOD_LABELS
from .storage import DepthMap, Storage

__all__ = [
    "METRICS",
    "MIN_TEST_N",
    "LikertSummary",
    "PairedTest",
    "TrialMetrics",
    "centre_section",
    "depth_metrics",
    "likert_summaries",
    "paired_tests",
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
