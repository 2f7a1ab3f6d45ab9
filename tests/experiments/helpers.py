"""Shared builders for the experiment tests: short protocols and a stored session."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from teleosand.experiments.protocol import Protocol, load_builtin_protocol
from teleosand.experiments.session import ParticipantSession
from teleosand.experiments.storage import Storage


def quick_protocol(
    trial: float = 0.25, practice: float | None = 0.15, **changes: object
) -> Protocol:
    """The default protocol with trials of ``trial`` s (and a practice, unless None)."""
    base = load_builtin_protocol()
    return dataclasses.replace(
        base,
        trial_duration=trial,
        practice_duration=practice or base.practice_duration,
        practice=base.practice if practice is not None else None,
        **changes,  # type: ignore[arg-type]
    )


def run_trial(session: ParticipantSession, stick: float = 0.8, trigger: float = 0.9) -> int:
    """Start the introduced trial, drive it to its end with a constant input, commit it."""
    session.advance()
    while not session.trial_over:
        session.set_input(stick, None, trigger)
        session.tick()
    return session.commit_trial()


def consented(db_path: Path, protocol: Protocol) -> tuple[Storage, ParticipantSession]:
    """A new participant past consent and the instruction slides."""
    db = Storage(db_path)
    s = ParticipantSession.start(db, protocol)
    s.consent(True)
    while s.phase == "slide":
        s.advance()
    return db, s
