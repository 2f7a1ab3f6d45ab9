"""Stationary detection: the operator's commands against the thesis's mixture, held out.

Sessions of :func:`teleosand.control.recording.operator_session` - minimum-jerk strokes of
50-200 mm, reversals, creep at 2-5 mm/s, pauses of 0.2-3 s, the robot 250 ms behind the
commands - at 1 kHz, read at lower tick rates, with 0.5, 1 and 2 mm/s of measurement noise
on each axis. Seeds 0-9 are for fitting: the cue detector's parameters were chosen on them,
and the "thesis-refit" mixture is fitted to their speeds (100 Hz, as
``scripts/fit_default_detector.py``). Every number printed comes from held-out sessions,
seeds 2000 and up, which nothing was fitted or tuned on.

Detectors: ``cues`` (:class:`~teleosand.control.MotionCueDetector`, the default), ``thesis``
(the shipped mixture, tau = 50 ms, threshold 0.5; sec. 5.2) and ``thesis-refit``. Per noise
level and tick rate: precision and recall of the "at rest" ticks, the reversals flagged
(stationary within 0.25 s of the zero crossing), the share of creep ticks flagged, and the
median onset (robot stops -> detection) and release (robot starts -> release) delays.
A second table runs the cue detector on robots whose delay is not the 250 ms it assumes; a
third gives the force-time that each detector's false detections add outside the pauses,
the controller run tick by tick on a flat part in depth mode at full trigger.

Run from the repository root (about a minute)::

    .venv/bin/python scripts/detector_study.py [--json] [--figure out/detector.png]
        [--sessions 4] [--duration 120]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from teleosand.control import (
    ControlInputs,
    ControllerConfig,
    MixtureTracker,
    Mode,
    MotionCueDetector,
    MotionCueTracker,
    StationaryDetector,
    TeleopController,
    fit_stationary_detector,
    load_default_detector,
)
from teleosand.control.recording import (
    DetectionScores,
    OperatorSession,
    StationaryTracker,
    operator_session,
    score_detections,
    stationary_decisions,
)
from teleosand.files.presets import load_preset

NOISES = (0.5e-3, 1e-3, 2e-3)  # m/s on each axis
RATES = (1000.0, 200.0, 100.0, 50.0, 20.0)  # Hz
FIT_SEEDS = range(10)
HELD_OUT = 2000
TAU, THRESHOLD = 0.05, 0.5  # the thesis's filter (sec. 5.2)

Factory = Callable[[], StationaryTracker]


def refit_mixture(duration: float) -> StationaryDetector:
    """The thesis's mixture fitted to the fitting sessions' speeds, at 100 Hz."""
    speeds = [
        operator_session(duration, noise=NOISES[k % 3], seed=k).resampled(100.0).speed
        for k in FIT_SEEDS
    ]
    return fit_stationary_detector(np.concatenate(speeds), seed=0, source="fitting sessions")


def detectors(refit: StationaryDetector) -> dict[str, tuple[Factory, bool]]:
    """name -> (new tracker, whether it gets the operator's commands)."""
    shipped = load_default_detector()
    return {
        "cues": (
            lambda: MotionCueTracker(MotionCueDetector(), MixtureTracker(shipped, TAU, THRESHOLD)),
            True,
        ),
        "thesis": (lambda: MixtureTracker(shipped, TAU, THRESHOLD), False),
        "thesis-refit": (lambda: MixtureTracker(refit, TAU, THRESHOLD), False),
    }


def score(
    sessions: list[OperatorSession], make: Factory, rate: float, command: bool
) -> DetectionScores:
    out = []
    for s in sessions:
        r = s.resampled(rate)
        out.append(score_detections(r, stationary_decisions(r, make(), with_command=command)))
    return DetectionScores.combined(out)


def row(c: DetectionScores) -> dict[str, Any]:
    return {
        "precision": round(c.precision, 4),
        "recall": round(c.recall, 4),
        "reversals_flagged": c.reversals_flagged,
        "reversals": c.reversals,
        "creep_flagged": round(c.creep_share, 4),
        "onset_ms": round(1e3 * c.median_onset, 1),
        "release_ms": round(1e3 * c.median_release, 1),
        "pauses": c.pauses,
        "pauses_missed": c.pauses_missed,
    }


def forces(session: OperatorSession, config: ControllerConfig) -> np.ndarray:
    """The controller's force on a flat part, depth mode, full trigger, tick by tick, N."""
    ctl = TeleopController(config)
    t, vx, vy, cmd = (a.tolist() for a in (session.t, session.vx, session.vy, session.command))
    out = np.empty(len(t))
    for k in range(len(t)):
        u = ControlInputs(
            (vx[k], vy[k]),
            0.0,
            0.0,
            (0.0, 1.0),
            1.0,
            Mode.DEPTH,
            t[k],
            commanded_velocity=(cmd[k - 1], 0.0) if k else None,
            command_stamp=t[k - 1] if k else None,
        )
        out[k] = ctl.step(t[k], u).force
    return out


def extra_force_time(sessions: list[OperatorSession], rate: float) -> dict[str, float]:
    """Force-time outside the pauses that each detector adds to the law's, in %.

    Outside the pauses the law's force is the right one: what a detector adds there is its
    false detections' constant force (and the slew back down).
    """
    p = load_preset("thesis-flat")
    base = ControllerConfig(p.sander, p.preston, max_force=80.0)
    configs = {
        "cues": base,
        "thesis": ControllerConfig(p.sander, p.preston, max_force=80.0, stationary_method="thesis"),
        "none": ControllerConfig(p.sander, p.preston, max_force=80.0, detector=None),
    }
    totals = dict.fromkeys(configs, 0.0)
    for s in sessions:
        r = s.resampled(rate)
        moving = ~r.at_rest & (r.t >= r.scored_from)
        for name, cfg in configs.items():
            totals[name] += float(forces(r, cfg)[moving].sum())
    law = totals["none"]
    return {name: round(100.0 * (totals[name] - law) / law, 2) for name in ("cues", "thesis")}


def study(n_sessions: int, duration: float) -> dict[str, Any]:
    refit = refit_mixture(duration)
    dets = detectors(refit)
    rows = []
    force_time = []
    for i, noise in enumerate(NOISES):
        seeds = [HELD_OUT + 100 * i + k for k in range(n_sessions)]
        sessions = [operator_session(duration, noise=noise, seed=s) for s in seeds]
        extra = extra_force_time(sessions, 100.0)
        force_time.append({"noise_mm_s": noise * 1e3, "rate_hz": 100.0, **extra})
        for rate in RATES:
            for name, (make, command) in dets.items():
                c = score(sessions, make, rate, command)
                rows.append(
                    {"detector": name, "noise_mm_s": noise * 1e3, "rate_hz": rate, **row(c)}
                )
    lead = []
    make = dets["cues"][0]
    for delay in (0.15, 0.2, 0.25, 0.3, 0.35):
        seeds = [HELD_OUT + 900 + k for k in range(n_sessions)]
        sessions = [operator_session(duration, noise=1e-3, delay=delay, seed=s) for s in seeds]
        c = score(sessions, make, 100.0, True)
        lead.append({"robot_delay_ms": delay * 1e3, "command_lead_ms": 250.0, **row(c)})
    return {
        "sessions_per_noise": n_sessions,
        "duration_s": duration,
        "held_out_seeds_from": HELD_OUT,
        "fit_seeds": list(FIT_SEEDS),
        "refit_mixture": {"weights": refit.weights, "stds": refit.stds},
        "rows": rows,
        "lead_mismatch": lead,
        "extra_force_time_percent": force_time,
        "targets": targets(rows),
    }


def targets(rows: list[dict[str, Any]]) -> dict[str, bool]:
    """The targets, judged on the cue detector's rows."""
    cues = [r for r in rows if r["detector"] == "cues"]
    return {
        "precision >= 0.95": all(r["precision"] >= 0.95 for r in cues),
        "recall >= 0.98": all(r["recall"] >= 0.98 for r in cues),
        "no reversal flagged at >= 100 Hz": all(
            r["reversals_flagged"] == 0 for r in cues if r["rate_hz"] >= 100.0
        ),
        "median onset <= 50 ms": all(r["onset_ms"] <= 50.0 for r in cues),
    }


def print_table(result: dict[str, Any]) -> None:
    n, d = result["sessions_per_noise"], result["duration_s"]
    print(
        f"held-out sessions: {n} x {d:g} s per noise level, seeds {HELD_OUT}+; robot delay 250 ms"
    )
    head = (
        f"{'noise':>6} {'rate':>5}  {'detector':<12} {'prec':>6} {'recall':>6} "
        f"{'reversals':>9} {'creep':>6} {'onset':>7} {'release':>7}"
    )
    print(head)
    units = ("", "", "flagged", "flag%", "ms", "ms")
    widths = (6, 6, 9, 6, 7, 7)
    print(
        f"{'mm/s':>6} {'Hz':>5}  {'':<12} "
        + " ".join(f"{u:>{w}}" for u, w in zip(units, widths, strict=True))
    )
    for r in result["rows"]:
        rev = f"{r['reversals_flagged']}/{r['reversals']}"
        print(
            f"{r['noise_mm_s']:>6.1f} {r['rate_hz']:>5.0f}  {r['detector']:<12} "
            f"{r['precision']:>6.3f} {r['recall']:>6.3f} {rev:>9} {100 * r['creep_flagged']:>6.1f} "
            f"{r['onset_ms']:>7.0f} {r['release_ms']:>7.0f}"
        )
    print("\ncues, 100 Hz, 1 mm/s, command_lead 250 ms, on robots of another delay:")
    print(f"{'delay ms':>8} {'prec':>6} {'recall':>6} {'reversals':>9} {'onset':>7} {'release':>7}")
    for r in result["lead_mismatch"]:
        rev = f"{r['reversals_flagged']}/{r['reversals']}"
        print(
            f"{r['robot_delay_ms']:>8.0f} {r['precision']:>6.3f} {r['recall']:>6.3f} {rev:>9} "
            f"{r['onset_ms']:>7.0f} {r['release_ms']:>7.0f}"
        )
    print("\nforce-time outside the pauses added to the law's (flat part, depth mode, 100 Hz):")
    for r in result["extra_force_time_percent"]:
        print(f"  {r['noise_mm_s']:.1f} mm/s: cues {r['cues']:+.1f} %, thesis {r['thesis']:+.1f} %")
    print("\ntargets (cues):")
    for name, ok in result["targets"].items():
        print(f"  {'met' if ok else 'MISSED':<6} {name}")


def figure(path: Path) -> Path:
    """One held-out session (2 mm/s, 100 Hz) with both detectors' decisions."""
    from teleosand.extras import optional_imports

    with optional_imports("plots"):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

    s = operator_session(60.0, noise=2e-3, seed=HELD_OUT + 200).resampled(100.0)
    dets = detectors(load_default_detector())
    cues = stationary_decisions(s, dets["cues"][0]())
    thesis = stationary_decisions(s, dets["thesis"][0](), with_command=False)
    fig = Figure(figsize=(11, 6), layout="constrained")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    top.plot(s.t, 1e3 * s.vx, lw=0.5, color="0.6", label="measured $v_x$")
    top.plot(s.t, 1e3 * s.command, lw=1.0, color="C0", label="operator's command (250 ms ahead)")
    top.plot(s.t, 1e3 * s.velocity, lw=1.0, color="k", ls="--", label="robot (true)")
    for r in s.reversals:
        top.axvline(r, color="C3", lw=0.6, alpha=0.5)
    top.set_ylabel("velocity, mm/s")
    top.set_ylim(-200, 200)
    top.legend(loc="upper right", fontsize=8)
    top.set_title("held-out session, 2 mm/s noise per axis, 100 Hz ticks; red lines: reversals")
    lanes = [("at rest", s.at_rest, "k"), ("cues", cues, "C2"), ("thesis", thesis, "C1")]
    for i, (_, mask, color) in enumerate(lanes):
        y = len(lanes) - 1 - i
        bottom.fill_between(s.t, y, y + 0.8 * mask, step="post", color=color, lw=0)
    creep = s.creep.astype(float)
    bottom.fill_between(s.t, -1, -1 + 0.8 * creep, step="post", color="C4", lw=0)
    bottom.set_yticks([2.4, 1.4, 0.4, -0.6], ["at rest", "cues", "thesis", "creep"])
    bottom.set_xlabel("t, s")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--figure", type=Path, help="write a figure of one session (needs [plots])")
    p.add_argument("--sessions", type=int, default=4, help="held-out sessions per noise level")
    p.add_argument("--duration", type=float, default=120.0, help="length of a session, s")
    args = p.parse_args(argv)
    result = study(args.sessions, args.duration)
    if args.figure is not None:
        result["figure"] = str(figure(args.figure))
    if args.json:
        json.dump(result, sys.stdout, indent=1)
        print()
    else:
        print_table(result)
        if args.figure is not None:
            print(f"\nfigure: {result['figure']}")
    return 0 if all(result["targets"].values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
