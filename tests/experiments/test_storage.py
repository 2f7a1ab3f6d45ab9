"""SQLite storage: WAL, one transaction per trial, nothing half-written, CSV export."""

from __future__ import annotations

import csv
import dataclasses
import json
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from teleosand.errors import SessionError
from teleosand.experiments.storage import DepthMap, Response, Storage, StorageError, TrialRecord
from teleosand.teleop.loop import Frame, TeleopLog

from .helpers import consented, quick_protocol, run_trial


def _record(position: int = 0, frames: int = 5) -> TrialRecord:
    rng = np.random.default_rng(position)
    rows = [
        Frame(
            t=k / 60,
            stick=0.5 if k % 2 else float("nan"),
            target_x=float("nan"),
            trigger=0.9,
            mode_depth=0.0,
            command_vx=0.1,
            command_vy=0.0,
            x=0.01 * k,
            y=0.0,
            vx=0.1,
            vy=0.0,
            k1=0.0,
            k2=0.0,
            force_command=18.5,
            force_requested=18.5,
            force_measured=18.5,
            reason="constant-force",
            contact_case="flat" if k else "",
            stationary=bool(k % 2),
            stationary_p=0.1,
            faults=0,
        ).row()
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


def test_the_experimenter_key_is_kept_until_replaced(tmp_path: Path) -> None:
    db = tmp_path / "x.sqlite"
    with Storage(db) as store:
        first = store.experimenter_key()
        assert len(first) == 32
    with Storage(db) as store:  # a restart
        assert store.experimenter_key() == first
        fresh = store.experimenter_key(new=True)
        assert fresh != first
        assert store.experimenter_key() == fresh
        out = store.export_csv(tmp_path / "export")
    assert not any(fresh in Path(f).read_text() for f in out if Path(f).is_file())
    with Storage(tmp_path / "other.sqlite") as store:
        assert store.experimenter_key() != fresh


def test_the_export_names_the_conditions_of_each_order(tmp_path: Path) -> None:
    protocol = quick_protocol()
    with Storage(tmp_path / "x.sqlite") as store:
        people = [store.create_participant(protocol, label=f"P-{n}") for n in range(3)]
        store.export_csv(tmp_path / "csv")
    with (tmp_path / "csv" / "participants.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    for p, row in zip(people, rows, strict=True):
        assert json.loads(row["trial_order"]) == list(p.order)  # the numbers stay
        names = row["trial_order_names"].split("; ")
        assert len(names) == len(p.order)
        for i, name in zip(p.order, names, strict=True):
            c = protocol.conditions[i]
            assert name.startswith(f"{c.part} / ")
            assert ("force" in name) == (c.method == "force")
            assert ("over-sanding hidden" in name) == (not c.show_oversanded)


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
    assert list(s) == list(TeleopLog.COLUMNS)
    np.testing.assert_array_equal(s["x"], [0.01 * k for k in range(9)])
    assert np.isnan(s["stick"][0])
    assert s["stick"][1] == 0.5
    assert s["stationary"].tolist() == [bool(k % 2) for k in range(9)]
    assert s["contact_case"][0] == ""
    assert s["contact_case"][1] == "flat"


def test_a_trial_is_stored_once(tmp_path: Path) -> None:
    db = Storage(tmp_path / "x.sqlite")
    p = db.create_participant(quick_protocol())
    db.save_trial(p.id, _record())
    with pytest.raises(SessionError, match="not yet stored"):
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
        "force_command",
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
    with pytest.raises(SessionError, match="answered once"):
        db.save_questionnaire(p.id, r, "again")
    assert [x for _, x in db.responses()] == r
    assert db.comments() == [(p.id, "fine")]
    assert db.participants()[0].completed_at is not None


def _columns(path: Path, table: str = "samples") -> tuple[str, ...]:
    raw = sqlite3.connect(path)
    try:
        return tuple(r[1] for r in raw.execute(f"PRAGMA table_info({table})"))
    finally:
        raw.close()


def test_the_samples_table_is_the_loops_log(tmp_path: Path) -> None:
    """One schema: the stored columns are TeleopLog.COLUMNS, whatever wrote the rows."""
    from teleosand.experiments.storage import COLUMNS, SCHEMA_VERSION

    protocol = quick_protocol(practice=None)
    db, s = consented(tmp_path / "x.sqlite", protocol)
    trial_id = run_trial(s)
    assert COLUMNS is TeleopLog.COLUMNS
    assert _columns(tmp_path / "x.sqlite") == ("trial_id", "k", *TeleopLog.COLUMNS)
    assert tuple(db.samples(trial_id)) == TeleopLog.COLUMNS
    raw = sqlite3.connect(tmp_path / "x.sqlite")
    (version,) = raw.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
    raw.close()
    assert version == str(SCHEMA_VERSION) == "4"
    # The version-2 columns, written out: a change to the log's columns is a new schema
    # version with its migration (storage._FROM_V1 shows how), not a silent change.
    assert TeleopLog.COLUMNS == (
        "t", "stick", "target_x", "trigger", "mode_depth", "command_vx", "command_vy", "x",
        "y", "vx", "vy", "k1", "k2", "force_command", "force_requested", "force_measured",
        "reason", "contact_case", "stationary", "stationary_p", "faults",
    )  # fmt: skip


_V1_SAMPLES = """
CREATE TABLE samples (
    trial_id INTEGER NOT NULL REFERENCES trials(id),
    k INTEGER NOT NULL,
    t REAL NOT NULL,
    x REAL NOT NULL,
    y REAL NOT NULL,
    vx REAL NOT NULL,
    vy REAL NOT NULL,
    force REAL NOT NULL,
    force_requested REAL NOT NULL,
    trigger REAL NOT NULL,
    stick REAL,
    target_x REAL,
    contact_case TEXT NOT NULL,
    stationary INTEGER NOT NULL,
    stationary_p REAL NOT NULL,
    reason TEXT NOT NULL,
    PRIMARY KEY (trial_id, k)
) WITHOUT ROWID
"""


def _as_version_1(path: Path) -> dict[int, list[tuple[object, ...]]]:
    """Rewrite a database's samples as version 1 stored them; the v1 rows by trial."""
    raw = sqlite3.connect(path)
    rows = raw.execute(
        "SELECT trial_id, k, t, x, y, vx, vy, force_command, force_requested, trigger, stick,"
        " target_x, contact_case, stationary, stationary_p, reason FROM samples"
        " ORDER BY trial_id, k"
    ).fetchall()
    raw.execute("DROP TABLE samples")
    raw.execute(_V1_SAMPLES)
    raw.executemany(f"INSERT INTO samples VALUES ({', '.join('?' * 16)})", rows)
    raw.execute("UPDATE meta SET value = '1' WHERE key = 'schema'")
    raw.commit()
    raw.close()
    out: dict[int, list[tuple[object, ...]]] = {}
    for r in rows:
        out.setdefault(int(r[0]), []).append(r)
    return out


def test_a_version_1_database_is_migrated_and_stays_readable(tmp_path: Path) -> None:
    from teleosand.experiments.analysis import trial_metrics
    from teleosand.experiments.report import write_report

    path = tmp_path / "x.sqlite"
    protocol = quick_protocol(practice=None)
    db, s = consented(path, protocol)
    for _ in range(4):
        run_trial(s)
    before = trial_metrics(db)
    db.close()
    v1 = _as_version_1(path)
    assert _columns(path)[7] == "force"  # a version-1 file now
    with Storage(path) as db:
        assert _columns(path) == ("trial_id", "k", *TeleopLog.COLUMNS)
        for trial in db.trials():
            s = db.samples(trial.id)
            old = v1[trial.id]
            np.testing.assert_array_equal(s["x"], [r[3] for r in old])
            np.testing.assert_array_equal(s["force_command"], [r[7] for r in old])
            np.testing.assert_array_equal(s["force_measured"], s["force_command"])
            np.testing.assert_array_equal(s["command_vx"], s["vx"])
            assert set(s["mode_depth"].tolist()) == {float(trial.method == "depth")}
            assert np.isnan(s["k1"]).all()
            assert s["faults"].tolist() == [0] * trial.frames
            assert s["reason"].tolist() == [r[15] for r in old]
            assert s["stationary"].tolist() == [bool(r[13]) for r in old]
        assert trial_metrics(db) == before  # the depth maps were not touched
        report = write_report(db, tmp_path / "report")
        assert report.html.is_file()
        files = db.export_csv(tmp_path / "csv")
    assert tmp_path / "csv" / "samples.csv" in files
    with Storage(path) as db:  # opened again: version 2 now, nothing to migrate
        assert len(db.trials()) == 4


def test_unknown_versions_and_foreign_sample_tables_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "x.sqlite"
    Storage(path).close()
    raw = sqlite3.connect(path)
    raw.execute("UPDATE meta SET value = '5' WHERE key = 'schema'")
    raw.commit()
    raw.close()
    with pytest.raises(StorageError, match="schema"):
        Storage(path)
    other = tmp_path / "y.sqlite"
    Storage(other).close()
    raw = sqlite3.connect(other)
    raw.execute("ALTER TABLE samples ADD COLUMN extra REAL")
    raw.commit()
    raw.close()
    with pytest.raises(StorageError, match="samples"):
        Storage(other)


def test_the_database_folder_is_created(tmp_path: Path) -> None:
    path = tmp_path / "out" / "deeper" / "experiment.sqlite"
    with Storage(path) as db:
        assert db.journal_mode == "wal"
    assert path.is_file()


def _schema(path: Path) -> str:
    raw = sqlite3.connect(path)
    try:
        return str(raw.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()[0])
    finally:
        raw.close()


#: The built-in protocols' records and fingerprints as version 1 of teleosand stored them
#: (written by that version's own Protocol.to_dict).
_SCHEMA1_PROTOCOLS = json.loads(
    (Path(__file__).parent / "data" / "protocols-schema1.json").read_text(encoding="utf-8")
)


def test_a_participant_of_a_version_1_database_resumes_under_the_same_protocol(
    tmp_path: Path,
) -> None:
    from teleosand.experiments.protocol import Slide, load_builtin_protocol
    from teleosand.experiments.session import ParticipantSession

    path = tmp_path / "lab.sqlite"
    today = load_builtin_protocol("ch7-virtual")  # ch7 as it was: 250 mm parts, no overhang
    parts = {
        k: dataclasses.replace(v, part=dataclasses.replace(v.part, length=0.25), max_overhang=0.0)
        for k, v in today.parts.items()
    }
    old = _SCHEMA1_PROTOCOLS["ch7-virtual"]
    slides = tuple(Slide(**d) for d in old["settings"]["slides"])  # and its text as it was
    protocol = dataclasses.replace(today, parts=parts, slides=slides)
    db, s = consented(path, protocol)
    token = s.token
    db.close()
    _as_version_1(path)
    assert old["fingerprint"] != protocol.fingerprint  # the vocabulary of parts changed
    raw = sqlite3.connect(path)  # the protocol as version 1 recorded it
    raw.execute(
        "UPDATE protocols SET settings = ?, fingerprint = ?",
        (json.dumps(old["settings"], sort_keys=True), old["fingerprint"]),
    )
    raw.commit()
    raw.close()
    with Storage(path) as db:
        (fp,) = db._query("SELECT fingerprint FROM protocols")[0]
        assert fp == protocol.fingerprint
        resumed = ParticipantSession.resume(db, protocol, token)  # refused before migrating
        assert resumed.token == token
        assert resumed.phase != "done"
    copy = tmp_path / "lab.schema1.sqlite"  # the file as it was, kept beside it
    (kept,) = (
        sqlite3.connect(copy).execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
    )
    assert kept == "1"


def test_a_migration_that_loses_sample_rows_is_refused_and_changes_nothing(
    tmp_path: Path,
) -> None:
    path = tmp_path / "x.sqlite"
    db, s = consented(path, quick_protocol(practice=None))
    run_trial(s)
    db.close()
    _as_version_1(path)
    raw = sqlite3.connect(path)  # a sample row of a trial that is not there (no foreign keys)
    raw.execute("INSERT INTO samples (trial_id, k, t, x, y, vx, vy, force, force_requested,"
                " trigger, contact_case, stationary, stationary_p, reason)"
                " VALUES (999, 0, 0, 0, 0, 0, 0, 0, 0, 0, '', 0, 0, 'hover')")  # fmt: skip
    raw.commit()
    raw.close()
    with pytest.raises(StorageError, match="rows migrated"):
        Storage(path)
    (version,) = (
        sqlite3.connect(path).execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
    )
    assert version == "1"  # rolled back: still the old file, still readable by the old version


def test_a_version_2_database_gains_labels_attempts_and_withdrawals(tmp_path: Path) -> None:
    path = tmp_path / "lab.sqlite"
    protocol = quick_protocol(practice=None)
    db, s = consented(path, protocol)
    run_trial(s)
    db.close()
    raw = sqlite3.connect(path)  # as version 2 wrote it: no label, attempts, withdrawals
    raw.execute("DELETE FROM attempts")
    for table in ("attempts", "withdrawals"):
        raw.execute(f"DROP TABLE {table}")
    raw.execute("DROP INDEX IF EXISTS participants_label")
    raw.execute("ALTER TABLE participants DROP COLUMN label")
    raw.execute("UPDATE meta SET value = '2' WHERE key = 'schema'")
    raw.commit()
    raw.close()
    with Storage(path) as db:
        assert _schema(path) == "4"
        (who,) = db.participants()
        assert who.label is None
        assert len(db.trials()) == 1
        assert db.attempts() == []
        p2 = db.create_participant(protocol, label="P-02")
        assert (p2.number, p2.label) == (2, "P-02")
    assert _schema(tmp_path / "lab.schema2.sqlite") == "2"  # the copy kept before


def test_a_withdrawn_participant_leaves_only_their_number(tmp_path: Path) -> None:
    protocol = quick_protocol(practice=None)
    db, s = consented(tmp_path / "x.sqlite", protocol)
    run_trial(s)
    other = db.create_participant(protocol, label="stays")
    assert db.withdraw(s.number) == 1
    assert [p.number for p in db.participants()] == [other.number]
    assert db.trials() == []
    assert db.attempts() == []
    raw = sqlite3.connect(tmp_path / "x.sqlite")
    assert raw.execute("SELECT COUNT(*) FROM samples").fetchone() == (0,)
    assert db.withdrawn_numbers() == [1]
    assert db.create_participant(protocol).number == 3  # 1 is not given again
    with pytest.raises(SessionError):
        db.create_participant(protocol, label="stays")


def _file_bytes(path: Path) -> bytes:
    """The database file and its write-ahead log, as they lie on disk."""
    wal = path.with_name(path.name + "-wal")
    return path.read_bytes() + (wal.read_bytes() if wal.exists() else b"")


def test_a_withdrawn_participants_words_are_gone_from_the_file_itself(tmp_path: Path) -> None:
    path = tmp_path / "x.sqlite"
    protocol = quick_protocol(practice=None)
    db, s = consented(path, protocol)
    run_trial(s)
    words = "my-private-remark-7c1f"
    db.save_questionnaire(s.record.id, [], words)
    assert words.encode() in _file_bytes(path)
    db.withdraw(s.number)
    # SQLite only unlinks deleted rows: without overwriting, the text stays in free pages.
    assert words.encode() not in _file_bytes(path)
    db.close()
    assert words.encode() not in path.read_bytes()


def test_withdrawal_also_reaches_the_copies_kept_before_a_migration(tmp_path: Path) -> None:
    path = tmp_path / "lab.sqlite"
    protocol = quick_protocol(practice=None)
    db, s = consented(path, protocol)
    run_trial(s)
    words = "remark-kept-in-the-copy-93ab"
    db.save_questionnaire(s.record.id, [], words)
    stays = db.create_participant(protocol, label="stays")
    db.close()
    raw = sqlite3.connect(path)  # as version 2 wrote it
    for table in ("attempts", "withdrawals"):
        raw.execute(f"DROP TABLE {table}")
    raw.execute("DROP INDEX IF EXISTS participants_label")
    raw.execute("ALTER TABLE participants DROP COLUMN label")
    raw.execute("UPDATE meta SET value = '2' WHERE key = 'schema'")
    raw.commit()
    raw.close()
    with Storage(path) as db:
        copy = tmp_path / "lab.schema2.sqlite"
        assert words.encode() in copy.read_bytes()
        assert db.withdraw(s.number) == 1
    assert words.encode() not in copy.read_bytes()
    assert words.encode() not in _file_bytes(path)
    kept = sqlite3.connect(copy)
    assert kept.execute("SELECT number FROM participants").fetchall() == [(stays.number,)]
    assert kept.execute("SELECT COUNT(*) FROM trials").fetchone() == (0,)


def _as_version_3(path: Path) -> None:
    """Rewrite a database as version 3 wrote it: a trial's method force or depth only."""
    raw = sqlite3.connect(path)
    (sql,) = raw.execute("SELECT sql FROM sqlite_master WHERE name = 'trials'").fetchone()
    old = sql.replace("'force', 'depth', 'surface'", "'force', 'depth'")
    assert old != sql
    raw.execute("PRAGMA foreign_keys = OFF")
    raw.execute(old.replace("trials (", "trials_v3 (", 1))
    raw.execute("INSERT INTO trials_v3 SELECT * FROM trials")
    raw.execute("DROP TABLE trials")
    raw.execute("ALTER TABLE trials_v3 RENAME TO trials")
    raw.execute("UPDATE meta SET value = '3' WHERE key = 'schema'")
    raw.commit()
    raw.close()


def test_a_version_3_database_takes_surface_trials_after_its_migration(tmp_path: Path) -> None:
    """A laboratory's file from before the to-surface method: opened, its trials and samples
    are all still there, a copy of it is kept, and a surface trial can then be stored."""
    path = tmp_path / "lab.sqlite"
    protocol = quick_protocol(practice=None)
    db, s = consented(path, protocol)
    first = run_trial(s)
    depth_before = db.depth_map(first).depth.copy()
    samples_before = db.samples(first)
    db.close()
    _as_version_3(path)
    raw = sqlite3.connect(path)
    with pytest.raises(sqlite3.IntegrityError, match="CHECK"):  # what version 3 refused
        raw.execute("UPDATE trials SET method = 'surface'")
    raw.close()
    with Storage(path) as db:
        assert _schema(path) == "4"
        (trial,) = db.trials()
        np.testing.assert_array_equal(db.depth_map(first).depth, depth_before)
        for name, column in samples_before.items():
            np.testing.assert_array_equal(db.samples(first)[name], column)
        assert db.attempts()[0].trial_id == first  # the children's keys still resolve
        record = dataclasses.replace(_record(position=1), method="surface")
        assert db.save_trial(trial.participant_id, record) > first
        assert [t.method for t in db.trials()] == [trial.method, "surface"]
    assert _schema(tmp_path / "lab.schema3.sqlite") == "3"  # the copy kept before
