"""Participant sessions: the protocol's steps, resuming, and requests out of turn."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from teleosand.experiments.protocol import METHOD_LABELS
from teleosand.experiments.session import (
    ParticipantSession,
    SessionError,
    SlideStep,
    TrialStep,
)
from teleosand.experiments.storage import Storage

from .helpers import consented, quick_protocol, run_trial

ROOT = Path(__file__).resolve().parents[2]


def _where(s: ParticipantSession) -> tuple[str, str, int | None, str | None]:
    """Phase, kind (of slide or trial), trial number and the method the participant is told."""
    step = s.step
    if isinstance(step, SlideStep):
        return (s.phase, step.slide.kind, None, None)
    if isinstance(step, TrialStep):
        method = METHOD_LABELS[step.condition.method] if s.method_revealed else None
        return (s.phase, step.kind, step.position + 1, method)
    return (s.phase, "", None, None)


def _answers(s: ParticipantSession, value: int = 5) -> dict[tuple[str, str], int]:
    return {
        (c, st.id): value for c in s.comparisons() for st in s.protocol.questionnaire.statements
    }


def test_a_whole_session(tmp_path: Path) -> None:
    protocol = quick_protocol()
    db = Storage(tmp_path / "x.sqlite")
    s = ParticipantSession.start(db, protocol, clock=lambda: 100.0)
    assert (s.number, *_where(s)[:2]) == (1, "slide", "consent")
    s.consent(True)
    step = s.step
    assert isinstance(step, SlideStep)
    assert (step.slide.kind, step.slide.title, step.index, len(protocol.slides)) == (
        "instructions",
        "Your task",
        1,
        2,
    )
    s.advance()
    assert _where(s) == ("trial-intro", "practice", 1, "constant force")
    run_trial(s)
    for position in range(4):
        assert _where(s) == ("trial-intro", "trial", position + 1, None)
        assert s.trial_count == 4
        run_trial(s)
    assert s.phase == "questionnaire"
    assert len(s.comparisons()) == 2
    s.submit_questionnaire(_answers(s), "thanks")
    assert (s.phase, s.declined) == ("done", False)

    trials = db.trials()
    assert [(t.kind, t.position) for t in trials] == [("practice", 0)] + [
        ("trial", k) for k in range(4)
    ]
    order = s.record.order
    assert order == protocol.order_for(1)
    for t in trials[1:]:
        c = protocol.conditions[order[t.position]]
        assert (t.condition_index, t.part, t.method) == (order[t.position], c.part, c.method)
        assert t.duration == pytest.approx(protocol.trial_duration, abs=1e-9)
        assert t.frames == round(protocol.trial_duration * 60)
    responses = db.responses()
    assert len(responses) == 2 * 4
    for _, r in responses:
        a, b = s.comparisons()[r.comparison]
        assert (r.test_a_position, r.test_b_position) == (a, b)
        assert r.test_a_method == protocol.conditions[order[a]].method


def test_test_a_is_the_earlier_of_the_pair(tmp_path: Path) -> None:
    protocol = quick_protocol()
    db = Storage(tmp_path / "x.sqlite")
    for _ in range(6):
        s = ParticipantSession.start(db, protocol)
        pos = {ci: p for p, ci in enumerate(s.record.order)}
        for name, (a, b) in s.comparisons().items():
            f, d = protocol.comparisons()[name]
            assert (a, b) == tuple(sorted((pos[f], pos[d])))


def test_declining_consent_ends_the_session(tmp_path: Path) -> None:
    db = Storage(tmp_path / "x.sqlite")
    s = ParticipantSession.start(db, quick_protocol())
    s.consent(False)
    assert (s.phase, s.declined) == ("done", True)
    again = ParticipantSession.resume(db, quick_protocol(), s.token)
    assert (again.phase, again.declined) == ("done", True)
    assert db.trials() == []


def test_requests_out_of_turn_are_refused(tmp_path: Path) -> None:
    db = Storage(tmp_path / "x.sqlite")
    s = ParticipantSession.start(db, quick_protocol())
    for bad in (
        s.advance,
        lambda: s.set_input(0.0, None, 1.0),
        s.tick,
        s.finish,
        s.commit_trial,
        lambda: s.submit_questionnaire({}, ""),
    ):
        with pytest.raises(SessionError):
            bad()
    assert _where(s)[:2] == ("slide", "consent")  # nothing moved
    s.consent(True)
    with pytest.raises(SessionError):
        s.consent(True)  # the instructions are not a consent slide


def test_questionnaire_answers_are_checked(tmp_path: Path) -> None:
    protocol = quick_protocol(practice=None)
    db, s = consented(tmp_path / "x.sqlite", protocol)
    for _ in range(4):
        run_trial(s)
    full = _answers(s)
    missing = dict(list(full.items())[1:])
    extra = {**full, ("flat", "made-up"): 3}
    for bad in (
        missing,
        extra,
        {**full, next(iter(full)): 8},
        {**full, next(iter(full)): 0},
        {**full, next(iter(full)): True},
    ):
        with pytest.raises(SessionError):
            s.submit_questionnaire(bad, "")
    with pytest.raises(SessionError):
        s.submit_questionnaire(full, "x" * 10_001)
    assert db.responses() == []  # nothing of a refused questionnaire is stored
    s.submit_questionnaire(full, "")
    assert len(db.responses()) == 8


def test_finishing_early(tmp_path: Path) -> None:
    protocol = quick_protocol(trial=5.0, practice=None)
    db, s = consented(tmp_path / "x.sqlite", protocol)
    s.advance()
    for _ in range(10):
        s.set_input(1.0, None, 1.0)
        s.tick()
    s.finish()
    assert s.trial_over
    s.commit_trial()
    (t,) = db.trials()
    assert (t.end_reason, t.frames) == ("finished", 10)
    strict = quick_protocol(trial=5.0, practice=None, allow_early_finish=False)
    _, s2 = consented(tmp_path / "y.sqlite", strict)
    s2.advance()
    with pytest.raises(SessionError):
        s2.finish()


def test_an_abandoned_trial_is_run_again_and_earlier_ones_stay(tmp_path: Path) -> None:
    protocol = quick_protocol()
    db, s = consented(tmp_path / "x.sqlite", protocol)
    run_trial(s)  # practice
    first = run_trial(s)
    before = db.samples(first)["force_command"].copy()
    s.advance()
    for _ in range(5):
        s.set_input(1.0, None, 1.0)
        s.tick()
    s.abandon()  # the page closed mid-trial
    assert [t.position for t in db.trials() if t.kind == "trial"] == [0]
    again = ParticipantSession.resume(db, protocol, s.token)
    assert _where(again)[:3] == ("trial-intro", "trial", 2)
    run_trial(again)
    assert [t.position for t in db.trials() if t.kind == "trial"] == [0, 1]
    assert (db.samples(first)["force_command"] == before).all()


def test_a_practice_left_mid_way_resumes_at_its_introduction(tmp_path: Path) -> None:
    protocol = quick_protocol()
    db, s = consented(tmp_path / "x.sqlite", protocol)
    s.advance()  # the practice starts
    for _ in range(5):
        s.set_input(1.0, None, 1.0)
        s.tick()
    s.abandon()  # reloaded, reconnected or opened in a second tab
    again = ParticipantSession.resume(db, protocol, s.token)
    assert _where(again)[:2] == ("trial-intro", "practice")


@pytest.mark.parametrize("stage", ["new", "consented", "practised", "two", "answered"])
def test_resume_at_each_stage(tmp_path: Path, stage: str) -> None:
    protocol = quick_protocol()
    db = Storage(tmp_path / "x.sqlite")
    s = ParticipantSession.start(db, protocol)
    if stage != "new":
        s.consent(True)
        s.advance()
    if stage in ("practised", "two", "answered"):
        run_trial(s)
    if stage in ("two", "answered"):
        run_trial(s)
        run_trial(s)
    if stage == "answered":
        run_trial(s)
        run_trial(s)
        s.submit_questionnaire(_answers(s), "")
    r = ParticipantSession.resume(db, protocol, s.token)
    if stage == "consented":  # instruction slides are shown again until a trial is stored
        assert isinstance(r.step, SlideStep)
        assert (r.step.slide.kind, r.step.index) == ("instructions", 1)
    else:
        assert (r.index, r.step, _where(r)) == (s.index, s.step, _where(s))
    assert r.number == s.number
    assert r.record.order == s.record.order


def test_resume_refuses_unknown_tokens_and_other_protocols(tmp_path: Path) -> None:
    db = Storage(tmp_path / "x.sqlite")
    s = ParticipantSession.start(db, quick_protocol())
    with pytest.raises(SessionError, match="token"):
        ParticipantSession.resume(db, quick_protocol(), "no-such-token")
    with pytest.raises(SessionError, match="protocol"):
        ParticipantSession.resume(db, quick_protocol(trial=0.5), s.token)


_CRASHING_RUN = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {root!r})
    from tests.experiments.helpers import consented, quick_protocol, run_trial
    protocol = quick_protocol(trial={trial})
    db, s = consented(__import__("pathlib").Path({db!r}), protocol)
    run_trial(s)  # practice
    run_trial(s)  # trial 1
    s.advance()   # trial 2 starts...
    for _ in range(5):
        s.set_input(1.0, None, 1.0)
        s.tick()
    print(s.token, flush=True)
    __import__("time").sleep(60)  # ...and is in progress when the process is killed
    """
)


def test_a_killed_process_loses_only_the_trial_in_progress(tmp_path: Path) -> None:
    """SIGKILL mid-trial: every committed trial survives whole, and the session resumes."""
    db_path = tmp_path / "x.sqlite"
    code = _CRASHING_RUN.format(root=str(ROOT), db=str(db_path), trial=0.2)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    with subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, env=env, text=True
    ) as proc:
        try:
            assert proc.stdout is not None
            token = proc.stdout.readline().strip()
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=10)
    assert token
    db = Storage(db_path)
    trials = db.trials()
    assert [(t.kind, t.position) for t in trials] == [("practice", 0), ("trial", 0)]
    assert [t.frames for t in trials] == [9, 12]  # 0.15 s and 0.2 s at 60 Hz
    assert all(len(db.samples(t.id)["t"]) == t.frames for t in trials)
    assert db.depth_map(trials[1].id).depth.max() > 0.0
    resumed = ParticipantSession.resume(db, quick_protocol(trial=0.2), token)
    assert _where(resumed)[::2] == ("trial-intro", 2)
