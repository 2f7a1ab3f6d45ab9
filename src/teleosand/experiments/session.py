"""A participant's session: the protocol's steps, the sanding trials, and what is stored.

The steps are the protocol's slides (consent first), the practice, the trials in the
participant's random order, the questionnaire and the end. A trial step has two phases: its
introduction (the page waits for "start") and the running trial, which the caller drives
one :meth:`ParticipantSession.tick` at a time with the latest operator input - the browser
server at 60 Hz, a scripted participant as fast as it likes. When a trial ends (its time is
up, or the participant finishes early) :meth:`ParticipantSession.commit_trial` writes it in
one transaction and moves on.

Resuming. Nothing but finished work is stored, so the step to resume at is derived from
the database: the first of consent, practice, trials and questionnaire not recorded
(instruction slides are shown again only if no trial is stored yet). A trial in progress
when the page closed or the server died is run again from the start.

Examples
--------
>>> import dataclasses, tempfile, pathlib
>>> from teleosand.experiments.protocol import load_builtin_protocol
>>> from teleosand.experiments.storage import Storage
>>> protocol = dataclasses.replace(load_builtin_protocol(), practice=None, trial_duration=0.05)
>>> db = Storage(pathlib.Path(tempfile.mkdtemp()) / "x.sqlite")
>>> s = ParticipantSession.start(db, protocol)
>>> s.consent(True); s.advance()  # consent, then the instructions
>>> s.phase, s.step.position
('trial-intro', 0)
>>> s.advance()  # start the first trial
>>> while not s.trial_over:
...     frame = s.tick()
>>> _ = s.commit_trial()
>>> s.phase, s.step.position, len(db.trials())
('trial-intro', 1, 1)

What a page shows of each step is shaped in :mod:`teleosand.virtual.views`; a session offers
the domain's data only: the step, its trial and part, the station with its depth map.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

from ..errors import SessionError
from ..teleop.loop import Frame
from ..teleop.operators import DeviceInput
from ..teleop.station import SandingStation
from ..teleop.warmup import warm_up_station
from .protocol import Condition, PartSpec, Protocol, Slide
from .storage import Attempt, DepthMap, ParticipantRecord, Response, Storage, TrialRecord

__all__ = [
    "DoneStep",
    "ParticipantSession",
    "QuestionnaireStep",
    "SessionError",
    "SlideStep",
    "Step",
    "StepPhase",
    "TrialStep",
    "station_for",
    "warm_up_protocol",
]

_MAX_COMMENT = 10_000  # characters


def station_for(protocol: Protocol, condition: Condition) -> SandingStation:
    """A fresh station for a trial of ``condition``: its part, mode and trigger scale, the
    protocol's sander, operator profile, frame rate and grid; on a part with filler its
    excess map on the station's grid and the tolerance (the to-surface mode's target, and
    what the page shows of the filler in every mode)."""
    p = protocol
    spec = p.parts[condition.part]
    excess = spec.excess(p.grid)
    # only with filler, so that a station of a part without it is built as it always was
    surface: dict[str, Any] = (
        {} if excess is None else {"excess": excess, "tolerance": spec.tolerance}
    )
    return SandingStation(
        spec.build(),
        sander=p.sander,
        preston=p.preston,
        mode=condition.mode,
        targets=spec.targets,
        profile=p.operator,
        frame_rate=p.frame_rate,
        grid=p.grid,
        input_timeout=p.input_timeout,
        band=p.window_band,
        max_overhang=spec.max_overhang,
        **surface,
    )


def warm_up_protocol(protocol: Protocol) -> float:
    """Run a throwaway station of every condition (and the practice) of ``protocol`` once,
    so that no kernel is compiled during a trial (:func:`~teleosand.teleop.warmup.
    warm_up_station`); the time it took, s."""
    t0 = time.perf_counter()
    conditions = [*([protocol.practice] if protocol.practice else []), *protocol.conditions]
    for condition in dict.fromkeys(conditions):
        warm_up_station(station_for(protocol, condition))
    return time.perf_counter() - t0


@dataclass(frozen=True, slots=True)
class SlideStep:
    """A consent or instruction slide."""

    index: int
    slide: Slide


@dataclass(frozen=True, slots=True)
class TrialStep:
    """The practice (``position`` 0) or the trial at ``position`` (0-based) of the order."""

    kind: Literal["practice", "trial"]
    position: int
    condition_index: int | None
    condition: Condition


@dataclass(frozen=True, slots=True)
class QuestionnaireStep:
    """The Likert statements for every comparison, and the comments."""


@dataclass(frozen=True, slots=True)
class DoneStep:
    """The end: every step done, or consent refused."""


Step = SlideStep | TrialStep | QuestionnaireStep | DoneStep
#: Where a participant is: a slide, a trial's introduction or the running trial, ...
StepPhase = Literal["slide", "trial-intro", "trial", "questionnaire", "done"]


class ParticipantSession:
    """One participant working through a protocol; see the module's description.

    Use :meth:`start` for a new participant and :meth:`resume` to continue one.
    """

    def __init__(
        self,
        storage: Storage,
        protocol: Protocol,
        record: ParticipantRecord,
        clock: Callable[[], float] = time.time,
    ) -> None:
        if record.protocol_fingerprint != protocol.fingerprint:
            raise SessionError("token", record.token, "a session of the protocol this server runs")
        self.storage = storage
        self.protocol = protocol
        self.record = record
        self._clock = clock
        self.steps: list[Step] = [SlideStep(i, s) for i, s in enumerate(protocol.slides)]
        if protocol.practice is not None:
            self.steps.append(TrialStep("practice", 0, None, protocol.practice))
        for position, ci in enumerate(record.order):
            self.steps.append(TrialStep("trial", position, ci, protocol.conditions[ci]))
        self.steps += [QuestionnaireStep(), DoneStep()]
        self.station: SandingStation | None = None
        self._input: DeviceInput | None = None
        self._started_at = 0.0
        self._end_reason = ""
        self.index = self._first_incomplete()

    # -- creation ------------------------------------------------------------------------

    @classmethod
    def start(
        cls,
        storage: Storage,
        protocol: Protocol,
        *,
        simulated: bool = False,
        label: str | None = None,
        clock: Callable[[], float] = time.time,
    ) -> ParticipantSession:
        """A new participant: the next number, a fresh token, the number's order."""
        record = storage.create_participant(protocol, simulated=simulated, now=clock(), label=label)
        return cls(storage, protocol, record, clock)

    @classmethod
    def resume(
        cls,
        storage: Storage,
        protocol: Protocol,
        token: str,
        *,
        clock: Callable[[], float] = time.time,
    ) -> ParticipantSession:
        """The participant with resume ``token``, at the first step not yet recorded."""
        record = storage.participant(token)
        if record is None:
            raise SessionError("token", token, "the token of a stored session")
        return cls(storage, protocol, record, clock)

    @property
    def token(self) -> str:
        """The resume token (the page keeps it)."""
        return self.record.token

    @property
    def number(self) -> int:
        """The participant number (1, 2, ...)."""
        return self.record.number

    def _first_incomplete(self) -> int:
        r = self.storage.participant(self.record.token)
        assert r is not None
        self.record = r
        if r.declined_at is not None:
            return len(self.steps) - 1
        stored = {(t.kind, t.position) for t in self.storage.trials(r.id)}
        # A trial started (stored or not: its attempt is logged) means the slides were read.
        started = bool(stored) or bool(self.storage.attempts(r.id))
        for i, step in enumerate(self.steps):
            if isinstance(step, SlideStep):
                done = r.consented_at is not None and (step.slide.kind == "consent" or started)
            elif isinstance(step, TrialStep):
                done = (step.kind, step.position) in stored
            elif isinstance(step, QuestionnaireStep):
                done = r.completed_at is not None
            else:
                done = False
            if not done:
                return i
        return len(self.steps) - 1

    # -- where we are --------------------------------------------------------------------

    @property
    def step(self) -> Step:
        """The current step."""
        return self.steps[self.index]

    @property
    def running(self) -> bool:
        """Whether a trial is running (started and not yet committed)."""
        return self.station is not None

    @property
    def trial_over(self) -> bool:
        """Whether the running trial has ended and waits for :meth:`commit_trial`."""
        return self.station is not None and bool(self._end_reason)

    @property
    def phase(self) -> StepPhase:
        """The current step's kind; a trial step is ``"trial-intro"`` until it runs."""
        step = self.step
        if isinstance(step, SlideStep):
            return "slide"
        if isinstance(step, TrialStep):
            return "trial" if self.running else "trial-intro"
        if isinstance(step, QuestionnaireStep):
            return "questionnaire"
        return "done"

    @property
    def declined(self) -> bool:
        """Whether the participant declined consent (the session is then over)."""
        return self.record.declined_at is not None

    @property
    def trial_count(self) -> int:
        """How many trials (the practice aside) this participant does."""
        return len(self.record.order)

    @property
    def method_revealed(self) -> bool:
        """Whether the participant is told the control method of the current trial step:
        always in the practice, in the trials if the protocol reveals them."""
        step = self.step
        if not isinstance(step, TrialStep):
            raise SessionError("request", "method", "made at a trial step")
        return self.protocol.reveal_method or step.kind == "practice"

    def comparisons(self) -> dict[str, tuple[int, int]]:
        """Per comparison, the positions (0-based) of this participant's test A and test B.

        Test A is the one of the pair the participant did first.
        """
        pos = {ci: p for p, ci in enumerate(self.record.order)}
        out = {}
        for name, (force_ci, depth_ci) in self.protocol.comparisons().items():
            a, b = sorted((pos[force_ci], pos[depth_ci]))
            out[name] = (a, b)
        return dict(sorted(out.items(), key=lambda kv: kv[1][0]))

    def _require(self, kind: type, what: str) -> None:
        if not isinstance(self.step, kind):
            raise SessionError("request", what, f"allowed at this step ({self.phase})")

    # -- slides --------------------------------------------------------------------------

    def consent(self, agree: bool) -> None:
        """Answer the consent slide: agreeing moves on, declining ends the session."""
        self._require(SlideStep, "consent")
        step = self.step
        assert isinstance(step, SlideStep)
        if step.slide.kind != "consent":
            raise SessionError("request", "consent", "answered on a consent slide")
        if self.record.consented_at is None:
            self.storage.record_consent(self.record.id, agree, self._clock())
        self.index = self._first_incomplete()

    def advance(self) -> None:
        """ "Next": past an instruction slide, or start the trial of a trial introduction."""
        step = self.step
        if isinstance(step, SlideStep):
            if step.slide.kind == "consent":
                raise SessionError("request", "next", "given after consent ('consent')")
            self.index += 1
        elif isinstance(step, TrialStep) and not self.running:
            self._start_trial(step)
        else:
            raise SessionError("request", "next", f"allowed at this step ({self.phase})")

    # -- trials --------------------------------------------------------------------------

    def _start_trial(self, step: TrialStep) -> None:
        self.station = station_for(self.protocol, step.condition)
        self._input = None
        self._started_at = self._clock()
        self._end_reason = ""

    @property
    def part_spec(self) -> PartSpec:
        """The part of the current trial step."""
        step = self.step
        if not isinstance(step, TrialStep):
            raise SessionError("request", "part", "made at a trial step")
        return self.protocol.parts[step.condition.part]

    @property
    def duration(self) -> float:
        """The running trial's time limit, simulated s."""
        step = self.step
        practice = isinstance(step, TrialStep) and step.kind == "practice"
        return self.protocol.practice_duration if practice else self.protocol.trial_duration

    def _station(self) -> SandingStation:
        if self.station is None:
            raise SessionError("request", "trial input", "sent while a trial runs")
        return self.station

    def set_input(self, stick: float | None, target_x: float | None, trigger: float) -> None:
        """The operator's latest input, stamped with the simulated time it arrived."""
        st = self._station()
        self._input = DeviceInput(stick, target_x, trigger, st.t)

    def tick(self) -> Frame:
        """One frame of the running trial; ends it when its time is up."""
        st = self._station()
        if self._end_reason:
            raise SessionError("request", "tick", "made before the trial ended")
        frame = st.step(self._input)
        if st.t >= self.duration - 0.5 * st.dt:
            self._end_reason = "time"
        return frame

    def finish(self) -> None:
        """The participant ends the running trial early (if the protocol allows it)."""
        self._station()
        if not self.protocol.allow_early_finish:
            raise SessionError("request", "finish", "allowed by the protocol")
        self._end_reason = self._end_reason or "finished"

    def abandon(self, outcome: str = "abandoned") -> None:
        """Drop the running trial unsaved (the page went away, or the experimenter aborted
        it: ``outcome`` ``"aborted"``); it will be run again. The attempt is logged."""
        step = self.step
        if self.station is not None and isinstance(step, TrialStep):
            self.storage.record_attempt(
                Attempt(
                    self.record.id,
                    step.kind,
                    step.position,
                    self._started_at,
                    self._clock(),
                    outcome,
                )
            )
        self._drop_trial()

    def set_aside(self) -> None:
        """Drop the running trial without logging it: whoever called keeps what it made
        (:meth:`ended_trial`), or it is logged elsewhere."""
        self._drop_trial()

    def _drop_trial(self) -> None:
        self.station = None
        self._input = None
        self._end_reason = ""

    def depth_map(self) -> DepthMap:
        """The running trial's depth map so far (a view of the station's, not a copy)."""
        st = self._station()
        return DepthMap(st.depth, float(st.x[0]), float(st.y[0]), st.grid)

    def _settings(self, step: TrialStep, st: SandingStation) -> dict[str, Any]:
        p = self.protocol
        prof = dataclasses.asdict(p.operator)
        if not math.isfinite(prof["end_deceleration"]):
            prof["end_deceleration"] = "inf"
        return {
            "protocol": p.name,
            "protocol_fingerprint": p.fingerprint,
            "part": p.parts[step.condition.part].to_dict(),
            "condition": dataclasses.asdict(step.condition),
            "sander": dataclasses.asdict(st.sander),
            "preston": st.preston.coefficient,
            "operator": prof,
            "frame_rate": p.frame_rate,
            "grid": st.grid,
            "duration_limit": self.duration,
            "time_scale": p.time_scale,
            "input_timeout": p.input_timeout,
            "travel": list(st.travel),
            "window": {
                "x_min": st.window.x_min,
                "x_max": st.window.x_max,
                "y_min": st.window.y_min,
                "y_max": st.window.y_max,
            },
        }

    def commit_trial(self) -> int:
        """Write the ended trial in one transaction and move to the next step; its id.

        Raises
        ------
        StorageError
            If the database refused the write; the session is unchanged, so
            :meth:`ended_trial` still holds everything the trial produced.
        """
        record = self.ended_trial()
        trial_id = self.storage.save_trial(self.record.id, record)
        self.trial_stored(record, trial_id)
        return trial_id

    def trial_stored(self, record: TrialRecord, trial_id: int) -> None:
        """``record`` (this step's :meth:`ended_trial`) is stored as ``trial_id``, by
        :meth:`commit_trial` or later by whoever kept it: move on, log the attempt (a
        :class:`StorageError` then loses that log line only)."""
        step = self.step
        assert isinstance(step, TrialStep)
        self._drop_trial()
        self.index = self._first_incomplete()
        self.storage.record_attempt(
            Attempt(
                self.record.id,
                step.kind,
                step.position,
                record.started_at,
                record.ended_at,
                "saved",
                trial_id,
            )
        )

    def ended_trial(self) -> TrialRecord:
        """The ended trial as it is to be stored (built anew at each call)."""
        st = self._station()
        step = self.step
        assert isinstance(step, TrialStep)
        if not self._end_reason:
            raise SessionError("request", "commit", "made after the trial ended")
        record = TrialRecord(
            kind=step.kind,
            position=step.position,
            condition_index=step.condition_index,
            part=step.condition.part,
            method=step.condition.method,
            show_oversanded=step.condition.show_oversanded,
            comparison=step.condition.comparison,
            settings=self._settings(step, st),
            started_at=self._started_at,
            ended_at=self._clock(),
            duration=st.t,
            end_reason=self._end_reason,
            frames=[f.row() for f in st.frames],
            depth=DepthMap(st.depth.copy(), float(st.x[0]), float(st.y[0]), st.grid),
        )
        return record

    # -- questionnaire -------------------------------------------------------------------

    def submit_questionnaire(self, answers: Mapping[tuple[str, str], int], comment: str) -> None:
        """Store every answer ``{(comparison, statement id): 1..points}`` and the comment.

        Raises
        ------
        SessionError
            If an answer is missing, unknown or off the scale, or the comment is too long;
            nothing is stored then.
        """
        self._require(QuestionnaireStep, "answers")
        q = self.protocol.questionnaire
        comps = self.comparisons()
        expected = {(c, s.id) for c in comps for s in q.statements}
        given = set(answers)
        if given != expected:
            missing = sorted(expected - given)
            extra = sorted(given - expected)
            raise SessionError(
                "answers",
                f"missing {missing[:3]}" if missing else f"unknown {extra[:3]}",
                "one answer per comparison and statement",
            )
        text = {s.id: s.text for s in q.statements}
        order = self.record.order
        responses = []
        for (comp, sid), value in sorted(answers.items()):
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= q.points:
                raise SessionError(f"answers[{comp}][{sid}]", value, f"1..{q.points}")
            a, b = comps[comp]
            responses.append(
                Response(
                    comp,
                    sid,
                    text[sid],
                    value,
                    q.points,
                    self.protocol.conditions[order[a]].method,
                    a,
                    b,
                )
            )
        if not isinstance(comment, str) or len(comment) > _MAX_COMMENT:
            raise SessionError("comment", str(comment)[:40], f"text of <= {_MAX_COMMENT} chars")
        self.storage.save_questionnaire(self.record.id, responses, comment, self._clock())
        self.index = self._first_incomplete()
