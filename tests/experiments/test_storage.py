"""SQLite storage: WAL, one transaction per trial, nothing half-written, CSV export."""

from __future__ import annotations

import csv
import dataclasses
import json
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from teleosand.experiments.storage import DepthMap, Response, Storage, StorageError, TrialRecord
from teleosand.teleop.station import FRAME_FIELDS

from .helpers import consented, quick_protocol, run_trial


def _record(position: int = 0, frames: int = 5) -> TrialRecord:
    rng = np.random.default_rng(position)
    rows = [
        (
            k / 60,
            0.01 * k,
            0.0,
            0.1,
            0.0,
            18.5,
            18.5,
            0.9,
            0.5 if k % 2 else float("nan"),
            float("nan"),
            "flat" if k else "",
            bool(k % 2),
            0.1,
            "constant-force",
        )
        for k in range(frames)
    ]
    return TrialRecord(
        "trial",
        position,
        position,
        "flat",
        "force",
        True,
        "flat",
        {"a": [1, 2]},
        1.0,
        2.0,
        frames / 60,
        "time",
        rows,
        DepthMap(rng.random((7, 11)) * 1e-5, -0.005, -0.003, 1e-3),
    )


def test_wal_and_schema(tmp_path: Path) -> None:
    with Storage(tmp_path / "x.sqlite") as db:
        assert db.journal_mode == "wal"
    raw = sqlite3.connect(tmp_path / "x.sqlite")
    tables = {r[0] for r in raw.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert {"participants", "trials", "samples", "responses", "comments", "protocols"} <= tables
    raw.close()
    Storage(tmp_path / "x.sqlite").close()  # reopening an existing database works


def test_not_a_database(tmp_path: Path) -> None:
    bad = tmp_path / "bad.sqlite"
    bad.write_bytes(b"this is not sqlite" * 100)
    with pytest.raises(StorageError, match="SQLite"):
        Storage(bad)


def test_trial_round_trip(tmp_path: Path) -> None:
    protocol = quick_protocol()
    db = Storage(tmp_path / "x.sqlite")
    p = db.create_participant(protocol)
    rec = _record(frames=9)
    tid = db.save_trial(p.id, rec)
    (t,) = db.trials(p.id)
    assert (t.id, t.kind, t.position, t.method, t.frames, t.settings) == (
        tid,
        "trial",
        0,
        "force",
        9,
        {"a": [1, 2]},
    )
    dm = db.depth_map(tid)
    np.testing.assert_array_equal(dm.depth, rec.depth.depth)  # float64, losslessly compressed
    assert (dm.x0, dm.y0, dm.spacing) == (-0.005, -0.003, 1e-3)
    s = db.samples(tid)
    assert list(s) == list(FRAME_FIELDS)
    np.testing.assert_array_equal(s["x"], [r[1] for r in rec.frames])
    assert np.isnan(s["stick"][0])
    assert s["stick"][1] == 0.5
    assert s["stationary"].tolist() == [bool(k % 2) for k in range(9)]
    assert s["contact_case"][0] == ""
    assert s["contact_case"][1] == "flat"


def test_a_trial_is_stored_once(tmp_path: Path) -> None:
    db = Storage(tmp_path / "x.sqlite")
    p = db.create_participant(quick_protocol())
    db.save_trial(p.id, _record())
    with pytest.raises(StorageError, match="not yet stored"):
        db.save_trial(p.id, _record())
    assert len(db.trials()) == 1


def test_a_failed_save_leaves_nothing(tmp_path: Path) -> None:
    """The trial row, its samples and its depth map are one transaction."""
    db = Storage(tmp_path / "x.sqlite")
    p = db.create_participant(quick_protocol())
    db.save_trial(p.id, _record(0))
    bad = _record(1)
    rows = list(bad.frames)
    rows[3] = (*rows[3][:5], object(), *rows[3][6:])  # sqlite cannot bind this: fails mid-way
    with pytest.raises(sqlite3.Error):
        db.save_trial(p.id, dataclasses.replace(bad, frames=rows))
    assert [t.position for t in db.trials()] == [0]
    raw = sqlite3.connect(tmp_path / "x.sqlite")
    assert raw.execute("SELECT COUNT(*) FROM samples").fetchone()[0] == 5  # trial 0's only
    raw.close()
    db.save_trial(p.id, _record(1))  # and the connection is usable again


def test_committed_data_is_visible_to_another_connection(tmp_path: Path) -> None:
    writer = Storage(tmp_path / "x.sqlite")
    reader = Storage(tmp_path / "x.sqlite")
    p = writer.create_participant(quick_protocol())
    writer.save_trial(p.id, _record())
    assert len(reader.trials()) == 1  # committed, not buffered


def test_export_csv(tmp_path: Path) -> None:
    protocol = quick_protocol(practice=None)
    db, s = consented(tmp_path / "x.sqlite", protocol)
    run_trial(s)
    files = db.export_csv(tmp_path / "csv")
    names = {f.relative_to(tmp_path / "csv").as_posix() for f in files}
    assert {
        "participants.csv",
        "trials.csv",
        "samples.csv",
        "responses.csv",
        "comments.csv",
    } <= names
    (trial,) = db.trials()
    assert f"depth/trial-{trial.id}.csv" in names
    with (tmp_path / "csv" / "samples.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == trial.frames
    assert set(rows[0]) >= {
        "trial_id",
        "t",
        "x",
        "vx",
        "force",
        "trigger",
        "contact_case",
        "stationary",
    }
    with (tmp_path / "csv" / "trials.csv").open() as fh:
        t = next(csv.DictReader(fh))
    assert json.loads(t["settings"])["part"]["name"] == trial.part
    with (tmp_path / "csv" / f"depth/trial-{trial.id}.csv").open() as fh:
        grid = list(csv.reader(fh))
    dm = db.depth_map(trial.id)
    assert len(grid) == dm.depth.shape[0] + 1
    assert len(grid[0]) == dm.depth.shape[1] + 1
    assert float(grid[1 + dm.depth.shape[0] // 2][1 + 250]) == pytest.approx(
        dm.depth[dm.depth.shape[0] // 2, 250] * 1e6, rel=1e-5
    )


def test_questionnaire_is_written_at_once(tmp_path: Path) -> None:
    db = Storage(tmp_path / "x.sqlite")
    p = db.create_participant(quick_protocol())
    r = [Response("flat", "better-result", "In test A", 5, 7, "depth", 0, 2)]
    db.save_questionnaire(p.id, r, "fine")
    with pytest.raises(StorageError, match="answered once"):
        db.save_questionnaire(p.id, r, "again")
    assert [x for _, x in db.responses()] == r
    assert db.comments() == [(p.id, "fine")]
    assert db.participants()[0].completed_at is not None
