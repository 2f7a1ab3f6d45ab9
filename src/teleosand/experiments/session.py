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
>>> s.view()["step"], s.view()["number"]
('trial-intro', 1)
>>> s.advance()  # start the first trial
>>> while not s.trial_over:
...     frame = s.tick()
>>> _ = s.commit_trial()
>>> s.view()["number"], len(db.trials())
(2, 1)
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..errors import SessionError
from ..teleop.station import Frame, OperatorInput, SandingStation, surface_heights
from .protocol import METHOD_LABELS, Condition, PartSpec, Protocol, Slide
from .storage import DepthMap, ParticipantRecord, Response, Storage, TrialRecord

__all__ = [
    "DISPLAY_SPACING",
    "DoneStep",
    "ParticipantSession",
    "QuestionnaireStep",
    "SessionError",
    "SlideStep",
    "Step",
    "TrialStep",
]

#: Spacing of the depth map the page draws, m (the removal grid is finer).
DISPLAY_SPACING = 1e-3
_MAX_COMMENT = 10_000  # characters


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
        self._input: OperatorInput | None = None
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
        clock: Callable[[], float] = time.time,
    ) -> ParticipantSession:
        """A new participant: the next number, a fresh token, a random order."""
        record = storage.create_participant(protocol, simulated=simulated, now=clock())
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
        for i, step in enumerate(self.steps):
            if isinstance(step, SlideStep):
                done = r.consented_at is not None and (step.slide.kind == "consent" or stored)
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

    def _trial_number(self, step: TrialStep) -> tuple[int, int]:
        return step.position + 1, len(self.record.order)

    def view(self) -> dict[str, Any]:
        """What the page shows now, as JSON-able values."""
        step = self.step
        if isinstance(step, SlideStep):
            paragraphs = [p.strip() for p in step.slide.text.split("\n\n") if p.strip()]
            return {
                "step": "slide",
                "kind": step.slide.kind,
                "title": step.slide.title,
                "paragraphs": paragraphs,
                "index": step.index,
                "count": len(self.protocol.slides),
            }
        if isinstance(step, TrialStep):
            number, count = self._trial_number(step)
            duration = (
                self.protocol.practice_duration
                if step.kind == "practice"
                else self.protocol.trial_duration
            )
            return {
                "step": "trial" if self.running else "trial-intro",
                "kind": step.kind,
                "number": number,
                "count": count,
                "part": step.condition.part,
                "method": METHOD_LABELS[step.condition.method]
                if self.protocol.reveal_method or step.kind == "practice"
                else None,
                "duration": duration,
            }
        if isinstance(step, QuestionnaireStep):
            q = self.protocol.questionnaire
            return {
                "step": "questionnaire",
                "scale": list(q.scale),
                "statements": [{"id": s.id, "text": s.text} for s in q.statements],
                "comparisons": [
                    {"id": c, "title": c, "test_a": a + 1, "test_b": b + 1}
                    for c, (a, b) in self.comparisons().items()
                ],
                "comments": q.comments,
            }
        return {"step": "done", "declined": self.record.declined_at is not None}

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
            raise SessionError("request", what, f"allowed at this step ({self.view()['step']})")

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
            raise SessionError("request", "next", f"allowed at this step ({self.view()['step']})")

    # -- trials --------------------------------------------------------------------------

    def _start_trial(self, step: TrialStep) -> None:
        p = self.protocol
        spec = p.parts[step.condition.part]
        self.station = SandingStation(
            spec.build(),
            sander=p.sander,
            preston=p.preston,
            mode=step.condition.mode,
            targets=spec.targets,
            profile=p.operator,
            frame_rate=p.frame_rate,
            grid=p.grid,
            input_timeout=p.input_timeout,
            band=p.window_band,
        )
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
        self._input = OperatorInput(stick, target_x, trigger, st.t)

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

    def abandon(self) -> None:
        """Drop the running trial unsaved (the page went away); it will be run again."""
        self.station = None
        self._input = None
        self._end_reason = ""

    def trial_setup(self) -> dict[str, Any]:
        """What the page needs to draw the running trial, as JSON-able SI values."""
        st = self._station()
        step = self.step
        assert isinstance(step, TrialStep)
        spec = self.protocol.parts[step.condition.part]
        stride = max(1, round(DISPLAY_SPACING / st.grid))
        w = st.window
        hx = np.linspace(-0.5 * spec.length, 0.5 * spec.length, 126)
        hy = np.linspace(-0.5 * spec.width, 0.5 * spec.width, 13)
        depth_window = st.window_depth(stride)
        return {
            "part": {
                "name": spec.name,
                "kind": spec.kind,
                "length": spec.length,
                "width": spec.width,
                "heights": {
                    "nx": int(hx.size),
                    "ny": int(hy.size),
                    "z": [round(float(v), 7) for v in surface_heights(st.part, hx, hy).ravel()],
                },
            },
            "pad_radius": st.sander.pad_radius,
            "travel": list(st.travel),
            "window": {
                "x_min": w.x_min,
                "x_max": w.x_max,
                "y_min": w.y_min,
                "y_max": w.y_max,
                "x0": float(st.x[w.cols][0]),
                "y0": float(st.y[w.rows][0]),
                "spacing": stride * st.grid,
                "nx": int(depth_window.shape[1]),
                "ny": int(depth_window.shape[0]),
                "stride": stride,
            },
            "colours": dataclasses.asdict(self.protocol.colours),
            "goal_depth": spec.goal_depth,
            "oversanded_depth": spec.oversanded_depth,
            "show_oversanded": step.condition.show_oversanded,
            "duration": self.duration,
            "frame_rate": self.protocol.frame_rate,
            "time_scale": self.protocol.time_scale,
            "allow_finish": self.protocol.allow_early_finish,
        }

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
        """Write the ended trial in one transaction and move to the next step; its id."""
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
        trial_id = self.storage.save_trial(self.record.id, record)
        self.abandon()
        self.index += 1
        return trial_id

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
