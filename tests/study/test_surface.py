"""The acceptance study of sanding to the surface: the dwell bound, the table, the figures."""

from __future__ import annotations

import csv
import math
import statistics
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from teleosand.parts import Dome, FlatPart, Strip, filled_excess
from teleosand.removal import Sander
from teleosand.study.surface import (
    METHODS,
    dwell_bound,
    plot_profiles,
    plot_study,
    study_rows,
    write_table,
)

ROOT = Path(__file__).resolve().parents[2]
KP = 1.362e-9


@dataclass(frozen=True)
class Trial:
    part: str
    method: str
    duration: float
    finished: bool
    residual_rms: float
    over_sanded_area: float
    over_sanded_share: float


@pytest.fixture(scope="module")
def bound() -> object:
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    part = FlatPart(0.2, 0.06)
    e = filled_excess(
        0.2, 0.06, [Dome(-0.03, 0.0, 0.0285, 20e-6), Strip(0.04, 0.0, 0.06, 0.02, 12e-6)], 1e-3
    )
    return dwell_bound(
        "flat", part, e, sander=pad, preston=KP, force=18.5, tolerance=3e-6,
        travel=(-0.0715, 0.0715), spacing=0.01,
    )  # fmt: skip


def test_the_bound_is_judged_by_its_simulated_removal(bound: object) -> None:
    b = bound
    plan, removal, m = b.plan, b.removal, b.metrics  # type: ignore[attr-defined]
    # one row along the track: the sander's 1-D travel
    assert np.unique(plan.positions[:, 1]).size == 1
    assert abs(plan.positions[0, 1]) < 1e-3
    # the simulator's run of the plan is the plan's own removal A t
    assert np.abs(removal - plan.removal).max() < 1e-3 * plan.removal.max()
    # the numbers, counted cell by cell over the stadium about the travel
    e, R, tol = plan.excess, 0.0285, 3e-6
    squares, over = [], 0
    for i, yi in enumerate(e.y):
        for j, xj in enumerate(e.x):
            t, h = e.thickness[i, j], removal[i, j]
            gap = max(-0.0715 - xj, xj - 0.0715, 0.0)
            if t > 0.0 and gap * gap + yi * yi <= R * R:
                squares.append(max(t - h, 0.0) ** 2)
            over += h > t + tol
    assert m.residual_rms == pytest.approx(math.sqrt(sum(squares) / len(squares)), rel=1e-9)
    assert m.over_sanded_area == pytest.approx(over * 1e-6, rel=1e-9)
    assert b.time == pytest.approx(plan.times.sum() + plan.travel_time)  # type: ignore[attr-defined]
    assert b.time > 0.0  # type: ignore[attr-defined]


def _trials() -> list[Trial]:
    rng = np.random.default_rng(3)
    out = []
    for part in ("curved", "flat"):
        for method in ("surface", "force", "depth"):
            for _ in range(3):
                out.append(
                    Trial(part, method, float(rng.uniform(5, 60)), bool(rng.random() < 0.5),
                          float(rng.uniform(1e-6, 9e-6)), float(rng.uniform(0, 8e-3)),
                          float(rng.uniform(0, 0.6)))
                )  # fmt: skip
    return out


def test_rows_are_each_conditions_mean_and_spread(bound: object) -> None:
    trials = _trials()
    rows = study_rows(trials, [bound])  # type: ignore[list-item]
    # the bound's part first, then the others; methods in the table's order, bound last
    assert [(r.part, r.method) for r in rows] == [("flat", m) for m in METHODS] + [
        ("curved", m) for m in ("force", "depth", "surface")
    ]
    for r in rows:
        if r.method == "dwell":
            assert r.n == 1
            assert r.finished == 1
            assert math.isnan(r.sd["time"])
            assert r.mean["residual_rms"] == pytest.approx(bound.metrics.residual_rms * 1e6)  # type: ignore[attr-defined]
            continue
        mine = [t for t in trials if (t.part, t.method) == (r.part, r.method)]
        assert r.n == len(mine) == 3
        assert r.finished == sum(t.finished for t in mine)
        um = [t.residual_rms * 1e6 for t in mine]
        mm2 = [t.over_sanded_area * 1e6 for t in mine]
        assert r.mean["residual_rms"] == pytest.approx(statistics.fmean(um))
        assert r.sd["residual_rms"] == pytest.approx(statistics.stdev(um))
        assert r.mean["over_sanded_area"] == pytest.approx(statistics.fmean(mm2))
        assert r.mean["over_sanded_share"] == pytest.approx(
            100 * statistics.fmean(t.over_sanded_share for t in mine)
        )
        assert r.sd["time"] == pytest.approx(statistics.stdev(t.duration for t in mine))


def test_the_table_and_the_figures_are_written(bound: object, tmp_path: Path) -> None:
    trials = _trials()
    rows = study_rows(trials, [bound])  # type: ignore[list-item]
    write_table(rows, tmp_path / "t.csv", tmp_path / "t.md")
    with (tmp_path / "t.csv").open(encoding="utf-8") as f:
        back = list(csv.DictReader(f))
    assert len(back) == len(rows)
    for r, b in zip(rows, back, strict=True):
        assert b["method"] == METHODS[r.method]
        assert float(b["residual_rms_um"]) == pytest.approx(r.mean["residual_rms"], rel=1e-5)
        assert float(b["time_s"]) == pytest.approx(r.mean["time"], rel=1e-5)
    md = (tmp_path / "t.md").read_text("utf-8").splitlines()
    assert len(md) == len(rows) + 2
    assert "dwell-time bound" in md[5]
    assert " ± " in md[2]
    b = bound
    png = plot_study(rows, trials, tmp_path / "s.png")
    profiles = plot_profiles(
        {"flat": b.plan.excess},  # type: ignore[attr-defined]
        {("flat", "dwell"): [b.removal], ("flat", "force"): [b.removal * 2.0]},  # type: ignore[attr-defined]
        {"flat": 3e-6},
        tmp_path / "p.png",
    )
    for p in (png, profiles):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_a_reduced_study_runs_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "study"
    run = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "surface_study.py"), "--participants", "1",
         "--grid", "1mm", "--trial-duration", "15s", "--out", str(out), "--figures", str(out)],
        capture_output=True, text=True, cwd=ROOT, timeout=600, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    with (out / "surface_study.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [(r["part"], r["method"]) for r in rows] == [
        (part, label) for part in ("flat", "curved") for label in METHODS.values()
    ]
    for r in rows:
        assert float(r["time_s"]) <= 15.0 + 1e-9
        assert float(r["residual_rms_um"]) >= 0.0
        assert 0.0 <= float(r["over_sanded_share_%"]) <= 100.0
    # constant force sands the bare part along the whole track; to the surface it may not
    by = {(r["part"], r["method"]): r for r in rows}
    for part in ("flat", "curved"):
        force = float(by[(part, "constant force")]["over_sanded_area_mm^2"])
        surface = float(by[(part, "to surface")]["over_sanded_area_mm^2"])
        assert surface < force
    for name in ("surface_study.png", "surface_study_profiles.png", "surface_study.md"):
        assert (out / name).stat().st_size > 0
