"""Filler parts in the experiment toolkit: the protocol, the station, the metrics, the report."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from teleosand.control import Mode, TriggerScale
from teleosand.errors import FieldError
from teleosand.experiments.analysis import (
    surface_summaries,
    surface_trial_metrics,
    trial_excess,
    trial_metrics,
)
from teleosand.experiments.participants import (
    VISIBLE_EXCESS,
    ScriptedOperator,
    filler_cells,
    filler_left,
    run_simulated_participant,
)
from teleosand.experiments.protocol import (
    Condition,
    Protocol,
    load_builtin_protocol,
    parse_protocol,
)
from teleosand.experiments.report import write_report
from teleosand.experiments.session import station_for
from teleosand.experiments.storage import DepthMap, Storage
from teleosand.parts import FlatPart
from teleosand.parts.filler import Cluster, Dome, Strip, filled_excess
from teleosand.sim.residual import residual_metrics, swept_band
from teleosand.teleop.operators import DeviceInput
from teleosand.teleop.station import SandingStation


def _data(name: str = "surface-virtual") -> dict[str, Any]:
    text = (
        resources.files("teleosand.experiments")
        .joinpath("protocols", f"{name}.toml")
        .read_text("utf-8")
    )
    return tomllib.loads(text)


def _quick(trial: float = 0.5, grid: float = 1e-3) -> Protocol:
    p = load_builtin_protocol("surface-virtual")
    return dataclasses.replace(p, practice=None, trial_duration=trial, grid=grid)


def test_the_builtin_protocol_sands_three_shapes_on_two_curvatures() -> None:
    p = load_builtin_protocol("surface-virtual")
    assert [(c.part, c.method) for c in p.conditions] == [
        (part, m) for part in ("flat", "curved") for m in ("force", "depth", "surface")
    ]
    assert {c.label.split(" / ")[1] for c in p.conditions} == {
        "constant force",
        "depth control",
        "to surface",
    }
    assert p.comparisons() == {"flat": (0, 1), "curved": (3, 4)}  # test A/B: force vs depth
    assert p.parts["flat"].kind == "flat"
    assert p.parts["curved"].kind == "constant"
    assert (p.parts["curved"].part.kx, p.parts["curved"].part.ky) == (2.0, 1.33)  # Table 4.1
    pad = p.sander.pad_radius
    for spec in p.parts.values():
        assert [type(f) for f in spec.filler] == [Dome, Strip, Cluster]
        assert spec.max_overhang == 0.0
        assert 0.0 < spec.tolerance < spec.max_depth
        for patch in spec.filler:
            one = filled_excess(spec.length, spec.width, [patch], 0.5e-3)
            _, cols = np.nonzero(one.thickness > 0.0)
            # no smaller than the pad along the travel, and beyond the band it sweeps
            assert one.x[cols].max() - one.x[cols].min() >= 2.0 * pad - 1e-3
            for side in (-pad, pad):
                assert one.thickness[np.argmin(np.abs(one.y - side))].max() > 0.0
            # a few passes thick: tens of um against max_depth a pass
            assert 2.0 * spec.max_depth < one.thickness.max() < 10.0 * spec.max_depth


def test_the_part_record_keeps_its_filler_and_rebuilds_the_map() -> None:
    p = load_builtin_protocol("surface-virtual")
    spec = p.parts["curved"]
    record = spec.to_dict()
    assert record["tolerance"] == spec.tolerance
    assert len(record["filler"]) == 3
    excess = spec.excess(p.grid)
    assert excess is not None
    # the record alone, through JSON as stored, gives the same map on the station's grid
    stored = json.loads(json.dumps({"part": record}))
    st = station_for(p, Condition("curved", "force"))
    found = trial_excess(stored, DepthMap(st.depth, float(st.x[0]), float(st.y[0]), st.grid))
    assert found is not None
    assert found[1] == spec.tolerance
    assert np.array_equal(found[0].thickness, excess.thickness)
    with pytest.raises(FieldError, match="depth map"):
        trial_excess(stored, DepthMap(np.zeros((3, 3)), 0.0, 0.0, p.grid))


def test_protocols_without_filler_are_recorded_as_before() -> None:
    for name in ("ch5-virtual", "ch7-virtual"):
        p = load_builtin_protocol(name)
        for spec in p.parts.values():
            assert "filler" not in spec.to_dict()
            assert "tolerance" not in spec.to_dict()
            assert spec.excess(p.grid) is None
        assert {c.method for c in p.conditions} == {"force", "depth"}


def _with(data: dict[str, Any], **changes: Any) -> dict[str, Any]:
    d = copy.deepcopy(data)
    for path, value in changes.items():
        *keys, last = path.split("__")
        t: Any = d
        for k in keys:
            t = t[int(k)] if k.isdigit() else t[k]
        if value is None:
            del t[last]
        else:
            t[last] = value
    return d


@pytest.mark.parametrize(
    ("changes", "field", "says"),
    [
        ({"parts__flat__tolerance": None}, "parts.flat.tolerance", "3um"),
        ({"parts__flat__filler": None}, "parts.flat.tolerance", "only with filler"),
        ({"parts__flat__filler__1__kind": "blob"}, "parts.flat.filler[1].kind", "strip"),
        ({"parts__flat__tolerance": "-1um"}, "parts.flat.tolerance", ">= 0"),
    ],
)
def test_bad_filler_or_tolerance_names_the_field(
    changes: dict[str, Any], field: str, says: str
) -> None:
    with pytest.raises(FieldError) as err:
        parse_protocol(_with(_data(), **changes), "p.toml")
    assert field in str(err.value)
    assert says in str(err.value)


def test_surface_is_refused_on_a_part_without_filler() -> None:
    data = _data("ch7-virtual")
    data["conditions"].append({"part": "flat", "method": "surface"})
    with pytest.raises(FieldError) as err:
        parse_protocol(data, "p.toml")
    assert "conditions[4].method" in str(err.value)
    assert "has none" in str(err.value)


def test_surface_comes_beside_the_pair_once() -> None:
    data = _data()
    data["conditions"].append({"part": "flat", "method": "surface"})
    with pytest.raises(FieldError, match="at most once"):
        parse_protocol(data, "p.toml")
    data = _data()
    data["conditions"] = [c for c in data["conditions"] if c["method"] != "depth"]
    with pytest.raises(FieldError, match="once with 'depth'"):
        parse_protocol(data, "p.toml")
    data = _data()
    data["conditions"] = [c for c in data["conditions"] if c["method"] != "surface"]
    assert len(parse_protocol(data).conditions) == 4  # surface is optional


def test_the_station_gets_the_map_the_tolerance_and_the_mode() -> None:
    p = _quick()
    for method, mode in (("force", Mode.FORCE), ("surface", Mode.SURFACE)):
        st = station_for(p, Condition("flat", method))  # type: ignore[arg-type]
        assert st.mode is mode
        assert st.excess is not None
        spec_map = p.parts["flat"].excess(p.grid)
        assert spec_map is not None
        assert np.array_equal(st.excess.thickness, spec_map.thickness)
        assert np.array_equal(st.excess.x, st.x)
        assert np.array_equal(st.excess.y, st.y)
    plain = station_for(load_builtin_protocol(), Condition("flat", "force"))
    assert plain.excess is None


def test_what_a_scripted_participant_sees_of_the_filler() -> None:
    p = _quick()
    st = station_for(p, Condition("curved", "force"))
    cells = filler_cells(st)
    assert st.excess is not None
    # independently: cells within a pad radius of the travel's segment, with filler
    R, (lo, hi) = st.sander.pad_radius, st.travel
    X, Y = np.meshgrid(st.x, st.y)
    near = np.hypot(np.clip(X, lo, hi) - X, Y) <= R
    assert np.array_equal(cells, near & (st.excess.thickness > 0.0))
    start = float(np.mean(st.excess.thickness[cells] > VISIBLE_EXCESS))
    assert filler_left(st, cells) == pytest.approx(start)
    assert 0.8 < start < 1.0  # the rims of the patches are thinner than what shows


def test_a_participant_stops_when_the_filler_looks_done(tmp_path: Path) -> None:
    p = dataclasses.replace(
        _quick(trial=1.0), conditions=(Condition("flat", "force"), Condition("flat", "depth"))
    )
    with Storage(tmp_path / "a.sqlite") as db:  # everything looks done: stops at once
        run_simulated_participant(db, p, ScriptedOperator(finish_share=1.0, seed=1))
        assert {t.end_reason for t in db.trials()} == {"finished"}
        assert max(t.duration for t in db.trials()) < 2.0 / p.frame_rate
    with Storage(tmp_path / "b.sqlite") as db:  # nothing looks done: runs to the limit
        run_simulated_participant(db, p, ScriptedOperator(finish_share=0.0, seed=1))
        assert {t.end_reason for t in db.trials()} == {"time"}
    drawn = [ScriptedOperator(seed=s).finish_share for s in range(40)]
    assert all(0.05 <= d <= 0.25 for d in drawn)  # type: ignore[operator]
    assert len(set(drawn)) == 40
    with pytest.raises(Exception, match="finish_share"):
        ScriptedOperator(finish_share=1.5)


@pytest.fixture(scope="module")
def sanded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One scripted participant through every condition of the protocol, 1.5 s trials."""
    path = tmp_path_factory.mktemp("surface") / "x.sqlite"
    with Storage(path) as db:
        run_simulated_participant(
            db, _quick(trial=1.5), ScriptedOperator(finish_share=0.0, trigger=1.0, seed=2)
        )
    return path


def test_trial_metrics_match_a_cell_by_cell_computation(sanded: Path) -> None:
    p = _quick(trial=1.5)
    with Storage(sanded) as db:
        metrics = surface_trial_metrics(db)
        assert {(m.part, m.method) for m in metrics} == {(c.part, c.method) for c in p.conditions}
        for m in metrics:
            t = next(t for t in db.trials() if t.id == m.trial_id)
            depth = db.depth_map(t.id)
            # the excess straight from the protocol's patches, evaluated at the grid points
            spec = p.parts[t.part]
            thickness = np.zeros(depth.depth.shape)
            for patch in spec.filler:
                for i, yi in enumerate(depth.y):
                    thickness[i] += patch.thickness(depth.x, np.full(depth.x.size, yi))
            R = p.sander.pad_radius
            lo, hi = t.settings["travel"]
            squares, filled, over = [], 0, 0
            for i, yi in enumerate(depth.y):
                for j, xj in enumerate(depth.x):
                    e, h = thickness[i, j], depth.depth[i, j]
                    gap = max(lo - xj, xj - hi, 0.0)
                    if e > 0.0 and gap * gap + yi * yi <= R * R:
                        squares.append(max(e - h, 0.0) ** 2)
                        filled += 1
                    over += h > e + spec.tolerance
            assert m.residual_rms == pytest.approx(math.sqrt(sum(squares) / filled), rel=1e-9)
            assert m.over_sanded_area == pytest.approx(over * p.grid**2, rel=1e-9)
            assert m.duration == pytest.approx(t.duration)
            assert not m.finished
        assert metrics[0].residual_rms > 0.0
        assert any(m.over_sanded_area > 0.0 for m in metrics)  # constant force sands bare part
        assert len(trial_metrics(db)) == 6  # the depth metrics still come for every trial


def test_the_report_tabulates_the_surface_conditions(sanded: Path, tmp_path: Path) -> None:
    with Storage(sanded) as db:
        report = write_report(db, tmp_path / "r")
        summaries = surface_summaries(surface_trial_metrics(db))
    results = json.loads(report.json.read_text("utf-8"))
    assert results["surface"]["units"] == {
        "duration": "s",
        "residual_rms": "um",
        "over_sanded_area": "mm^2",
    }
    assert [c["condition"] for c in results["surface"]["conditions"]] == [
        f"{part} / {m}"
        for part in ("curved", "flat")
        for m in ("constant force", "depth control", "to surface")
    ]
    for c, s in zip(results["surface"]["conditions"], summaries, strict=True):
        trials = [t for t in results["surface"]["trials"] if t["condition"] == c["condition"]]
        assert c["n"] == len(trials) == 1
        assert c["mean"]["residual_rms"] == pytest.approx(trials[0]["residual_rms"] * 1e6)
        assert c["mean"]["over_sanded_area"] == pytest.approx(trials[0]["over_sanded_area"] * 1e6)
        assert s.mean == c["mean"]
    page = report.html.read_text("utf-8")
    assert "Sanding to the surface per condition" in page
    assert "curved / to surface" in page


def _stroke(st: Any, seconds: float) -> None:
    op = ScriptedOperator(trigger=1.0, trigger_noise=0.0, pause_chance=0.0, finish_share=0.0)
    for _ in range(round(seconds * st.dt**-1)):
        st.step(DeviceInput(*op.act(st), st.t))


def test_to_surface_takes_down_filler_wider_than_the_pad_and_stops_beside_narrower() -> None:
    # What the docs say of the to-surface mode: it takes down a patch that reaches beyond the
    # band the pad sweeps, without over-sanding; beside a patch narrower than the pad the flat
    # pad presses the bare surface as hard, and the mode stops when that is at the tolerance.
    p = _quick()
    wide = FlatPart(0.25, 0.12)
    e = filled_excess(0.25, 0.12, [Strip(0.0, 0.0, length=0.16, width=0.11, height=20e-6)], 1e-3)
    left = {}
    for mode in (Mode.SURFACE, Mode.FORCE):
        st = SandingStation(
            wide, sander=p.sander, preston=p.preston, mode=mode, targets=TriggerScale(7e-6, 18.5),
            profile=p.operator, grid=1e-3, excess=e, tolerance=3e-6,
        )  # fmt: skip
        _stroke(st, 12.0)
        band = swept_band(st.x, st.y, st.travel, p.sander.pad_radius)
        left[mode] = residual_metrics(e, st.depth, tolerance=3e-6, band=band)
    assert left[Mode.SURFACE].residual_rms < 1.5e-6
    assert left[Mode.SURFACE].over_sanded_area == 0.0
    assert left[Mode.FORCE].over_sanded_area > 0.5 * left[Mode.FORCE].band_area
    part = FlatPart(0.25, 0.06)
    thin = filled_excess(0.25, 0.06, [Strip(0.0, 0.0, length=0.16, width=0.02, height=20e-6)], 1e-3)
    narrow = SandingStation(
        part, sander=p.sander, preston=p.preston, mode=Mode.SURFACE,
        targets=TriggerScale(7e-6, 18.5), profile=p.operator, grid=1e-3, excess=thin,
        tolerance=3e-6,
    )  # fmt: skip
    cells = filler_cells(narrow)
    _stroke(narrow, 8.0)
    after_8 = filler_left(narrow, cells)
    _stroke(narrow, 8.0)
    assert after_8 > 0.5
    assert filler_left(narrow, cells) == pytest.approx(after_8, abs=0.02)
    assert narrow.remaining is not None
    assert narrow.remaining.min() >= -3e-6 - 1e-12  # stopped at the tolerance beside it
