"""A synthetic operator recording: strokes, reversals and pauses, with labels.

The thesis fits its stationary detector to speeds recorded from operators (Fig. 5.2); those
recordings are not published. This module makes a stand-in whose ground truth is known: a
scripted operator drives the stick through :class:`~teleosand.control.operator.StickMapping`
(strokes at random fractions of full speed, direction reversals mid-travel and at the ends
of travel, and pauses), and the sander's measured velocity is the commanded one plus white
measurement noise on both axes. The package's default detector is fitted to it
(``scripts/fit_default_detector.py``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidParameterError
from .operator import PROFILES, OperatorProfile, StickMapping

__all__ = [
    "DetectionScores",
    "OperatorRecording",
    "OperatorSession",
    "StationaryTracker",
    "operator_session",
    "score_detections",
    "stationary_decisions",
    "synthetic_operator_recording",
]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class OperatorRecording:
    """Velocities of a scripted operator's sander, sampled at a fixed rate.

    Attributes
    ----------
    t : ndarray
        Sample times, s.
    stick : ndarray
        Stick deflection, -1..1.
    position : ndarray
        Commanded position along the stroke, m.
    velocity : ndarray
        Commanded (noise-free) velocity along the stroke, m/s.
    vx, vy : ndarray
        Measured velocity in the part frame, m/s (the stroke runs along x).
    stationary : ndarray of bool
        Ground truth: inside a pause, the sander at rest for at least ``min_pause``.
    reversal : ndarray of bool
        Samples within 0.25 s of a direction reversal: the velocity changing sign through
        zero, or resting there for no more than 5 ms.
    """

    t: Array
    stick: Array
    position: Array
    velocity: Array
    vx: Array
    vy: Array
    stationary: NDArray[np.bool_]
    reversal: NDArray[np.bool_]

    @property
    def speed(self) -> Array:
        """Measured speed, m/s."""
        return np.asarray(np.hypot(self.vx, self.vy))


class _ScriptedOperator:
    """Strokes that turn at random points or at the end of travel, and some pauses."""

    def __init__(self, rng: np.random.Generator, travel: float, pause_chance: float) -> None:
        self.rng = rng
        self.travel = travel
        self.pause_chance = pause_chance
        self.direction = 1.0
        self.fraction = 1.0
        self.turn = 0.0
        self.pause_until = -1.0
        self._new_stroke(1.0)

    def _new_stroke(self, direction: float) -> None:
        self.direction = direction
        self.fraction = float(self.rng.uniform(0.45, 1.0))  # operators rarely use full speed
        self.turn = float(self.rng.uniform(0.2, 1.0)) * self.travel

    def stick(self, t: float, position: float) -> float:
        if t < self.pause_until:
            return 0.0
        if self.pause_until >= 0.0:  # a pause just ended: set off towards the far side
            self.pause_until = -1.0
            self._new_stroke(-1.0 if position > 0.0 else 1.0)
        at_end = abs(position) >= self.travel - 1e-9
        if self.direction * position >= self.turn or at_end:
            if self.rng.random() < self.pause_chance:
                self.pause_until = t + float(self.rng.uniform(0.5, 2.5))
                return 0.0
            self._new_stroke(-self.direction)
        return self.direction * self.fraction


def synthetic_operator_recording(
    duration: float = 300.0,
    *,
    rate: float = 1000.0,
    profile: OperatorProfile | None = None,
    travel: float = 0.1,
    noise: float = 5e-4,
    min_pause: float = 0.25,
    seed: int = 0,
) -> OperatorRecording:
    """Make a labelled recording of a scripted operator.

    The operator strokes at 45-100 % of full speed, turns at a random point of the stroke
    or at the end of travel (reversing the stick at once), and after a quarter of the
    strokes pauses for 0.5-2.5 s instead.

    Parameters
    ----------
    duration : float
        Length of the recording, s.
    rate : float
        Samples per second, Hz.
    profile : OperatorProfile, optional
        The stick's limits; the ch. 5 profile (0.18 m/s, 0.18 m/s^2) by default.
    travel : float
        Half-length of the stroke, m; the ends of travel are at ``+-travel``.
    noise : float
        Standard deviation of the velocity measurement noise on each axis, m/s.
    min_pause : float
        A rest shorter than this (s) is not labelled stationary.
    seed : int

    Returns
    -------
    OperatorRecording

    Examples
    --------
    >>> r = synthetic_operator_recording(20.0, seed=1)
    >>> r.t.size, bool(r.stationary.any()), bool(r.reversal.any())
    (20000, True, True)
    """
    prof = PROFILES["ch5"] if profile is None else profile
    rng = np.random.default_rng(seed)
    n = round(duration * rate)
    t = np.arange(n) / rate
    operator = _ScriptedOperator(rng, travel, pause_chance=0.25)
    mapping = StickMapping(prof, (-travel, travel), 0.0)
    stick = np.empty(n)
    position = np.empty(n)
    velocity = np.empty(n)
    for k in range(n):
        stick[k] = operator.stick(float(t[k]), mapping.position)
        cmd = mapping.update(float(t[k]), float(stick[k]))
        position[k], velocity[k] = cmd.position, cmd.velocity

    at_rest = velocity == 0.0
    stationary = _runs_at_least(at_rest, round(min_pause * rate))
    # A reversal: the velocity changes sign, through zero or resting there for 5 ms at most.
    moving = np.flatnonzero(~at_rest)
    flip = np.sign(velocity[moving[1:]]) != np.sign(velocity[moving[:-1]])
    after, before = moving[1:][flip], moving[:-1][flip]
    reversal = np.zeros(n, dtype=bool)
    half = round(0.25 * rate)
    for k, gap in zip(after, after - before, strict=True):
        if gap <= max(1, round(0.005 * rate)):
            reversal[max(k - half, 0) : k + half] = True
    reversal &= ~stationary
    vx = velocity + noise * rng.standard_normal(n)
    vy = noise * rng.standard_normal(n)
    return OperatorRecording(t, stick, position, velocity, vx, vy, stationary, reversal)


def _runs_at_least(mask: NDArray[np.bool_], length: int) -> NDArray[np.bool_]:
    """Where ``mask`` is True within a run of at least ``length`` consecutive Trues."""
    out = np.zeros(mask.size, dtype=bool)
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    starts = np.flatnonzero(np.diff(padded) == 1)
    stops = np.flatnonzero(np.diff(padded) == -1)
    for a, b in zip(starts, stops, strict=True):
        if b - a >= length:
            out[a:b] = True
    return out


# --- Operator sessions: minimum-jerk strokes, reversals, creep and pauses, robot delayed ---


@dataclass(frozen=True, slots=True)
class OperatorSession:
    """A labelled session of an operator's commands and the robot that follows them late.

    Made by :func:`operator_session`; :meth:`resampled` gives the same session at a lower
    tick rate. The stroke runs along x; the robot's velocity is the operator's command
    ``delay`` s earlier, measured with white noise on both axes.

    Attributes
    ----------
    t : ndarray
        Tick times, s.
    command : ndarray
        The operator's commanded velocity along x at each tick, m/s (noise-free: the
        controller's own signal).
    velocity : ndarray
        The robot's true velocity along x, m/s: ``command`` ``delay`` s earlier.
    vx, vy : ndarray
        The robot's measured velocity, m/s.
    at_rest : ndarray of bool
        Ground truth: the robot inside one of the operator's pauses.
    creep : ndarray of bool
        The robot creeping: moving at 2-5 mm/s (or ramping to and from it).
    pauses : ndarray
        ``(n, 2)``: start and end of each pause of the robot, s.
    reversals : ndarray
        Times at which the robot's velocity passes through zero between two strokes in
        opposite directions, s.
    noise : float
        Standard deviation of the measurement noise on each axis, m/s.
    delay : float
        The robot's delay behind the command, s.
    scored_from : float
        Ticks before this time (s) are not scored: a detector starts without history.
    """

    t: Array
    command: Array
    velocity: Array
    vx: Array
    vy: Array
    at_rest: NDArray[np.bool_]
    creep: NDArray[np.bool_]
    pauses: Array
    reversals: Array
    noise: float
    delay: float
    scored_from: float

    @property
    def rate(self) -> float:
        """Ticks per second, Hz."""
        return float(1.0 / (self.t[1] - self.t[0]))

    @property
    def speed(self) -> Array:
        """Measured speed, m/s."""
        return np.asarray(np.hypot(self.vx, self.vy))

    def resampled(self, rate: float) -> OperatorSession:
        """The session read at ``rate`` Hz, a divisor of its own rate: every n-th tick.

        The noise of each kept sample is unchanged, as when a controller reads the robot
        less often.
        """
        step = round(self.rate / rate)
        if step < 1 or abs(self.rate / step - rate) > 1e-6 * rate:
            raise InvalidParameterError("rate", rate, f"a divisor of {self.rate:g} Hz")
        s = slice(None, None, step)
        return OperatorSession(
            self.t[s],
            self.command[s],
            self.velocity[s],
            self.vx[s],
            self.vy[s],
            self.at_rest[s],
            self.creep[s],
            self.pauses,
            self.reversals,
            self.noise,
            self.delay,
            self.scored_from,
        )


def _minimum_jerk_velocity(distance: float, duration: float, n: int) -> Array:
    """Velocity of a minimum-jerk move of ``distance`` (m) over ``duration`` (s), n samples."""
    tau = (np.arange(n) + 0.5) / n
    return np.asarray(30.0 * distance / duration * tau**2 * (1.0 - tau) ** 2)


def _smoothstep(n: int) -> Array:
    """A minimum-jerk transition from 0 to 1 over n samples."""
    tau = (np.arange(n) + 0.5) / n
    return np.asarray(tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2))


def operator_session(
    duration: float = 120.0,
    *,
    noise: float = 1e-3,
    delay: float = 0.25,
    rate: float = 1000.0,
    seed: int = 0,
    pause_chance: float = 0.35,
    creep_chance: float = 0.2,
) -> OperatorSession:
    """Make a labelled session of an operator who strokes, reverses, creeps and pauses.

    After a short initial pause the operator chains segments, each starting and ending at
    rest: **strokes**, minimum-jerk moves of 50-200 mm at a peak speed of 0.05-0.18 m/s
    (the ch. 5 limit); after each stroke, with ``pause_chance`` a **pause** of 0.2-3 s,
    with ``creep_chance`` a **creep** at 2-5 mm/s for 0.5-3 s (0.2 s minimum-jerk ramps),
    otherwise a **reversal**: the next stroke, in the opposite direction, at once. The
    robot follows the commands ``delay`` s late (App. A: about 250 ms); its velocity is
    measured with ``noise`` on each axis.

    Parameters
    ----------
    duration : float
        Length, s.
    noise : float
        Standard deviation of the velocity measurement noise on each axis, m/s.
    delay : float
        The robot's delay behind the operator's command, s.
    rate : float
        Ticks per second, Hz (1 kHz: resample with :meth:`OperatorSession.resampled`).
    seed : int
    pause_chance, creep_chance : float
        Chances that a stroke is followed by a pause or a creep.

    Returns
    -------
    OperatorSession

    Examples
    --------
    >>> s = operator_session(60.0, seed=1)
    >>> s.t.size, bool(s.at_rest.any()), s.reversals.size > 0, bool(s.creep.any())
    (60000, True, True, True)
    >>> s.resampled(100.0).t.size
    6000
    """
    rng = np.random.default_rng(seed)
    n = round(duration * rate)
    lag = round(delay * rate)
    pieces: list[Array] = []
    kinds: list[str] = []
    length = 0
    direction = 1.0

    def add(v: Array, kind: str) -> None:
        nonlocal length
        pieces.append(v)
        kinds.append(kind)
        length += v.size

    add(np.zeros(round(1.5 * rate)), "pause")
    while length < n + lag:
        distance = float(rng.uniform(0.05, 0.2))
        peak = float(rng.uniform(0.05, 0.18))
        steps = max(round(1.875 * distance / peak * rate), 2)  # minimum jerk: peak 1.875 D/T
        add(direction * _minimum_jerk_velocity(distance, steps / rate, steps), "stroke")
        u = float(rng.random())
        if u < pause_chance:
            add(np.zeros(round(float(rng.uniform(0.2, 3.0)) * rate)), "pause")
            direction = float(rng.choice((-1.0, 1.0)))
        elif u < pause_chance + creep_chance:
            ramp = _smoothstep(round(0.2 * rate))
            hold = np.ones(round(float(rng.uniform(0.5, 3.0)) * rate))
            creep = float(rng.uniform(2e-3, 5e-3)) * float(rng.choice((-1.0, 1.0)))
            add(creep * np.concatenate([ramp, hold, ramp[::-1]]), "creep")
            direction = float(rng.choice((-1.0, 1.0)))
        else:
            direction = -direction
            kinds.append("reversal")
            pieces.append(np.zeros(0))
    command = np.concatenate(pieces)[:n]
    velocity = np.concatenate([np.zeros(lag), command])[:n]
    t = np.arange(n) / rate
    at_rest = np.zeros(n, dtype=bool)
    creeping = np.zeros(n, dtype=bool)
    pauses: list[tuple[float, float]] = []
    reversals: list[float] = []
    start = 0
    for v, kind in zip(pieces, kinds, strict=True):
        a, b = min(start + lag if start else 0, n), min(start + lag + v.size, n)
        if kind == "pause" and b > a:
            at_rest[a:b] = True
            pauses.append((a / rate, b / rate))
        elif kind == "creep":
            creeping[a:b] = True
        elif kind == "reversal" and start + lag < n:
            reversals.append((start + lag) / rate)
        start += v.size
    vx = velocity + noise * rng.standard_normal(n)
    vy = noise * rng.standard_normal(n)
    return OperatorSession(
        t,
        command,
        velocity,
        vx,
        vy,
        at_rest,
        creeping,
        np.asarray(pauses, dtype=np.float64).reshape(-1, 2),
        np.asarray(reversals, dtype=np.float64),
        float(noise),
        float(delay),
        1.0,
    )


class StationaryTracker(Protocol):
    """A stationary detector at run time (:class:`~teleosand.control.MotionCueTracker`,
    :class:`~teleosand.control.MixtureTracker`)."""

    def reset(self) -> None: ...

    def update(
        self,
        t: float,
        vx: float,
        vy: float,
        command: tuple[float, float] | None = None,
        command_stamp: float | None = None,
    ) -> float: ...


def stationary_decisions(
    session: OperatorSession,
    tracker: StationaryTracker,
    *,
    threshold: float = 0.5,
    with_command: bool = True,
) -> NDArray[np.bool_]:
    """Run ``tracker`` over ``session`` tick by tick; where it judged the sander stationary.

    Each tick gets the measured velocity and, ``with_command``, the operator's command of
    the tick before with its time, as :class:`~teleosand.teleop.TeleopLoop` gives it (the
    loop commands the robot after the controller's step).
    """
    tracker.reset()
    out = np.zeros(session.t.size, dtype=bool)
    t, vx, vy, cmd = (a.tolist() for a in (session.t, session.vx, session.vy, session.command))
    for k in range(len(t)):
        if with_command and k > 0:
            p = tracker.update(t[k], vx[k], vy[k], (cmd[k - 1], 0.0), t[k - 1])
        else:
            p = tracker.update(t[k], vx[k], vy[k])
        out[k] = p > threshold
    return out


@dataclass(frozen=True, slots=True)
class DetectionScores:
    """How a detector's decisions match a session's labels (sum with :meth:`combined`).

    Attributes
    ----------
    true_positive, false_positive, false_negative : int
        Scored ticks judged stationary at rest, judged stationary while moving, and judged
        moving at rest.
    creep_ticks, creep_flagged : int
        Scored ticks of creep, and how many of them were judged stationary.
    reversals, reversals_flagged : int
        Reversals, and how many were judged stationary within 0.25 s of the zero crossing.
    pauses, pauses_missed : int
        Pauses, and how many were never judged stationary.
    onset, release : ndarray
        Per detected pause: from the robot's stop to the first stationary tick, and from its
        start to the last, s (negative: early).
    """

    true_positive: int
    false_positive: int
    false_negative: int
    creep_ticks: int
    creep_flagged: int
    reversals: int
    reversals_flagged: int
    pauses: int
    pauses_missed: int
    onset: Array
    release: Array

    @property
    def precision(self) -> float:
        """Share of the stationary decisions that were right (1 with none)."""
        n = self.true_positive + self.false_positive
        return self.true_positive / n if n else 1.0

    @property
    def recall(self) -> float:
        """Share of the ticks at rest judged stationary."""
        n = self.true_positive + self.false_negative
        return self.true_positive / n if n else 1.0

    @property
    def creep_share(self) -> float:
        """Share of the creep ticks judged stationary."""
        return self.creep_flagged / self.creep_ticks if self.creep_ticks else 0.0

    @property
    def median_onset(self) -> float:
        """Median delay from stop to detection, s."""
        return float(np.median(self.onset)) if self.onset.size else math.nan

    @property
    def median_release(self) -> float:
        """Median delay from the robot's start to release, s."""
        return float(np.median(self.release)) if self.release.size else math.nan

    @classmethod
    def combined(cls, scores: Sequence[DetectionScores]) -> DetectionScores:
        """The scores of several sessions as one."""

        def total(name: str) -> int:
            return sum(int(getattr(s, name)) for s in scores)

        return cls(
            total("true_positive"),
            total("false_positive"),
            total("false_negative"),
            total("creep_ticks"),
            total("creep_flagged"),
            total("reversals"),
            total("reversals_flagged"),
            total("pauses"),
            total("pauses_missed"),
            np.concatenate([s.onset for s in scores]) if scores else np.zeros(0),
            np.concatenate([s.release for s in scores]) if scores else np.zeros(0),
        )


def score_detections(session: OperatorSession, detected: ArrayLike) -> DetectionScores:
    """Score a detector's per-tick decisions against the session's labels.

    Ticks before ``session.scored_from`` are left out, and so are pauses that start there.
    """
    d = np.asarray(detected, dtype=bool)
    t = session.t
    scored = t >= session.scored_from
    truth = session.at_rest
    tp = int(np.sum(d & truth & scored))
    fp = int(np.sum(d & ~truth & scored))
    fn = int(np.sum(~d & truth & scored))
    creep = session.creep & scored
    flagged = 0
    for r in session.reversals:
        window = (t >= r - 0.25) & (t <= r + 0.25)
        flagged += int(np.any(d & window))
    # runs of "stationary": [start, stop) as tick indices
    edges = np.diff(np.concatenate([[0], d.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    start_t = t[starts]
    stop_t = np.append(t, t[-1] + (t[1] - t[0]))[stops]
    onset: list[float] = []
    release: list[float] = []
    missed = counted = 0
    for a, b in session.pauses:
        if a < session.scored_from:
            continue
        counted += 1
        hit = (start_t < b) & (stop_t > a)
        if not hit.any():
            missed += 1
            continue
        onset.append(float(start_t[hit][0] - a))
        release.append(float(stop_t[hit][-1] - b))
    return DetectionScores(
        tp,
        fp,
        fn,
        int(creep.sum()),
        int(np.sum(d & creep)),
        int(session.reversals.size),
        flagged,
        counted,
        missed,
        np.asarray(onset),
        np.asarray(release),
    )
