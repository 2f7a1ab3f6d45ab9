"""Operators: where the loop's stick, trigger and mode come from, and the motion they ask for."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from ..control import (
    Mode,
    StickMapping,
)
from ..devices.base import Gamepad


@dataclass(frozen=True, slots=True)
class OperatorInput:
    """What the operator asks for: stick (-1..1), trigger (0..1), mode, when (s)."""

    stick: float
    trigger: float
    mode: Mode
    stamp: float


class OperatorSource(Protocol):
    """Where the operator's input comes from."""

    def read(self, t: float) -> OperatorInput:
        """The operator's input at tick time ``t`` (s); may raise if the device is gone."""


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
    amplitude: float, period: float, axis: tuple[float, float] = (1.0, 0.0)
) -> Motion:
    """Velocity commands of the thesis's back-and-forth pass, ``x = A sin(2 pi t / T)``."""
    omega = 2.0 * math.pi / period

    def motion(t: float, _: object) -> tuple[float, float]:
        v = amplitude * omega * math.cos(omega * t)
        return (v * axis[0], v * axis[1])

    return motion


def constant_trigger(trigger: float, mode: Mode) -> Callable[[float], tuple[float, float, Mode]]:
    """A script for :class:`~teleosand.teleop.loop.ScriptedOperator`: stick 0, trigger held."""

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
