"""Experiment data in SQLite (the standard library's), in WAL mode.

Tables: ``protocols`` (each protocol used, as JSON, by fingerprint), ``participants``
(resume token, number, order of trials, consent and completion times), ``trials``
(condition, order, settings, end, the final depth map as a compressed blob), ``samples`` (the
time series of every trial, one row per frame, whose columns are the teleoperation loop's log:
:attr:`teleosand.teleop.TeleopLog.COLUMNS` - stick, trigger, position, velocity, curvature,
force, reason, contact case, stationary flag ...), ``responses`` (the Likert answers) and
``comments``; ``attempts`` (every start of a trial and how it ended: saved, abandoned,
aborted) and ``withdrawals`` (only the numbers of withdrawn participants, whose data are
deleted).

Schema versions. The ``samples`` table is made from the log's columns, so a change to them is a
new :data:`SCHEMA_VERSION`; a database of an earlier version is migrated when it is opened
(version 1, the station's own 14 columns, gains the loop's: ``mode_depth`` from the trial's
method, the robot command and the force measured equal to the motion and the force command -
the virtual sander followed both exactly - and no curvature). Version 1 also recorded a
protocol's parts in the old vocabulary (``constant-curvature``, ``variable-curvature``, a
``curvature`` list); they are rewritten as the part tables of today and the fingerprints
computed again, so that a participant of an old session resumes under the same protocol.
Before migrating, a copy of the file is kept beside it (``NAME.schema1.sqlite``), and the
migration checks that every sample row arrived. Version 2 gains, as version 3, the
participant's ``label`` (the ID the experimenter gives, unique) and the ``attempts`` and
``withdrawals`` tables; nothing stored changes (copy kept as ``NAME.schema2.sqlite``).
Version 4 lets a trial's method be ``surface`` (the controller's to-surface mode); SQLite
cannot change a table's CHECK, so ``trials`` is built again with every row copied and
counted, the foreign keys of ``samples`` and ``attempts`` checked against it before the
change is committed (copy kept as ``NAME.schema3.sqlite``).

Durability. A trial is written - its row, its samples and its depth map - in one transaction
when it ends, committed with ``synchronous = FULL``; a trial in progress lives only in
memory. A crash, a killed server or a closed tab therefore loses at most the trial in
progress, and never leaves half a trial: everything committed before stays, and the
session resumes at the first step not recorded (:mod:`teleosand.experiments.session`). WAL
lets analysis read while a server writes.

Examples
--------
>>> import tempfile, pathlib
>>> with Storage(pathlib.Path(tempfile.mkdtemp()) / "x.sqlite") as db:
...     db.journal_mode
'wal'
"""

from __future__ import annotations

import csv
import datetime
import io
import json
import math
import secrets
import sqlite3
import threading
import time
import zlib
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_type_hints

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidParameterError, ParticipantIdTakenError, SessionError, StorageError
from ..parts import VariableCurvaturePart
from ..teleop.loop import Frame, TeleopLog
from .protocol import Condition, Protocol, fingerprint_of

__all__ = [
    "COLUMNS",
    "SCHEMA_VERSION",
    "Attempt",
    "DepthMap",
    "ParticipantRecord",
    "Response",
    "Storage",
    "StorageError",
    "StoredTrial",
    "TrialRecord",
]

SCHEMA_VERSION = 4

#: The columns of ``samples`` after ``trial_id`` and ``k``: the loop's log.
COLUMNS = TeleopLog.COLUMNS
_KIND: dict[str, type] = {c: get_type_hints(Frame)[c] for c in COLUMNS}
# NaN, which SQLite does not have, is stored as NULL: only the real columns may hold it.
_SQL_TYPE = {float: "REAL", bool: "INTEGER NOT NULL", int: "INTEGER NOT NULL", str: "TEXT NOT NULL"}


def _samples_table(name: str) -> str:
    columns = "".join(f"    {c} {_SQL_TYPE[_KIND[c]]},\n" for c in COLUMNS)
    return (
        f"CREATE TABLE {name} (\n"
        "    trial_id INTEGER NOT NULL REFERENCES trials(id),\n"
        "    k INTEGER NOT NULL,\n"
        f"{columns}"
        "    PRIMARY KEY (trial_id, k)\n"
        ") WITHOUT ROWID"
    )


# Version 1's samples (the station's frames), as the version-2 columns.
_FROM_V1 = {
    "t": "s.t",
    "stick": "s.stick",
    "target_x": "s.target_x",
    "trigger": "s.trigger",
    "mode_depth": "CASE tr.method WHEN 'depth' THEN 1 ELSE 0 END",
    "command_vx": "s.vx",
    "command_vy": "s.vy",
    "x": "s.x",
    "y": "s.y",
    "vx": "s.vx",
    "vy": "s.vy",
    "k1": "NULL",
    "k2": "NULL",
    "force_command": "s.force",
    "force_requested": "s.force_requested",
    "force_measured": "s.force",
    "reason": "s.reason",
    "contact_case": "s.contact_case",
    "stationary": "s.stationary",
    "stationary_p": "s.stationary_p",
    "faults": "0",
}

# One participant ID per person (NULLs, participants without one, are not compared).
_LABEL_INDEX = "CREATE UNIQUE INDEX participants_label ON participants(label)"

#: The trials table, one row a trial; built again by the version 4 migration.
_TRIALS_TABLE = """
CREATE TABLE IF NOT EXISTS trials (
    id INTEGER PRIMARY KEY,
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    kind TEXT NOT NULL CHECK (kind IN ('practice', 'trial')),
    position INTEGER NOT NULL,
    condition_index INTEGER,
    part TEXT NOT NULL,
    method TEXT NOT NULL CHECK (method IN ('force', 'depth', 'surface')),
    show_oversanded INTEGER NOT NULL,
    comparison TEXT NOT NULL,
    settings TEXT NOT NULL,
    started_at REAL NOT NULL,
    ended_at REAL NOT NULL,
    duration REAL NOT NULL,
    end_reason TEXT NOT NULL,
    frames INTEGER NOT NULL,
    grid_x0 REAL NOT NULL,
    grid_y0 REAL NOT NULL,
    grid_spacing REAL NOT NULL,
    depth BLOB NOT NULL,
    UNIQUE (participant_id, kind, position)
)
"""

_SCHEMA = (
    """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS protocols (
    id INTEGER PRIMARY KEY,
    fingerprint TEXT NOT NULL UNIQUE,
    name TEXT NOT NULL,
    settings TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS participants (
    id INTEGER PRIMARY KEY,
    token TEXT NOT NULL UNIQUE,
    number INTEGER NOT NULL UNIQUE,
    protocol_id INTEGER NOT NULL REFERENCES protocols(id),
    trial_order TEXT NOT NULL,
    simulated INTEGER NOT NULL DEFAULT 0,
    created_at REAL NOT NULL,
    consented_at REAL,
    declined_at REAL,
    completed_at REAL,
    label TEXT
);
CREATE TABLE IF NOT EXISTS withdrawals (
    number INTEGER PRIMARY KEY,
    withdrawn_at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS attempts (
    id INTEGER PRIMARY KEY,
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    kind TEXT NOT NULL,
    position INTEGER NOT NULL,
    started_at REAL NOT NULL,
    ended_at REAL NOT NULL,
    outcome TEXT NOT NULL,
    trial_id INTEGER REFERENCES trials(id)
);
"""
    + _TRIALS_TABLE
    + """;
CREATE TABLE IF NOT EXISTS responses (
    id INTEGER PRIMARY KEY,
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    comparison TEXT NOT NULL,
    statement_id TEXT NOT NULL,
    statement TEXT NOT NULL,
    value INTEGER NOT NULL,
    scale_points INTEGER NOT NULL,
    test_a_method TEXT NOT NULL,
    test_a_position INTEGER NOT NULL,
    test_b_position INTEGER NOT NULL,
    answered_at REAL NOT NULL,
    UNIQUE (participant_id, comparison, statement_id)
);
CREATE TABLE IF NOT EXISTS comments (
    participant_id INTEGER PRIMARY KEY REFERENCES participants(id),
    text TEXT NOT NULL,
    answered_at REAL NOT NULL
);
"""
)


@dataclass(frozen=True, slots=True)
class ParticipantRecord:
    """A participant's row."""

    id: int
    token: str
    number: int
    protocol_id: int
    protocol_fingerprint: str
    order: tuple[int, ...]
    simulated: bool
    created_at: float
    consented_at: float | None
    declined_at: float | None
    completed_at: float | None
    label: str | None = None

    @property
    def status(self) -> str:
        """Where the participant is, in the words the experimenter reads everywhere:
        ``"declined"``, ``"complete"``, ``"not started"`` (no consent yet) or
        ``"in progress"``."""
        if self.declined_at is not None:
            return "declined"
        if self.completed_at is not None:
            return "complete"
        if self.consented_at is None:
            return "not started"
        return "in progress"


@dataclass(frozen=True, slots=True)
class Attempt:
    """One start of a trial and how it ended: ``saved``, ``not-saved`` (the database
    refused it; kept elsewhere), ``abandoned`` (the page went away), ``aborted`` (by the
    experimenter)."""

    participant_id: int
    kind: str
    position: int
    started_at: float
    ended_at: float
    outcome: str
    trial_id: int | None = None


@dataclass(frozen=True, slots=True)
class DepthMap:
    """A trial's final depth map: ``depth[i, j]`` (m) at ``(x0 + j h, y0 + i h)``."""

    depth: NDArray[np.float64]
    x0: float
    y0: float
    spacing: float

    @property
    def x(self) -> NDArray[np.float64]:
        """Grid x coordinates, m."""
        return self.x0 + self.spacing * np.arange(self.depth.shape[1], dtype=np.float64)

    @property
    def y(self) -> NDArray[np.float64]:
        """Grid y coordinates, m."""
        return self.y0 + self.spacing * np.arange(self.depth.shape[0], dtype=np.float64)

    @property
    def centreline(self) -> NDArray[np.float64]:
        """Depth along y = 0 (the nearest row), m."""
        return np.asarray(self.depth[int(np.argmin(np.abs(self.y)))])


@dataclass(frozen=True, slots=True)
class TrialFields:
    """What a trial was: its place in the session, its condition, settings and timing."""

    kind: str
    position: int
    condition_index: int | None
    part: str
    method: str
    show_oversanded: bool
    comparison: str
    settings: dict[str, Any] = field(repr=False)
    started_at: float
    ended_at: float
    duration: float
    end_reason: str


@dataclass(frozen=True, slots=True)
class TrialRecord(TrialFields):
    """A finished trial, as the session hands it to :meth:`Storage.save_trial`."""

    frames: Sequence[tuple[Any, ...]]
    depth: DepthMap


@dataclass(frozen=True, slots=True)
class StoredTrial(TrialFields):
    """A trial's row, without its samples and depth map (see :meth:`Storage.samples`)."""

    id: int
    participant_id: int
    frames: int


@dataclass(frozen=True, slots=True)
class Response:
    """One Likert answer: ``value`` 1 (disagree) .. ``scale_points`` (agree) about test A."""

    comparison: str
    statement_id: str
    statement: str
    value: int
    scale_points: int
    test_a_method: str
    test_a_position: int
    test_b_position: int


def _pack(depth: NDArray[np.float64]) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(depth, dtype=np.float64), allow_pickle=False)
    return zlib.compress(buf.getvalue(), 6)


def _unpack(blob: bytes) -> NDArray[np.float64]:
    return np.asarray(np.load(io.BytesIO(zlib.decompress(blob)), allow_pickle=False))


#: Version 1's part kinds, and the curvature fields their ``curvature`` list held.
_V1_PART_KINDS = {
    "flat": ("flat", ()),
    "constant-curvature": ("constant", ("kx", "ky")),
    "variable-curvature": ("variable", ("kx_left", "ky_left", "kx_right", "ky_right")),
}


def _protocol_record_from_v1(record: dict[str, Any]) -> dict[str, Any]:
    """A version-1 protocol record with its parts as today's part tables (SI values)."""
    parts = {}
    for name, spec in record.get("parts", {}).items():
        if "curvature" not in spec:  # already today's shape
            parts[name] = spec
            continue
        spec = dict(spec)
        kind, keys = _V1_PART_KINDS[spec.pop("kind")]
        values = [float(v) for v in spec.pop("curvature")]
        if kind == "variable" and not values:  # version 1 left the part's defaults implicit
            default = VariableCurvaturePart(float(spec["length"]), float(spec["width"]))
            values = [float(getattr(default, k)) for k in keys]
        extra = {"axis_angle": 0.0} if kind == "constant" else {}
        parts[name] = {**spec, "kind": kind, **dict(zip(keys, values, strict=True)), **extra}
    return {**record, "parts": parts}


def _same(value: Any) -> Any:
    return value


def _int_tuple(text: str) -> tuple[int, ...]:
    return tuple(int(i) for i in json.loads(text))


def _converted(row: tuple[Any, ...], fields: tuple[Callable[[Any], Any], ...]) -> list[Any]:
    """A row's values, each through its field's converter (one row mapper for every record)."""
    return [convert(value) for convert, value in zip(fields, row, strict=True)]


def _withdraw_from_copy(path: Path, number: int) -> None:
    """Delete participant ``number`` from a copy of an older schema, and overwrite the freed
    pages: every schema keys ``participants`` by number and links the rest by
    ``participant_id`` (``samples`` through ``trials``)."""
    db = sqlite3.connect(str(path), isolation_level=None)
    try:
        db.execute("PRAGMA secure_delete = ON")
        row = db.execute("SELECT id FROM participants WHERE number = ?", (number,)).fetchone()
        if row is None:
            return
        tables = [r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")]
        linked = [
            t
            for t in tables
            if t != "participants"
            and "participant_id" in [c[1] for c in db.execute(f"PRAGMA table_info({t})")]
        ]
        db.execute("BEGIN IMMEDIATE")
        if "samples" in tables:
            db.execute(
                "DELETE FROM samples WHERE trial_id IN"
                " (SELECT id FROM trials WHERE participant_id = ?)",
                row,
            )
        for table in sorted(linked, key=lambda t: t == "trials"):  # trials after what cites them
            db.execute(f"DELETE FROM {table} WHERE participant_id = ?", row)
        db.execute("DELETE FROM participants WHERE id = ?", row)
        db.execute("COMMIT")
        db.execute("VACUUM")
    finally:
        db.close()


class Storage:
    """An experiment database; safe to share between threads (one lock per connection).

    Parameters
    ----------
    path : str or Path
        The SQLite file; created with the schema if missing.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._lock = threading.RLock()
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise StorageError("database", str(self.path), f"a writable folder ({err})") from None
        try:
            self._db = sqlite3.connect(
                str(self.path), timeout=30.0, isolation_level=None, check_same_thread=False
            )
            self._db.execute("PRAGMA journal_mode = WAL")
            self._db.execute("PRAGMA synchronous = FULL")
            self._db.execute("PRAGMA foreign_keys = ON")
            # A withdrawn person's data must leave the file, not only its tables.
            self._db.execute("PRAGMA secure_delete = ON")
            self._backup_before_migrating()
            # Off while the schema is made or migrated: a table built again (version 4) is
            # dropped and renamed under its children's keys, which are checked before commit.
            self._db.execute("PRAGMA foreign_keys = OFF")
            with self._transaction():
                # Statement by statement: executescript() would commit the open transaction.
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        self._db.execute(statement)
                row = self._db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
                if row is None:
                    self._db.execute(_samples_table("samples"))
                    self._db.execute(_LABEL_INDEX)
                    self._db.execute(
                        "INSERT INTO meta VALUES ('schema', ?)", (str(SCHEMA_VERSION),)
                    )
                elif row[0] in ("1", "2", "3"):
                    if row[0] == "1":
                        self._migrate_from_v1()
                    if row[0] in ("1", "2"):
                        self._migrate_from_v2()
                    self._migrate_from_v3()
                elif row[0] != str(SCHEMA_VERSION):
                    raise StorageError("schema", row[0], f"version {SCHEMA_VERSION} or earlier")
                info = self._db.execute("PRAGMA table_info(samples)").fetchall()
                if tuple(r[1] for r in info) != ("trial_id", "k", *COLUMNS):
                    raise StorageError(
                        "samples", f"columns {[r[1] for r in info]}", f"the columns {COLUMNS}"
                    )
            self._db.execute("PRAGMA foreign_keys = ON")
        except sqlite3.DatabaseError as err:
            raise StorageError("database", str(self.path), f"an SQLite file ({err})") from None

    def _stored_version(self) -> str | None:
        has_meta = self._db.execute(
            "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'meta'"
        ).fetchone()
        if has_meta is None:
            return None
        row = self._db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
        return None if row is None else str(row[0])

    def _backup_before_migrating(self) -> None:
        """Copy a database of an older schema beside it before anything changes it."""
        version = self._stored_version()
        if version is None or version == str(SCHEMA_VERSION) or not version.isdigit():
            return
        copy = self.path.with_name(f"{self.path.stem}.schema{version}{self.path.suffix}")
        if copy.exists():  # an earlier attempt kept it already: keep that first copy
            return
        target = sqlite3.connect(str(copy))
        try:
            self._db.backup(target)
        finally:
            target.close()

    def _migrate_from_v1(self) -> None:
        """Version 1 to 2, inside the opening transaction: ``samples`` rebuilt with the loop's
        columns, the protocols' parts in today's vocabulary (see the module's description)."""
        db = self._db
        (before,) = db.execute("SELECT COUNT(*) FROM samples").fetchone()
        db.execute(_samples_table("samples_v2"))
        db.execute(
            f"INSERT INTO samples_v2 (trial_id, k, {', '.join(COLUMNS)})"
            f" SELECT s.trial_id, s.k, {', '.join(_FROM_V1[c] for c in COLUMNS)}"
            " FROM samples s JOIN trials tr ON tr.id = s.trial_id"
        )
        (after,) = db.execute("SELECT COUNT(*) FROM samples_v2").fetchone()
        if after != before:  # raising rolls the whole migration back
            raise StorageError(
                "samples", f"{after} of {before} rows migrated", "every row of every trial"
            )
        db.execute("DROP TABLE samples")
        db.execute("ALTER TABLE samples_v2 RENAME TO samples")
        for pid, settings in db.execute("SELECT id, settings FROM protocols").fetchall():
            record = _protocol_record_from_v1(json.loads(settings))
            db.execute(
                "UPDATE protocols SET settings = ?, fingerprint = ? WHERE id = ?",
                (json.dumps(record, sort_keys=True), fingerprint_of(record), pid),
            )

    def _migrate_from_v2(self) -> None:
        """Version 2 to 3, inside the opening transaction: the participant's label (the ID
        the experimenter gives), the withdrawn numbers and the trial attempts are new tables
        and a new column; nothing stored changes."""
        db = self._db
        columns = [r[1] for r in db.execute("PRAGMA table_info(participants)").fetchall()]
        if "label" not in columns:  # CREATE TABLE IF NOT EXISTS kept version 2's columns
            db.execute("ALTER TABLE participants ADD COLUMN label TEXT")
            db.execute(_LABEL_INDEX)
        db.execute("UPDATE meta SET value = ? WHERE key = 'schema'", (str(SCHEMA_VERSION),))

    def _migrate_from_v3(self) -> None:
        """Version 3 to 4, inside the opening transaction (foreign keys off): ``trials``
        built again so that its method may be ``surface``, every row copied and counted."""
        db = self._db
        (sql,) = db.execute(
            "SELECT sql FROM sqlite_master WHERE type = 'table' AND name = 'trials'"
        ).fetchone()
        if "'surface'" not in sql:
            (before,) = db.execute("SELECT COUNT(*) FROM trials").fetchone()
            db.execute(_TRIALS_TABLE.replace("trials (", "trials_v4 (", 1))
            columns = [r[1] for r in db.execute("PRAGMA table_info(trials)").fetchall()]
            listed = ", ".join(columns)
            db.execute(f"INSERT INTO trials_v4 ({listed}) SELECT {listed} FROM trials")
            (after,) = db.execute("SELECT COUNT(*) FROM trials_v4").fetchone()
            if after != before:  # raising rolls the whole migration back
                raise StorageError("trials", f"{after} of {before} rows migrated", "every trial")
            db.execute("DROP TABLE trials")
            db.execute("ALTER TABLE trials_v4 RENAME TO trials")
            broken = db.execute("PRAGMA foreign_key_check").fetchall()
            if broken:
                raise StorageError(
                    "trials", f"{len(broken)} rows whose trial is gone", "every key kept"
                )
        db.execute("UPDATE meta SET value = ? WHERE key = 'schema'", (str(SCHEMA_VERSION),))

    def close(self) -> None:
        """Close the connection (committed data is already on disk)."""
        with self._lock:
            self._db.close()

    def __enter__(self) -> Storage:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def journal_mode(self) -> str:
        """The journal mode, ``"wal"``."""
        with self._lock:
            return str(self._db.execute("PRAGMA journal_mode").fetchone()[0])

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        """One write transaction: everything in it is committed together, or nothing."""
        with self._lock:
            try:
                self._db.execute("BEGIN IMMEDIATE")
                try:
                    yield self._db
                    self._db.execute("COMMIT")
                except BaseException:
                    if self._db.in_transaction:  # SQLite may have rolled back already
                        self._db.execute("ROLLBACK")
                    raise
            except sqlite3.OperationalError as err:  # a full disk, a read-only file, ...
                raise StorageError(
                    "database", str(self.path), f"a file that takes the write ({err})"
                ) from None

    def _query(self, sql: str, args: Sequence[Any] = ()) -> list[tuple[Any, ...]]:
        with self._lock:
            return list(self._db.execute(sql, tuple(args)).fetchall())

    # -- the experimenter's key ----------------------------------------------------------

    def experimenter_key(self, *, new: bool = False) -> str:
        """The secret of the experimenter's page for this database, made at its first use.

        It is kept in the ``meta`` table, so that a restarted server accepts the page that
        is still open (no export holds it); ``new=True`` replaces it, and the old link stops
        working.

        Parameters
        ----------
        new : bool
            Make a fresh key even if one is kept.

        Returns
        -------
        str
            32 URL-safe characters.
        """
        with self._transaction() as db:
            row = db.execute("SELECT value FROM meta WHERE key = 'experimenter_key'").fetchone()
            if row is not None and not new:
                return str(row[0])
            key = secrets.token_urlsafe(24)
            db.execute(
                "INSERT OR REPLACE INTO meta (key, value) VALUES ('experimenter_key', ?)", (key,)
            )
            return key

    # -- protocols and participants ------------------------------------------------------

    def register_protocol(self, protocol: Protocol) -> int:
        """The id of ``protocol``'s row, inserted if new (by fingerprint)."""
        fp = protocol.fingerprint
        with self._transaction() as db:
            row = db.execute("SELECT id FROM protocols WHERE fingerprint = ?", (fp,)).fetchone()
            if row is not None:
                return int(row[0])
            cur = db.execute(
                "INSERT INTO protocols (fingerprint, name, settings) VALUES (?, ?, ?)",
                (fp, protocol.name, json.dumps(protocol.to_dict(), sort_keys=True)),
            )
            return int(cur.lastrowid or 0)

    def protocol_settings(self, protocol_id: int) -> dict[str, Any]:
        """The protocol as stored (:meth:`Protocol.to_dict`)."""
        rows = self._query("SELECT settings FROM protocols WHERE id = ?", (protocol_id,))
        if not rows:
            raise InvalidParameterError("protocol_id", protocol_id, "a stored protocol")
        return dict(json.loads(rows[0][0]))

    def create_participant(
        self,
        protocol: Protocol,
        *,
        simulated: bool = False,
        now: float | None = None,
        label: str | None = None,
    ) -> ParticipantRecord:
        """A new participant with the next number, a fresh resume token and their order.

        ``label`` is the participant ID the experimenter gives (unique when given). A
        withdrawn participant's number is never given again, so the numbers - and the
        balanced orders they fix - stay as they were assigned.
        """
        pid = self.register_protocol(protocol)
        token = secrets.token_urlsafe(12)
        try:
            with self._transaction() as db:
                number = 1 + int(
                    db.execute(
                        "SELECT MAX(COALESCE((SELECT MAX(number) FROM participants), 0),"
                        " COALESCE((SELECT MAX(number) FROM withdrawals), 0))"
                    ).fetchone()[0]
                )
                order = protocol.order_for(number)
                db.execute(
                    "INSERT INTO participants (token, number, protocol_id, trial_order,"
                    " simulated, created_at, label) VALUES (?, ?, ?, ?, ?, ?, ?)",
                    (
                        token,
                        number,
                        pid,
                        json.dumps(list(order)),
                        int(simulated),
                        time.time() if now is None else now,
                        label,
                    ),
                )
        except sqlite3.IntegrityError:
            raise ParticipantIdTakenError(str(label)) from None
        record = self.participant(token)
        assert record is not None
        return record

    _PARTICIPANT = (
        "SELECT p.id, p.token, p.number, p.protocol_id, r.fingerprint, p.trial_order,"
        " p.simulated, p.created_at, p.consented_at, p.declined_at, p.completed_at, p.label"
        " FROM participants p JOIN protocols r ON r.id = p.protocol_id"
    )

    # How each selected column becomes the record's field (None stays None where nullable).
    _PARTICIPANT_FIELDS = (
        int,
        str,
        int,
        int,
        str,
        _int_tuple,
        bool,
        float,
        _same,
        _same,
        _same,
        _same,
    )

    @classmethod
    def _participant(cls, row: tuple[Any, ...]) -> ParticipantRecord:
        return ParticipantRecord(*_converted(row, cls._PARTICIPANT_FIELDS))

    def participant(self, token: str) -> ParticipantRecord | None:
        """The participant with resume ``token``, or None."""
        rows = self._query(self._PARTICIPANT + " WHERE p.token = ?", (token,))
        return self._participant(rows[0]) if rows else None

    def participants(self) -> list[ParticipantRecord]:
        """Every participant, by number."""
        return [self._participant(r) for r in self._query(self._PARTICIPANT + " ORDER BY number")]

    def participant_by_number(self, number: int) -> ParticipantRecord | None:
        """The participant with ``number``, or None."""
        rows = self._query(self._PARTICIPANT + " WHERE p.number = ?", (int(number),))
        return self._participant(rows[0]) if rows else None

    def withdrawn_numbers(self) -> list[int]:
        """The numbers of withdrawn participants (nothing else of them is kept)."""
        return [int(r[0]) for r in self._query("SELECT number FROM withdrawals ORDER BY number")]

    def withdraw(self, number: int, now: float | None = None) -> int:
        """Delete everything of participant ``number`` - trials, samples, answers, comment,
        attempts, the row itself - in one transaction; only the number stays, as withdrawn.
        Returns how many trials were deleted."""
        with self._transaction() as db:
            row = db.execute("SELECT id FROM participants WHERE number = ?", (number,)).fetchone()
            if row is None:
                raise SessionError("participant", number, "the number of a stored participant")
            (pid,) = row
            (trials,) = db.execute(
                "SELECT COUNT(*) FROM trials WHERE participant_id = ?", (pid,)
            ).fetchone()
            db.execute("DELETE FROM attempts WHERE participant_id = ?", (pid,))
            db.execute(
                "DELETE FROM samples WHERE trial_id IN"
                " (SELECT id FROM trials WHERE participant_id = ?)",
                (pid,),
            )
            for table in ("trials", "responses", "comments"):
                db.execute(f"DELETE FROM {table} WHERE participant_id = ?", (pid,))
            db.execute("DELETE FROM participants WHERE id = ?", (pid,))
            db.execute(
                "INSERT INTO withdrawals (number, withdrawn_at) VALUES (?, ?)",
                (number, time.time() if now is None else now),
            )
        with self._lock:
            # The log still holds the pages as they were before the deletion.
            self._db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        for copy in self.migration_copies():
            _withdraw_from_copy(copy, number)
        return int(trials)

    def migration_copies(self) -> list[Path]:
        """The copies of this file kept before a migration (``NAME.schemaN.sqlite``)."""
        return sorted(self.path.parent.glob(f"{self.path.stem}.schema*{self.path.suffix}"))

    def record_attempt(self, attempt: Attempt) -> None:
        """Log one start of a trial and how it ended."""
        with self._transaction() as db:
            db.execute(
                "INSERT INTO attempts (participant_id, kind, position, started_at, ended_at,"
                " outcome, trial_id) VALUES (?, ?, ?, ?, ?, ?, ?)",
                (
                    attempt.participant_id,
                    attempt.kind,
                    attempt.position,
                    attempt.started_at,
                    attempt.ended_at,
                    attempt.outcome,
                    attempt.trial_id,
                ),
            )

    def attempts(self, participant_id: int | None = None) -> list[Attempt]:
        """The logged trial attempts (of one participant), in the order they ended."""
        where, args = (
            ("", ()) if participant_id is None else (" WHERE participant_id = ?", (participant_id,))
        )
        rows = self._query(
            "SELECT participant_id, kind, position, started_at, ended_at, outcome, trial_id"
            " FROM attempts" + where + " ORDER BY id",
            args,
        )
        return [Attempt(*r) for r in rows]

    def record_consent(self, participant_id: int, agree: bool, now: float | None = None) -> None:
        """Record consent given (or declined) now."""
        column = "consented_at" if agree else "declined_at"
        with self._transaction() as db:
            db.execute(
                f"UPDATE participants SET {column} = ? WHERE id = ?",
                (time.time() if now is None else now, participant_id),
            )

    # -- trials --------------------------------------------------------------------------

    def save_trial(self, participant_id: int, trial: TrialRecord) -> int:
        """Write a finished trial - row, samples, depth map - in one transaction.

        Raises
        ------
        SessionError
            If that trial of the participant is already stored (nothing is overwritten).
        """
        frames = trial.frames
        width = len(COLUMNS)
        if any(len(f) != width for f in frames):
            raise InvalidParameterError("frames", len(frames), f"rows of {width} values")
        d = trial.depth
        try:
            with self._transaction() as db:
                cur = db.execute(
                    "INSERT INTO trials (participant_id, kind, position, condition_index, part,"
                    " method, show_oversanded, comparison, settings, started_at, ended_at,"
                    " duration, end_reason, frames, grid_x0, grid_y0, grid_spacing, depth)"
                    " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (
                        participant_id,
                        trial.kind,
                        trial.position,
                        trial.condition_index,
                        trial.part,
                        trial.method,
                        int(trial.show_oversanded),
                        trial.comparison,
                        json.dumps(trial.settings, sort_keys=True),
                        trial.started_at,
                        trial.ended_at,
                        trial.duration,
                        trial.end_reason,
                        len(frames),
                        d.x0,
                        d.y0,
                        d.spacing,
                        _pack(d.depth),
                    ),
                )
                trial_id = int(cur.lastrowid or 0)
                db.executemany(
                    f"INSERT INTO samples (trial_id, k, {', '.join(COLUMNS)})"
                    f" VALUES (?, ?, {', '.join('?' * width)})",
                    ((trial_id, k, *_sql_row(f)) for k, f in enumerate(frames)),
                )
        except sqlite3.IntegrityError as err:
            raise SessionError(
                "trial", f"{trial.kind} {trial.position}", f"not yet stored ({err})"
            ) from None
        return trial_id

    _TRIAL = (
        "SELECT kind, position, condition_index, part, method, show_oversanded, comparison,"
        " settings, started_at, ended_at, duration, end_reason, id, participant_id, frames"
        " FROM trials"
    )

    _TRIAL_FIELDS = (
        str, int, _same, str, str, bool, str, json.loads, float, float, float, str, int, int, int
    )  # fmt: skip

    @classmethod
    def _trial(cls, row: tuple[Any, ...]) -> StoredTrial:
        return StoredTrial(*_converted(row, cls._TRIAL_FIELDS))

    def trials(self, participant_id: int | None = None) -> list[StoredTrial]:
        """The stored trials (of one participant), by participant, kind and position."""
        where, args = (
            ("", ()) if participant_id is None else (" WHERE participant_id = ?", (participant_id,))
        )
        rows = self._query(self._TRIAL + where + " ORDER BY participant_id, kind, position", args)
        return [self._trial(r) for r in rows]

    def depth_map(self, trial_id: int) -> DepthMap:
        """A trial's final depth map."""
        rows = self._query(
            "SELECT grid_x0, grid_y0, grid_spacing, depth FROM trials WHERE id = ?", (trial_id,)
        )
        if not rows:
            raise InvalidParameterError("trial_id", trial_id, "a stored trial")
        x0, y0, h, blob = rows[0]
        return DepthMap(_unpack(blob), float(x0), float(y0), float(h))

    def samples(self, trial_id: int) -> dict[str, NDArray[Any]]:
        """A trial's time series: one array per column of :data:`COLUMNS`.

        Real columns are float arrays with NaN where nothing was recorded, flags boolean,
        counts integer, and the reason and contact case text.
        """
        rows = self._query(
            f"SELECT {', '.join(COLUMNS)} FROM samples WHERE trial_id = ? ORDER BY k",
            (trial_id,),
        )
        cols = list(zip(*rows, strict=True)) if rows else [() for _ in COLUMNS]
        out: dict[str, NDArray[Any]] = {}
        for name, col in zip(COLUMNS, cols, strict=True):
            kind = _KIND[name]
            if kind is float:
                out[name] = np.array([math.nan if v is None else v for v in col], dtype=np.float64)
            elif kind is bool:
                out[name] = np.array(col, dtype=bool)
            elif kind is int:
                out[name] = np.array(col, dtype=np.int64)
            else:
                out[name] = np.array(col, dtype=str)
        return out

    # -- questionnaire -------------------------------------------------------------------

    def save_questionnaire(
        self,
        participant_id: int,
        responses: Sequence[Response],
        comment: str,
        now: float | None = None,
    ) -> None:
        """Write the answers and the comment, and mark the participant complete, at once."""
        when = time.time() if now is None else now
        try:
            with self._transaction() as db:
                db.executemany(
                    "INSERT INTO responses (participant_id, comparison, statement_id, statement,"
                    " value, scale_points, test_a_method, test_a_position, test_b_position,"
                    " answered_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    [
                        (
                            participant_id,
                            r.comparison,
                            r.statement_id,
                            r.statement,
                            r.value,
                            r.scale_points,
                            r.test_a_method,
                            r.test_a_position,
                            r.test_b_position,
                            when,
                        )
                        for r in responses
                    ],
                )
                db.execute(
                    "INSERT INTO comments (participant_id, text, answered_at) VALUES (?, ?, ?)",
                    (participant_id, comment, when),
                )
                db.execute(
                    "UPDATE participants SET completed_at = ? WHERE id = ?", (when, participant_id)
                )
        except sqlite3.IntegrityError as err:
            raise SessionError("questionnaire", participant_id, f"answered once ({err})") from None

    def responses(self, participant_id: int | None = None) -> list[tuple[int, Response]]:
        """``(participant_id, response)`` pairs."""
        where, args = (
            ("", ()) if participant_id is None else (" WHERE participant_id = ?", (participant_id,))
        )
        rows = self._query(
            "SELECT participant_id, comparison, statement_id, statement, value, scale_points,"
            " test_a_method, test_a_position, test_b_position FROM responses"
            + where
            + " ORDER BY participant_id, id",
            args,
        )
        return [(int(r[0]), Response(*r[1:])) for r in rows]

    def comments(self) -> list[tuple[int, str]]:
        """``(participant_id, comment)`` pairs, non-empty comments only."""
        rows = self._query(
            "SELECT participant_id, text FROM comments WHERE text != '' ORDER BY participant_id"
        )
        return [(int(a), str(b)) for a, b in rows]

    # -- export --------------------------------------------------------------------------

    def export_csv(self, folder: str | Path) -> list[Path]:
        """Write every table as CSV into ``folder``, and each depth map as ``depth/trial-N.csv``.

        As a person opens it: every row names its participant (``participant``, the number,
        and ``participant_id``, the experimenter's ID) and, for trials and samples, the trial
        and its condition; times of day are ISO 8601 in UTC; resume tokens are never
        written. Depth maps are in micrometres with x (mm) across the first row and y (mm)
        down the first column; everything else is in the database's SI units (``t`` in a
        sample is the trial's simulated time, s). A participant's ``trial_order`` (condition
        numbers) has its conditions by name beside it, in ``trial_order_names``.
        """
        out = Path(folder)
        (out / "depth").mkdir(parents=True, exist_ok=True)
        written = []
        who = "p.number AS participant, p.label AS participant_id"
        condition = (
            "tr.kind, tr.position + 1 AS test, tr.part, tr.method, tr.show_oversanded,"
            " tr.comparison"
        )
        tables = {
            "participants": f"SELECT {who}, r.name AS protocol, p.trial_order,"
            " p.protocol_id AS trial_order_names, p.simulated,"
            " p.created_at, p.consented_at, p.declined_at, p.completed_at"
            " FROM participants p JOIN protocols r ON r.id = p.protocol_id ORDER BY p.number",
            "trials": f"SELECT tr.id AS trial_id, {who}, {condition}, tr.condition_index,"
            " tr.started_at, tr.ended_at, tr.duration, tr.end_reason, tr.frames, tr.grid_x0,"
            " tr.grid_y0, tr.grid_spacing, tr.settings"
            " FROM trials tr JOIN participants p ON p.id = tr.participant_id"
            " ORDER BY p.number, tr.kind, tr.position",
            "samples": f"SELECT {who}, s.trial_id, {condition}, s.k,"
            f" {', '.join('s.' + c for c in COLUMNS)}"
            " FROM samples s JOIN trials tr ON tr.id = s.trial_id"
            " JOIN participants p ON p.id = tr.participant_id"
            " ORDER BY p.number, tr.kind, tr.position, s.k",
            "attempts": f"SELECT {who}, a.kind, a.position + 1 AS test, a.started_at,"
            " a.ended_at, a.outcome, a.trial_id"
            " FROM attempts a JOIN participants p ON p.id = a.participant_id"
            " ORDER BY p.number, a.id",
            "responses": f"SELECT {who}, x.comparison, x.statement_id, x.statement, x.value,"
            " x.scale_points, x.test_a_method, x.test_a_position + 1 AS test_a,"
            " x.test_b_position + 1 AS test_b, x.answered_at"
            " FROM responses x JOIN participants p ON p.id = x.participant_id"
            " ORDER BY p.number, x.id",
            "comments": f"SELECT {who}, c.text, c.answered_at"
            " FROM comments c JOIN participants p ON p.id = c.participant_id ORDER BY p.number",
            "withdrawals": "SELECT number AS participant, withdrawn_at FROM withdrawals"
            " ORDER BY number",
        }
        with self._lock:
            labels = {
                int(pid): [Condition(**c).label for c in json.loads(text)["conditions"]]
                for pid, text in self._db.execute("SELECT id, settings FROM protocols")
            }
            for name, sql in tables.items():
                cur = self._db.execute(sql)
                head = [c[0] for c in cur.description]
                times = [k for k, c in enumerate(head) if c.endswith("_at")]
                # The order's condition numbers, and beside them the conditions by name.
                named = head.index("trial_order_names") if name == "participants" else None
                path = out / f"{name}.csv"
                with path.open("w", newline="", encoding="utf-8") as fh:
                    w = csv.writer(fh)
                    w.writerow(head)
                    for row in cur:
                        values = list(row)
                        for k in times:
                            values[k] = _iso(values[k])
                        if named is not None:
                            order = json.loads(values[named - 1])
                            values[named] = "; ".join(labels[values[named]][i] for i in order)
                        w.writerow(values)
                written.append(path)
        for trial in self.trials():
            dm = self.depth_map(trial.id)
            path = out / "depth" / f"trial-{trial.id}.csv"
            with path.open("w", newline="", encoding="utf-8") as fh:
                w = csv.writer(fh)
                w.writerow(["y_mm \\ x_mm", *(f"{v * 1e3:.4f}" for v in dm.x)])
                for yv, row in zip(dm.y, dm.depth, strict=True):
                    w.writerow([f"{yv * 1e3:.4f}", *(f"{v * 1e6:.6g}" for v in row)])
            written.append(path)
        return written


def _iso(epoch: float | None) -> str:
    """A stored time (s since 1970) as ISO 8601 in UTC, to the millisecond; '' if none."""
    if epoch is None:
        return ""
    when = datetime.datetime.fromtimestamp(float(epoch), tz=datetime.UTC)
    return when.isoformat(timespec="milliseconds")


def _sql_row(frame: tuple[Any, ...]) -> tuple[Any, ...]:
    """A frame's values for SQLite: NaN as NULL, flags as 0/1, NumPy scalars as Python's.

    Anything else is passed on as it is, for SQLite to refuse.
    """
    out = []
    for name, v in zip(COLUMNS, frame, strict=True):
        kind = _KIND[name]
        if isinstance(v, np.generic):
            v = v.item()
        if kind is float and isinstance(v, float) and math.isnan(v):
            v = None
        elif kind is bool and isinstance(v, bool | int):
            v = int(bool(v))
        out.append(v)
    return tuple(out)
