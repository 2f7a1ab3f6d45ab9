"""Figures and the HTML report of an experiment (thesis Figs 5.3-5.5, 6.4-6.7, 7.3-7.7).

:func:`write_report` draws, into one folder:

- ``rms-centre.png``, ``rms-whole.png``, ``minmax-centre.png``: the per-condition metrics
  (Figs 5.3/6.4/7.3, 5.4, 7.4), the mean of each condition with its standard deviation, every
  participant's value, and lines pairing a participant's two tests;
- ``likert-<statement>.png``: a diverging stacked bar chart per statement, one bar per
  comparison, normalised so that test A is depth control (Figs 5.5, 6.5-6.7, 7.5-7.7);
- ``profiles.png``: the mean centreline depth of each condition;
- ``report.html`` (the figures, the tables, the paired tests, the comments) and
  ``results.json`` (the same numbers); with trials on parts with filler, a table per
  condition of the time to finish, the residual excess RMS and the over-sanded area
  (:func:`~teleosand.experiments.analysis.surface_summaries`), under ``"surface"`` in the
  JSON (absent otherwise).

matplotlib's object interface only (no pyplot, no global backend), as in
:mod:`teleosand.sim.plots`.
"""

from __future__ import annotations

import dataclasses
import html
import json
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..extras import optional_imports
from .analysis import (
    METRICS,
    SURFACE_METRICS,
    LikertSummary,
    PairedTest,
    SurfaceSummary,
    TrialMetrics,
    likert_summaries,
    paired_tests,
    surface_summaries,
    surface_trial_metrics,
    trial_metrics,
)
from .protocol import METHOD_LABELS
from .storage import Storage

with optional_imports("plots"):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

__all__ = ["Report", "plot_likert", "plot_metric", "plot_profiles", "write_report"]

_METHOD_COLOURS = {"force": "tab:orange", "depth": "tab:blue"}


@dataclass(frozen=True, slots=True)
class Report:
    """What :func:`write_report` wrote, and the numbers behind it."""

    folder: Path
    figures: dict[str, Path]
    html: Path
    json: Path
    metrics: list[TrialMetrics]
    tests: list[PairedTest]
    likert: list[LikertSummary]


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=120)
    return path


def plot_metric(metrics: list[TrialMetrics], metric: str, path: str | Path) -> Path:
    """Per comparison, constant force against depth control for one metric (um)."""
    title, figs = METRICS[metric]
    comps = sorted({m.comparison for m in metrics})
    fig = Figure(figsize=(1.9 * max(len(comps), 1) + 2.2, 3.6), layout="constrained")
    ax = fig.subplots()
    width = 0.36
    for i, comp in enumerate(comps):
        rows = [m for m in metrics if m.comparison == comp]
        by_participant: dict[int, dict[str, float]] = defaultdict(dict)
        for k, method in enumerate(("force", "depth")):
            vals = np.array([getattr(m, metric) * 1e6 for m in rows if m.method == method])
            x = i + (k - 0.5) * width
            if vals.size:
                ax.bar(
                    x,
                    vals.mean(),
                    width * 0.9,
                    color=_METHOD_COLOURS[method],
                    alpha=0.75,
                    yerr=vals.std(ddof=1) if vals.size > 1 else None,
                    capsize=3,
                    label=METHOD_LABELS[method] if i == 0 else None,
                )
            for m in rows:
                if m.method == method:
                    by_participant[m.participant][method] = getattr(m, metric) * 1e6
        for v in by_participant.values():
            if len(v) == 2:
                ax.plot(
                    [i - 0.5 * width, i + 0.5 * width],
                    [v["force"], v["depth"]],
                    color="0.3",
                    lw=0.7,
                    marker="o",
                    ms=3,
                    alpha=0.7,
                )
    ax.set_xticks(range(len(comps)), comps)
    ax.set_ylabel("um")
    ax.set_title(f"{title}\n(after thesis {figs})", fontsize=9)
    ax.legend(fontsize=8, frameon=False)
    ax.set_ylim(bottom=0.0)
    return _save(fig, Path(path))


def plot_likert(summaries: list[LikertSummary], scale: list[str], path: str | Path) -> Path:
    """A diverging stacked bar chart of one statement's answers, one bar per comparison.

    Disagreement extends left of zero, agreement right, the neutral answer is split across
    zero; bars are percentages of the answers.
    """
    s0 = summaries[0]
    points = s0.points
    neutral = (points - 1) / 2.0  # index of the middle answer (odd scales)
    cmap = _diverging(points)
    fig = Figure(figsize=(8.0, 1.0 + 0.6 * len(summaries)), layout="constrained")
    ax = fig.subplots()
    for row, s in enumerate(summaries):
        pct = 100.0 * np.array(s.counts, dtype=float) / max(s.n, 1)
        left = -float(pct[: math.floor(neutral)].sum())
        if points % 2:
            left -= 0.5 * float(pct[int(neutral)])
        for k in range(points):
            ax.barh(
                row,
                pct[k],
                left=left,
                color=cmap[k],
                edgecolor="white",
                height=0.6,
                label=scale[k] if row == 0 else None,
            )
            left += float(pct[k])
        ax.text(101, row, f"n = {s.n}", va="center", fontsize=8)
    ax.axvline(0.0, color="0.2", lw=0.8)
    ax.set_yticks(range(len(summaries)), [s.comparison for s in summaries])
    ax.set_xlim(-100, 112)
    ax.set_xlabel("% of answers  (test A = depth control, test B = constant force)")
    ax.set_title(f"\u201c{s0.statement}\u201d", fontsize=9)
    ax.legend(
        fontsize=7,
        ncol=min(points, 4),
        loc="upper center",
        bbox_to_anchor=(0.5, -0.35),
        frameon=False,
    )
    return _save(fig, Path(path))


#: The neutral answer's colour: a grey that shows on white, where the map's middle is white.
NEUTRAL_COLOUR = (0.72, 0.72, 0.72, 1.0)


def _diverging(points: int) -> list[tuple[float, ...]]:
    """Red (disagree) through grey (neutral, on odd scales) to blue (agree)."""
    with optional_imports("plots"):
        from matplotlib import colormaps

    cmap = colormaps["RdBu"]
    colours = [tuple(cmap(0.08 + 0.84 * k / max(points - 1, 1))) for k in range(points)]
    if points % 2:
        colours[points // 2] = NEUTRAL_COLOUR
    return colours


def plot_profiles(storage: Storage, metrics: list[TrialMetrics], path: str | Path) -> Path:
    """Mean centreline depth of each condition (um) against x (mm), centre section shaded."""
    fig = Figure(figsize=(7.0, 3.4), layout="constrained")
    ax = fig.subplots()
    groups: dict[str, list[np.ndarray]] = defaultdict(list)
    xs: dict[str, np.ndarray] = {}
    window: tuple[float, float] | None = None
    for m in metrics:
        dm = storage.depth_map(m.trial_id)
        groups[m.condition].append(dm.centreline)
        xs[m.condition] = dm.x
    for t in storage.trials():
        if t.kind == "trial":
            w = t.settings["window"]
            window = (float(w["x_min"]), float(w["x_max"]))
            break
    for label in sorted(groups):
        lines = [g for g in groups[label] if g.size == groups[label][0].size]
        ax.plot(
            xs[label] * 1e3,
            np.mean(lines, axis=0) * 1e6,
            label=f"{label} (n={len(lines)})",
            ls="-" if "depth" in label else "--",
        )
    if window is not None:
        ax.axvspan(window[0] * 1e3, window[1] * 1e3, color="0.9", zorder=0)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("mean depth (um)")
    ax.set_title("Centreline depth, mean per condition (shaded: centre section)", fontsize=9)
    ax.legend(fontsize=7, frameon=False)
    return _save(fig, Path(path))


def _fmt(x: float, scale: float = 1e6, digits: int = 3) -> str:
    return "n/a" if not math.isfinite(x) else f"{x * scale:.{digits}f}"


def _table(head: list[str], rows: list[list[str]]) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows
    )
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def _condition_rows(metrics: list[TrialMetrics]) -> list[list[str]]:
    by: dict[str, list[TrialMetrics]] = defaultdict(list)
    for m in metrics:
        by[m.condition].append(m)
    rows = []
    for label in sorted(by):
        ms = by[label]
        row = [label, str(len(ms))]
        for metric in ("mean_centre", *METRICS):
            vals = np.array([getattr(m, metric) for m in ms])
            sd = float(vals.std(ddof=1)) if vals.size > 1 else math.nan  # as the figures' bars
            row.append(f"{_fmt(float(vals.mean()))} ± {_fmt(sd)}")
        rows.append(row)
    return rows


def write_report(storage: Storage, folder: str | Path, *, include_simulated: bool = True) -> Report:
    """Every figure, ``report.html`` and ``results.json`` of the database, into ``folder``."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    metrics = trial_metrics(storage, include_simulated=include_simulated)
    tests = paired_tests(metrics)
    likert = likert_summaries(storage, include_simulated=include_simulated)
    figures: dict[str, Path] = {}
    if metrics:
        for metric in METRICS:
            name = metric.replace("_", "-")
            figures[name] = plot_metric(metrics, metric, out / f"{name}.png")
        figures["profiles"] = plot_profiles(storage, metrics, out / "profiles.png")
    scale = _scale(storage)
    by_statement: dict[str, list[LikertSummary]] = defaultdict(list)
    for s in likert:
        by_statement[s.statement_id].append(s)
    for sid, group in by_statement.items():
        labels = (
            scale if len(scale) == group[0].points else [str(k + 1) for k in range(group[0].points)]
        )
        figures[f"likert-{sid}"] = plot_likert(group, labels, out / f"likert-{sid}.png")

    people = storage.participants()
    payload: dict[str, Any] = {
        "participants": len(people),
        "simulated_participants": sum(p.simulated for p in people),
        "completed": sum(p.completed_at is not None for p in people),
        "trials": [dataclasses.asdict(m) | {"condition": m.condition} for m in metrics],
        "paired_tests": [dataclasses.asdict(t) for t in tests],
        "likert": [
            {k: v for k, v in dataclasses.asdict(s).items() if k != "values"} for s in likert
        ],
        "figures": {k: v.name for k, v in figures.items()},
    }
    surface = surface_trial_metrics(storage, include_simulated=include_simulated)
    summaries = surface_summaries(surface)
    if surface:  # only then, so that the results of experiments without filler are unchanged
        payload["surface"] = {
            "units": {k: unit for k, (_, unit) in SURFACE_METRICS.items()},
            "trials": [dataclasses.asdict(m) | {"condition": m.condition} for m in surface],
            "conditions": [dataclasses.asdict(c) | {"condition": c.condition} for c in summaries],
        }
    json_path = out / "results.json"
    json_path.write_text(json.dumps(_clean(payload), indent=2, allow_nan=False) + "\n", "utf-8")
    html_path = out / "report.html"
    html_path.write_text(
        _html(storage, payload, metrics, tests, likert, figures, summaries), "utf-8"
    )
    return Report(out, figures, html_path, json_path, metrics, tests, likert)


def _surface_html(summaries: list[SurfaceSummary]) -> str:
    head = ["condition", "n", "finished"]
    head += [f"{title} ({unit})" for title, unit in SURFACE_METRICS.values()]
    digits = {"duration": 1, "residual_rms": 2, "over_sanded_area": 0}
    rows = []
    for c in summaries:
        cells = [c.condition, str(c.n), str(c.finished)]
        for key in SURFACE_METRICS:
            m, sd = c.mean[key], c.sd[key]
            cells.append(f"{_fmt(m, 1.0, digits[key])} ± {_fmt(sd, 1.0, digits[key])}")
        rows.append(cells)
    return (
        "<h2>Sanding to the surface per condition</h2>"
        "<p class='note'>Parts with filler; mean ± standard deviation over trials. Residual "
        "excess: RMS of the filler left over the filled cells of the band the pad swept; "
        "over-sanded: removal deeper than the excess plus the part's tolerance; time to "
        "finish: the trial's length (its limit if not finished).</p>" + _table(head, rows)
    )


def _clean(x: Any) -> Any:
    """NaN and infinities as null: strict JSON has no such numbers."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    return x


def _scale(storage: Storage) -> list[str]:
    for p in storage.participants():
        settings = storage.protocol_settings(p.protocol_id)
        return [str(s) for s in settings["questionnaire"]["scale"]]
    return []


def _html(
    storage: Storage,
    payload: dict[str, Any],
    metrics: list[TrialMetrics],
    tests: list[PairedTest],
    likert: list[LikertSummary],
    figures: dict[str, Path],
    surface: list[SurfaceSummary] | None = None,
) -> str:
    esc = html.escape
    parts = [
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>",
        "<title>teleosand experiment report</title><style>",
        "body{font-family:system-ui,sans-serif;margin:2em auto;max-width:62em;color:#222}",
        "table{border-collapse:collapse;margin:1em 0;font-size:.9em}",
        "td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left}",
        "img{max-width:100%;display:block;margin:1em 0}.note{color:#666;font-size:.9em}",
        "</style></head><body>",
        "<h1>Operator experiment: results</h1>",
        f"<p>{payload['participants']} participants ({payload['simulated_participants']} "
        f"simulated), {payload['completed']} completed, {len(metrics)} trials analysed.</p>",
    ]
    if payload["simulated_participants"]:
        parts.append(
            "<p class='note'>Simulated participants are scripted operators: their numbers "
            "test the toolkit and are not data about people.</p>"
        )
    parts.append("<h2>Depth variation per condition</h2>")
    parts.append(
        "<p class='note'>Centreline depth, um; mean ± standard deviation over participants. "
        "Centre section: the visible window, the part less a pad diameter at each end. RMS "
        "about the mean depth (thesis sec. 5.3, Table 7.1).</p>"
    )
    parts.append(
        _table(
            ["condition", "n", "mean depth", "RMS centre", "RMS whole part", "min-max centre"],
            _condition_rows(metrics),
        )
    )
    for name in ("rms-centre", "rms-whole", "minmax-centre", "profiles"):
        if name in figures:
            parts.append(f"<img src='{esc(figures[name].name)}' alt='{esc(name)}'>")
    if surface:
        parts.append(_surface_html(surface))
    parts.append("<h2>Paired tests: depth control against constant force</h2>")
    parts.append(
        "<p class='note'>Wilcoxon signed-rank, two-sided, on each participant's two tests of "
        "a comparison; change = mean depth control / mean constant force - 1.</p>"
    )
    parts.append(
        _table(
            [
                "comparison",
                "metric",
                "n",
                "constant force (um)",
                "depth control (um)",
                "change",
                "W",
                "p",
                "note",
            ],
            [
                [
                    t.comparison,
                    t.metric,
                    str(t.n),
                    _fmt(t.mean_force),
                    _fmt(t.mean_depth),
                    "n/a" if not math.isfinite(t.change_percent) else f"{t.change_percent:+.1f} %",
                    _fmt(t.statistic, 1.0, 1),
                    _fmt(t.p_value, 1.0, 4),
                    t.note,
                ]
                for t in tests
            ],
        )
    )
    parts.append("<h2>Questionnaire</h2>")
    parts.append(
        "<p class='note'>Answers normalised so that test A is depth control and test B "
        "constant force (as the thesis's figures); one-sample Wilcoxon signed-rank against "
        "the neutral answer.</p>"
    )
    if likert:
        points = likert[0].points
        parts.append(
            _table(
                [
                    "statement",
                    "comparison",
                    "n",
                    *[str(k + 1) for k in range(points)],
                    "median",
                    "p",
                ],
                [
                    [
                        s.statement,
                        s.comparison,
                        str(s.n),
                        *map(str, s.counts),
                        f"{s.median:g}",
                        _fmt(s.p_value, 1.0, 4),
                    ]
                    for s in likert
                ],
            )
        )
    for name, path in figures.items():
        if name.startswith("likert-"):
            parts.append(f"<img src='{esc(path.name)}' alt='{esc(name)}'>")
    comments = storage.comments()
    if comments:
        parts.append("<h2>Comments</h2><ul>")
        number = {p.id: p.number for p in storage.participants()}
        parts += [f"<li>participant {number[pid]}: {esc(text)}</li>" for pid, text in comments]
        parts.append("</ul>")
    parts.append("</body></html>\n")
    return "\n".join(parts)
