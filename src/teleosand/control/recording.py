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

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .operator import PROFILES, OperatorProfile, StickMapping

__all__ = ["OperatorRecording", "synthetic_operator_recording"]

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
