"""Analysis and report: every thesis figure from a database of scripted participants."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from teleosand.cli import main
from teleosand.experiments.analysis import (
    centre_section,
    depth_metrics,
    likert_summaries,
    paired_tests,
    trial_metrics,
)
from teleosand.experiments.participants import run_simulated_participants
from teleosand.experiments.report import write_report
from teleosand.experiments.storage import DepthMap, Response, Storage

from .helpers import quick_protocol

FIGURES = {
    "rms-centre",  # Figs 5.3, 6.4, 7.3
    "rms-whole",  # Fig. 5.4
    "minmax-centre",  # Fig. 7.4
    "profiles",
    "likert-better-result",  # Figs 5.5, 6.5, 7.5
    "likert-more-precise",  # Fig. 6.6
    "likert-more-intuitive",  # Fig. 7.6
    "likert-preferred",  # Figs 6.7, 7.7
}


@pytest.fixture(scope="module")
def filled(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Four scripted participants, 4 s trials, through the real session code."""
    path = tmp_path_factory.mktemp("sim") / "x.sqlite"
    with Storage(path) as db:
        run_simulated_participants(db, quick_protocol(trial=4.0, practice=None), 4, seed=5)
    return path


def test_depth_metrics_against_hand_computed_profiles() -> None:
    h = 1e-3
    x = -0.1 + h * np.arange(201)
    ramp = 1e-6 * (1.0 + x / 0.1)  # 0 .. 2 um, linear: RMS about the mean = range / sqrt(12)
    m = depth_metrics(DepthMap(ramp[None, :], -0.1, 0.0, h), -0.0505, 0.0505)  # -50..50 mm
    # The trapezoidal rule integrates the squared deviation to O(h^2): 1e-4 here.
    assert m["rms_centre"] == pytest.approx(1e-6 / math.sqrt(12.0), rel=1e-3)
    assert m["rms_whole"] == pytest.approx(2e-6 / math.sqrt(12.0), rel=1e-3)
    assert m["minmax_centre"] == pytest.approx(1e-6, rel=1e-9)
    assert m["mean_centre"] == pytest.approx(1e-6, rel=1e-9)
    rows = np.vstack([ramp * 0.0, ramp, ramp * 5.0])  # the centreline is the row at y = 0
    assert depth_metrics(DepthMap(rows, -0.1, -h, h), -0.0505, 0.0505) == m


def test_the_centre_section_leaves_out_its_ends_where_the_parked_pad_dwells() -> None:
    h = 0.5e-3
    x = -0.125 + h * np.arange(501)
    line = np.full(x.size, 10e-6)
    line[np.isclose(np.abs(x), 0.068)] = 40e-6  # the edge of the pad parked at the end
    lo, hi = centre_section((-0.068, 0.068), (-0.0965, 0.0965), 0.0285)
    m = depth_metrics(DepthMap(line[None, :], -0.125, 0.0, h), lo, hi)
    assert m["minmax_centre"] == pytest.approx(0.0, abs=1e-15)
    assert m["rms_centre"] == pytest.approx(0.0, abs=1e-15)


def test_every_figure_and_the_report(filled: Path, tmp_path: Path) -> None:
    with Storage(filled) as db:
        report = write_report(db, tmp_path / "out")
    assert set(report.figures) == FIGURES
    for path in report.figures.values():
        assert path.stat().st_size > 10_000
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = report.html.read_text()
    for path in report.figures.values():
        assert f"src='{path.name}'" in text
    data = json.loads(report.json.read_text())  # strict JSON: NaN written as null
    assert data["participants"] == 4
    assert data["completed"] == 4
    assert len(data["trials"]) == 16
    assert {t["metric"] for t in data["paired_tests"]} == {
        "rms_centre",
        "rms_whole",
        "minmax_centre",
    }
    assert all(t["n"] == 4 for t in data["paired_tests"])
    assert len(data["likert"]) == 2 * 4


def test_metrics_and_paired_tests(filled: Path) -> None:
    with Storage(filled) as db:
        metrics = trial_metrics(db)
        assert len(metrics) == 16
        assert {(m.part, m.method) for m in metrics} == {
            (p, k) for p in ("flat", "variable") for k in ("force", "depth")
        }
        for m in metrics:
            assert 0.0 <= m.rms_centre <= m.minmax_centre
            assert m.mean_centre > 0.0
        tests = paired_tests(metrics)
    assert len(tests) == 2 * 3
    for t in tests:
        assert t.n == 4
        assert 0.0 < t.p_value <= 1.0  # an exact two-sided signed-rank p with 4 pairs
        assert t.change_percent == pytest.approx(100.0 * (t.mean_depth / t.mean_force - 1.0))
    with Storage(filled) as db:
        assert trial_metrics(db, include_simulated=False) == []  # every one was scripted


def test_likert_normalisation_puts_depth_control_as_test_a(tmp_path: Path) -> None:
    protocol = quick_protocol()
    with Storage(tmp_path / "x.sqlite") as db:
        a = db.create_participant(protocol)
        b = db.create_participant(protocol)
        db.save_questionnaire(a.id, [Response("flat", "preferred", "s", 6, 7, "depth", 0, 1)], "")
        db.save_questionnaire(b.id, [Response("flat", "preferred", "s", 6, 7, "force", 0, 1)], "")
        (s,) = likert_summaries(db)
    # A = depth answered 6 (agree); A = force answered 6, i.e. 2 with depth control as A.
    assert s.counts == (0, 1, 0, 0, 0, 1, 0)
    assert s.median == 4.0


def test_cli_simulate_analyze_export(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    proto = tmp_path / "p.toml"
    src = Path(__file__).resolve().parents[2] / "src/teleosand/experiments/protocols"
    text = (src / "ch7-virtual.toml").read_text()
    text = text.replace('trial_duration = "90s"', 'trial_duration = "1s"')
    text = text.replace('practice_duration = "60s"', 'practice_duration = "0.5s"')
    proto.write_text(text)
    db = tmp_path / "x.sqlite"
    assert main(["virtual", "--simulate", "2", "--db", str(db), "--protocol", str(proto)]) == 0
    assert main(["analyze", str(db), "--out", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    assert "8 trials analysed" in out
    assert "rms_centre" in out
    assert (tmp_path / "a" / "report.html").is_file()
    assert main(["export", str(db), "--out", str(tmp_path / "e")]) == 0
    assert (tmp_path / "e" / "samples.csv").is_file()
    assert main(["analyze", str(tmp_path / "none.sqlite")]) == 2
    assert main(["virtual", "--protocol", str(tmp_path / "missing.toml")]) == 2


def test_scripted_participants_judge_by_the_metrics_the_analysis_reports(tmp_path: Path) -> None:
    """ "Done" and the questionnaire's "better" come from the numbers of the stored trial."""
    from teleosand.experiments.participants import (
        ScriptedOperator,
        run_simulated_participant,
        trial_so_far,
    )
    from teleosand.experiments.session import ParticipantSession

    protocol = quick_protocol(trial=3.0, practice=None)
    with Storage(tmp_path / "x.sqlite") as db:
        s = ParticipantSession.start(db, protocol, simulated=True)
        s.consent(True)
        while s.phase == "slide":
            s.advance()
        s.advance()
        op = ScriptedOperator(seed=4)
        assert s.station is not None
        while not s.trial_over:
            s.set_input(*op.act(s.station))
            s.tick()
        so_far = trial_so_far(s)
        trial_id = s.commit_trial()
        (stored,) = [m for m in trial_metrics(db) if m.trial_id == trial_id]
        assert so_far["rms_centre"] == stored.rms_centre
        assert so_far["mean_centre"] == stored.mean_centre
        assert so_far["minmax_centre"] == stored.minmax_centre

    # An operator who is easily satisfied stops as soon as the reported mean says so.
    quick = ScriptedOperator(judgement=0.02, seed=1)
    with Storage(tmp_path / "y.sqlite") as db:
        run_simulated_participant(db, protocol, quick)
        goal = {name: spec.goal_depth for name, spec in protocol.parts.items()}
        for m, t in zip(trial_metrics(db), db.trials(), strict=True):
            assert t.end_reason == "finished"
            assert m.mean_centre >= 0.02 * goal[m.part]
            assert m.duration < protocol.trial_duration


def test_cli_virtual_writes_under_out_by_default(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    src = Path(__file__).resolve().parents[2] / "src/teleosand/experiments/protocols"
    text = (src / "ch7-virtual.toml").read_text()
    text = text.replace('trial_duration = "90s"', 'trial_duration = "0.2s"')
    text = text.replace('practice_duration = "60s"', 'practice_duration = "0.1s"')
    (tmp_path / "p.toml").write_text(text)
    monkeypatch.chdir(tmp_path)
    assert main(["virtual", "--simulate", "1", "--protocol", "p.toml"]) == 0
    assert "out/experiment.sqlite" in capsys.readouterr().out
    assert (tmp_path / "out" / "experiment.sqlite").is_file()
    assert not (tmp_path / "experiment.sqlite").exists()
