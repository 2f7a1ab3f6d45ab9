"""Operators: where the loop's stick, trigger and mode come from, and the motion they ask for."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from ..control import (
    Mode,
    OperatorProfile,
    StickMapping,
)
from ..devices.base import Gamepad

__all__ = [
    "DeviceInput",
    "FedOperator",
    "GamepadOperator",
    "Motion",
    "OperatorInput",
    "OperatorSource",
    "ScriptedOperator",
    "StickMotion",
    "constant_trigger",
    "sinusoid_motion",
    "stroke_script",
]

_FOLLOW_TAU = 0.1  # s: how fast the sander closes a small gap to the pointer
_BRAKE_MARGIN = 0.8  # of the braking rate: the discrete ticks must not overshoot the pointer
#: m: a sander this close to a pointer that has stopped is there: the stick is released. A
#: tenth of a millimetre is below what a pointer on a screen places, and the command is
#: then exactly zero: rest to the stationary detector, not a creep.
POINTER_ARRIVED = 1e-4


@dataclass(frozen=True, slots=True)
class OperatorInput:
    """What the operator asks for: stick (-1..1), trigger (0..1), mode, when (s).

    ``target_x`` is the pointer position (m) that the stick follows, for an operator with a
    pointer instead of a stick (:class:`FedOperator`); NaN otherwise.
    """

    stick: float
    trigger: float
    mode: Mode
    stamp: float
    target_x: float = math.nan


class OperatorSource(Protocol):
    """Where the operator's input comes from."""

    def read(self, t: float) -> OperatorInput | None:
        """The operator's input at tick time ``t`` (s), or None while none has arrived yet;
        may raise if the device is gone."""


class GamepadOperator:
    """A :class:`~teleosand.devices.base.Gamepad` as an operator source.

    The mode button toggles depth control and constant force on each press.
    """

    def __init__(self, gamepad: Gamepad, mode: Mode = Mode.DEPTH) -> None:
        self.gamepad = gamepad
        self.mode = mode
        self._pressed = False

    def read(self, t: float) -> OperatorInput:
        s = self.gamepad.read()
        if s.mode_pressed and not self._pressed:
            self.mode = Mode.FORCE if self.mode is Mode.DEPTH else Mode.DEPTH
        self._pressed = s.mode_pressed
        return OperatorInput(s.stick, s.trigger, self.mode, s.stamp)


class ScriptedOperator:
    """An operator given as a function of time: ``script(t) -> (stick, trigger, mode)``."""

    def __init__(self, script: Callable[[float], tuple[float, float, Mode]]) -> None:
        self.script = script

    def read(self, t: float) -> OperatorInput:
        stick, trigger, mode = self.script(t)
        return OperatorInput(stick, trigger, mode, t)


@dataclass(frozen=True, slots=True)
class DeviceInput:
    """The operator's device at one moment, as a page or a client sends it.

    Attributes
    ----------
    stick : float or None
        Stick deflection along the part, -1..1 (a gamepad): a velocity demand.
    target_x : float or None
        Pointer position along the part, m (the mouse): the sander follows it. Used when
        ``stick`` is None.
    trigger : float
        0 (released, the pad lifted) to 1: the share of the maximum force or depth.
    stamp : float
        Time at which the input arrived, s, on the loop's clock.
    """

    stick: float | None
    target_x: float | None
    trigger: float
    stamp: float


class FedOperator:
    """An operator whose device readings are pushed in (:meth:`feed`) and read by the loop.

    A stick reading is the stick; a pointer reading becomes the stick deflection that makes
    the sander follow the pointer (:meth:`stick_for_target`). With neither, the stick is
    released.

    A pointer that moves is followed closing the gap in about 0.1 s, so that a slow one is
    followed by a slow motion, never a stop. A pointer that has stopped (the same position
    as the reading before) is reached in finite time, as fast as the sander can brake there
    (no faster than closes the gap in one tick), and within :data:`POINTER_ARRIVED` of it
    the stick is released: the robot stops exactly, which is what the stationary detector
    reads as rest. In the virtual station a pointer that stops after moving at 10 mm/s reads
    stationary 0.2 s later, where the exponential approach took 0.7 s; after a faster one the
    profile's braking (``max_acceleration``) takes longer.

    Parameters
    ----------
    mode : Mode
    profile : OperatorProfile
        The motion's limits (those of the loop's :class:`~teleosand.control.StickMapping`).
    travel : tuple of float
        The ends of travel along the part, m.
    position : callable
        ``position() -> x``: the sander's position along the part now, m.

    Examples
    --------
    >>> from teleosand.control import PROFILES
    >>> op = FedOperator(Mode.FORCE, PROFILES["ch7"], (-0.1, 0.1), lambda: 0.0)
    >>> op.read(0.0) is None  # nothing has arrived yet
    True
    >>> op.feed(DeviceInput(None, 0.05, 1.0, 0.0))
    >>> round(op.read(0.0).stick, 4)  # the pointer is ahead: as fast as can brake there
    0.5899
    """

    def __init__(
        self,
        mode: Mode,
        profile: OperatorProfile,
        travel: tuple[float, float],
        position: Callable[[], float],
    ) -> None:
        self.mode = mode
        self.profile = profile
        self.travel = (float(travel[0]), float(travel[1]))
        self.position = position
        self.latest: DeviceInput | None = None
        self._target = math.nan  # the pointer at the last read, m
        self._read_at = math.nan  # when, s

    def feed(self, reading: DeviceInput | None) -> None:
        """The device's latest reading (None: nothing has arrived)."""
        self.latest = reading

    def stick_for_target(self, target: float, still_for: float | None = None) -> float:
        """The stick deflection that makes the sander follow a pointer at ``target`` (m).

        The demanded speed closes the gap in about 0.1 s, never faster than the sander can
        brake to rest at the pointer; the stick mapping then applies the limits.
        ``still_for``: the pointer has stopped, and the tick lasts that long (s): the
        approach is as fast as the sander can brake at the pointer, closing at most the gap
        in the tick, and within :data:`POINTER_ARRIVED` the stick is released (0).
        """
        p = self.profile
        lo, hi = self.travel
        gap = min(max(target, lo), hi) - self.position()
        distance = abs(gap)
        follow = distance / _FOLLOW_TAU
        if still_for is not None:
            if distance <= POINTER_ARRIVED:
                return 0.0
            follow = distance / still_for  # as fast as it can brake there
        brake = _BRAKE_MARGIN * min(p.max_acceleration, p.end_deceleration)
        speed = min(p.max_speed, math.sqrt(2.0 * brake * distance), follow)
        if speed <= 0.0:
            return 0.0
        return math.copysign(p.deadband + (1.0 - p.deadband) * speed / p.max_speed, gap)

    def read(self, t: float) -> OperatorInput | None:
        r = self.latest
        if r is None:
            return None
        target = math.nan
        if r.stick is not None:
            stick = float(r.stick)
        elif r.target_x is not None:
            target = float(r.target_x)
            tick = t - self._read_at
            still = target == self._target and tick > 0.0
            stick = (
                self.stick_for_target(target, tick if still else None)
                if math.isfinite(target)
                else 0.0
            )
        else:
            stick = 0.0
        self._target, self._read_at = target, t
        return OperatorInput(stick, float(r.trigger), self.mode, float(r.stamp), target)


class StickMotion:
    """The robot's velocity command from the stick, through a :class:`StickMapping`.

    Parameters
    ----------
    mapping : StickMapping
    axis : tuple of float
        Unit vector of the travel axis in the part frame; the stroke's origin is the part's.
    """

    def __init__(self, mapping: StickMapping, axis: tuple[float, float] = (1.0, 0.0)) -> None:
        self.mapping = mapping
        self.axis = axis

    def __call__(self, t: float, operator: OperatorInput | None) -> tuple[float, float]:
        stick = 0.0 if operator is None else operator.stick
        v = self.mapping.update(t, stick).velocity
        return (v * self.axis[0], v * self.axis[1])


Motion = Callable[[float, OperatorInput | None], tuple[float, float]]


def sinusoid_motion(
    amplitude: float,
    period: float,
    axis: tuple[float, float] = (1.0, 0.0),
    *,
    from_end: bool = False,
) -> Motion:
    """Velocity commands of the thesis's back-and-forth pass, ``x = A sin(2 pi t / T)``.

    As printed, the pass starts at the centre at full speed (``A 2 pi / T``): a step that
    a robot with bounded acceleration ``a`` follows only late, which shifts its whole path
    by ``v^2 / 2a`` towards the start (6.7 mm for the flat part's 0.163 m/s at 2 m/s^2).
    ``from_end`` starts the same path a quarter period earlier, at rest at the end
    ``x = -A`` along ``axis``: ``x = -A cos(2 pi t / T)``, with no step; the robot must
    start there.

    Examples
    --------
    >>> [round(v, 4) for v, _ in (sinusoid_motion(0.1, 4.0)(0.0, None),
    ...                           sinusoid_motion(0.1, 4.0, from_end=True)(0.0, None))]
    [0.1571, 0.0]
    """
    omega = 2.0 * math.pi / period
    wave = math.sin if from_end else math.cos

    def motion(t: float, _: object) -> tuple[float, float]:
        v = amplitude * omega * wave(omega * t)
        return (v * axis[0], v * axis[1])

    return motion


def constant_trigger(trigger: float, mode: Mode) -> Callable[[float], tuple[float, float, Mode]]:
    """A script for :class:`ScriptedOperator`: stick 0, trigger held."""

    def script(t: float) -> tuple[float, float, Mode]:
        return (0.0, trigger, mode)

    return script


def stroke_script(
    mapping: StickMapping,
    *,
    trigger: float,
    mode: Mode,
    press_at: float = 0.0,
    pause_after: int = 2,
    pause: float = 1.0,
    margin: float = 1e-3,
) -> Callable[[float], tuple[float, float, Mode]]:
    """An operator who strokes end to end at full stick, and pauses once.

    The stick reverses when the commanded position comes within ``margin`` (m) of an end
    of the mapping's travel; after ``pause_after`` strokes the operator holds the sander
    still for ``pause`` s (the stationary detector's case). The trigger is pulled to
    ``trigger`` from ``press_at`` (s) on.
    """
    state = {"direction": 1.0, "strokes": 0, "pause_until": -1.0}
    lo, hi = mapping.travel

    def script(t: float) -> tuple[float, float, Mode]:
        g = trigger if t >= press_at else 0.0
        if t < state["pause_until"]:
            return (0.0, g, mode)
        x = mapping.position
        d = state["direction"]
        if (d > 0.0 and x >= hi - margin) or (d < 0.0 and x <= lo + margin):
            state["strokes"] += 1
            state["direction"] = -d
            if state["strokes"] == pause_after:
                state["pause_until"] = t + pause
                return (0.0, g, mode)
        return (state["direction"], g, mode)

    return script
