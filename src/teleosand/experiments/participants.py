"""Scripted participants: operators with noise, run through the same session code as people.

A :class:`ScriptedOperator` works a part the way the thesis describes its participants: it
strokes the sander from end to end with the stick (or moves the pointer there), reverses a
little short of the ends, pauses now and then with the trigger held (the case the stationary
detector exists for, sec. 5.2), holds the trigger at a personal level with slow noise, and
stops when the centre section looks done - its mean depth past the operator's own judgement
of the goal depth - or when time runs out. On a part with filler it stops instead when
the filler it can see looks done: when no more than its own share of the filler's area
(:attr:`ScriptedOperator.finish_share`) still stands more than :data:`VISIBLE_EXCESS` proud
of the surface in what the station shows as remaining (:func:`filler_left`), in every
method, the to-surface one included - or when that share has stopped falling for its own
:attr:`~ScriptedOperator.patience` (nothing more comes off: the to-surface mode lifting
the pad where the filler left cannot be taken without sanding below the tolerance). Its
questionnaire answers follow its own results (a lower RMS variation in test A makes it agree
that A was better) plus noise. Both judgements
use the numbers the analysis reports of the trial (:func:`~teleosand.experiments.analysis.
depth_metrics` of the depth map as it will be stored).

These participants are for testing the toolkit end to end and for trying analyses before
an experiment; their numbers are not data about people.

Examples
--------
>>> import dataclasses, tempfile, pathlib
>>> from teleosand.experiments.protocol import load_builtin_protocol
>>> from teleosand.experiments.storage import Storage
>>> protocol = dataclasses.replace(load_builtin_protocol(), practice=None, trial_duration=0.5)
>>> db = Storage(pathlib.Path(tempfile.mkdtemp()) / "x.sqlite")
>>> tokens = run_simulated_participants(db, protocol, 1, seed=3)
>>> len(db.trials()), len(db.responses())  # four trials; 2 parts x 4 statements
(4, 8)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import SessionError
from ..sim.residual import swept_band
from ..teleop.station import SandingStation
from .analysis import centre_section, depth_metrics
from .protocol import Protocol
from .session import ParticipantSession, QuestionnaireStep, SlideStep, TrialStep
from .storage import Storage

__all__ = [
    "VISIBLE_EXCESS",
    "ScriptedOperator",
    "filler_cells",
    "filler_left",
    "run_simulated_participant",
    "run_simulated_participants",
    "trial_so_far",
]


#: Filler thinner than this (m) looks gone to a scripted participant.
VISIBLE_EXCESS = 1e-6


def filler_cells(station: SandingStation) -> NDArray[np.bool_]:
    """The cells a scripted participant watches on a part with filler: those of the band
    the pad sweeps (:func:`~teleosand.sim.residual.swept_band`) where the excess was > 0."""
    excess = station.excess
    if excess is None:
        raise SessionError("request", "filler", "made on a part with filler")
    band = swept_band(station.x, station.y, station.travel, station.sander.pad_radius)
    return np.asarray(band & (np.nan_to_num(excess.thickness) > 0.0))


def filler_left(station: SandingStation, cells: NDArray[np.bool_]) -> float:
    """The share (0 to 1) of ``cells`` (:func:`filler_cells`) where the station's remaining
    excess is still more than :data:`VISIBLE_EXCESS` proud of the surface."""
    remaining = station.remaining
    if remaining is None or not cells.any():
        raise SessionError("request", "filler", "made on a part with filler")
    return float(np.mean(remaining[cells] > VISIBLE_EXCESS))


def trial_so_far(session: ParticipantSession) -> dict[str, float]:
    """The analysis's metrics of the running trial's depth map so far, m.

    :func:`~teleosand.experiments.analysis.depth_metrics` over the centre section
    (:func:`~teleosand.experiments.analysis.centre_section`): the numbers the analysis will
    report of the trial.
    """
    station = session.station
    if station is None:
        raise SessionError("request", "metrics", "made while a trial runs")
    w = station.window
    x_min, x_max = centre_section((w.x_min, w.x_max), station.travel, station.sander.pad_radius)
    return depth_metrics(session.depth_map(), x_min, x_max)


@dataclass
class ScriptedOperator:
    """A noisy scripted operator; draw one with :meth:`random`.

    Attributes
    ----------
    device : {"gamepad", "mouse"}
        Stick deflection, or a pointer the sander follows.
    speed : float
        Stick deflection of a stroke, 0..1.
    trigger : float
        Mean trigger, 0..1.
    trigger_noise : float
        Standard deviation of the trigger's slow noise.
    reverse_margin : float
        How far short of the end of travel a stroke reverses, m.
    pause_chance : float
        Chance that a stroke ends in a pause with the trigger held.
    pause : tuple of float
        Range of a pause's length, s.
    judgement : float
        Stops when the window's mean depth reaches this multiple of the goal depth.
    seed : int
    finish_share : float, optional
        On a part with filler, stops when at most this share (0 to 1) of the filler's area
        still shows (:func:`filler_left`); None: drawn between 0.05 and 0.25 from the
        operator's own ``seed`` (so that drawing operators with :meth:`random` is unchanged).
    patience : float, optional
        On a part with filler, also stops when the share still showing has not fallen by a
        hundredth for this long, s; None: drawn between 4 and 8 s from the operator's seed.
    """

    device: str = "gamepad"
    speed: float = 0.9
    trigger: float = 0.9
    trigger_noise: float = 0.05
    reverse_margin: float = 0.005
    pause_chance: float = 0.25
    pause: tuple[float, float] = (0.3, 1.0)
    judgement: float = 1.0
    seed: int = 0
    finish_share: float | None = None
    patience: float | None = None
    _rng: np.random.Generator = field(init=False, repr=False)
    _progress: tuple[float, float] | None = field(init=False, default=None)  # (t, best left)
    _direction: float = field(init=False, default=1.0)
    _pause_until: float = field(init=False, default=-1.0)
    _noise: float = field(init=False, default=0.0)

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        if self.finish_share is None:
            self.finish_share = float(np.random.default_rng([self.seed, 1]).uniform(0.05, 0.25))
        elif not 0.0 <= self.finish_share <= 1.0:
            raise SessionError("finish_share", self.finish_share, "a share from 0 to 1")
        if self.patience is None:
            self.patience = float(np.random.default_rng([self.seed, 2]).uniform(4.0, 8.0))
        elif not (math.isfinite(self.patience) and self.patience > 0.0):
            raise SessionError("patience", self.patience, "a time > 0 s")

    @classmethod
    def random(cls, rng: np.random.Generator, device: str | None = None) -> ScriptedOperator:
        """An operator with personal habits drawn from ``rng``."""
        return cls(
            device=device or str(rng.choice(["gamepad", "mouse"])),
            speed=float(rng.uniform(0.55, 1.0)),
            trigger=float(rng.uniform(0.6, 1.0)),
            trigger_noise=float(rng.uniform(0.02, 0.08)),
            reverse_margin=float(rng.uniform(0.0, 0.02)),
            pause_chance=float(rng.uniform(0.1, 0.4)),
            judgement=float(rng.uniform(0.85, 1.15)),
            seed=int(rng.integers(2**31)),
        )

    def reset(self) -> None:
        """Back to the start of a trial: first stroke to the right."""
        self._direction = 1.0
        self._pause_until = -1.0
        self._noise = 0.0
        self._progress = None

    def done(self, metrics: Mapping[str, float], goal_depth: float) -> bool:
        """Whether the trial looks finished to this operator: the centre section's mean
        depth (``metrics["mean_centre"]``, m, of :func:`trial_so_far`) at its judgement of
        the goal depth (m)."""
        return metrics["mean_centre"] >= self.judgement * goal_depth

    def filler_done(self, left: float, t: float | None = None) -> bool:
        """Whether a part with filler looks finished to this operator: at most its
        ``finish_share`` of the filler's area ``left`` (0 to 1, :func:`filler_left`), or,
        given the trial's time ``t`` (s), no progress for its ``patience``."""
        if left <= float(self.finish_share or 0.0):
            return True
        if t is None:
            return False
        if self._progress is None or left < self._progress[1] - 0.01:
            self._progress = (t, left)
            return False
        return t - self._progress[0] >= float(self.patience or math.inf)

    def act(self, station: SandingStation) -> tuple[float | None, float | None, float]:
        """The device's ``(stick, target_x, trigger)`` for the next frame."""
        t, x = station.t, station.position
        lo, hi = station.travel
        dt = station.dt
        # Slow trigger noise: an Ornstein-Uhlenbeck process with a 0.3 s time constant.
        a = math.exp(-dt / 0.3)
        self._noise = a * self._noise + math.sqrt(1.0 - a * a) * float(self._rng.normal())
        trigger = min(1.0, max(0.0, self.trigger + self.trigger_noise * self._noise))
        end = hi - self.reverse_margin if self._direction > 0 else lo + self.reverse_margin
        if t < self._pause_until:
            return (0.0, None, trigger) if self.device == "gamepad" else (None, x, trigger)
        if (x - end) * self._direction >= -1e-3:  # within 1 mm of this stroke's end
            self._direction = -self._direction
            if self._rng.random() < self.pause_chance:
                self._pause_until = t + float(self._rng.uniform(*self.pause))
        if self.device == "gamepad":
            return (self._direction * self.speed, None, trigger)
        return (None, end, trigger)

    def answer(self, rms_a: float, rms_b: float, statement: str, a_is_depth: bool) -> int:
        """A 1..7 answer to "in test A ... than in test B", from this operator's results."""
        better = (rms_b - rms_a) / max(0.5 * (rms_a + rms_b), 1e-12)  # > 0: A was better
        bias = 0.0
        if statement in ("more-intuitive", "preferred"):
            # The thesis's operators found constant force the more intuitive (sec. 6.3).
            bias = -0.5 if a_is_depth else 0.5
        score = 3.0 * math.tanh(2.0 * better) + bias + float(self._rng.normal(0.0, 1.0))
        return int(min(7, max(1, round(4.0 + score))))


def run_simulated_participant(
    storage: Storage,
    protocol: Protocol,
    operator: ScriptedOperator,
    *,
    clock: Callable[[], float] | None = None,
) -> str:
    """Run one scripted participant through every step; their resume token."""
    if clock is None:
        session = ParticipantSession.start(storage, protocol, simulated=True)
    else:
        session = ParticipantSession.start(storage, protocol, simulated=True, clock=clock)
    rms: dict[int, float] = {}
    while True:
        step = session.step
        if isinstance(step, SlideStep):
            if step.slide.kind == "consent":
                session.consent(True)
            else:
                session.advance()
        elif isinstance(step, TrialStep):
            session.advance()
            station = session.station
            assert station is not None
            operator.reset()
            spec = protocol.parts[step.condition.part]
            cells = filler_cells(station) if spec.has_filler else None
            while not session.trial_over:
                session.set_input(*operator.act(station))
                session.tick()
                if not protocol.allow_early_finish:
                    continue
                if cells is not None:
                    done = operator.filler_done(filler_left(station, cells), station.t)
                else:
                    done = operator.done(trial_so_far(session), spec.goal_depth)
                if done:
                    session.finish()
            if step.kind == "trial":
                rms[step.position] = trial_so_far(session)["rms_centre"]
            session.commit_trial()
        elif isinstance(step, QuestionnaireStep):
            answers = {}
            order = session.record.order
            for comp, (a, b) in session.comparisons().items():
                a_is_depth = protocol.conditions[order[a]].method == "depth"
                for s in protocol.questionnaire.statements:
                    answers[(comp, s.id)] = operator.answer(rms[a], rms[b], s.id, a_is_depth)
            session.submit_questionnaire(answers, "scripted participant")
        else:
            return session.token


def run_simulated_participants(
    storage: Storage, protocol: Protocol, count: int, *, seed: int = 0
) -> list[str]:
    """Run ``count`` scripted participants, each with habits of their own; their tokens."""
    rng = np.random.default_rng(seed)
    return [
        run_simulated_participant(storage, protocol, ScriptedOperator.random(rng))
        for _ in range(count)
    ]
