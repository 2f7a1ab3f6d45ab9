"""A gamepad read through pygame (SDL): a DualShock 4 or any SDL gamepad.

pygame prints a greeting on import unless ``PYGAME_HIDE_SUPPORT_PROMPT`` is set, so this
module sets it first. Without a display, set ``SDL_VIDEODRIVER=dummy`` (the tests do).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from ..control import axis_reading
from ..errors import GamepadDisconnectedError
from ..extras import optional_imports
from .base import Gamepad, GamepadState

with optional_imports("gamepad"):
    import pygame

__all__ = ["GamepadMapping", "PygameGamepad"]


@dataclass(frozen=True, slots=True)
class GamepadMapping:
    """Which SDL axes and buttons do what.

    The defaults follow SDL's layout of a game controller (a DualShock 4 under SDL's HIDAPI
    driver, or SDL's virtual gamepad): axes 0/1 left stick, 2/3 right stick, 4/5 the left
    and right triggers, which rest at -1.

    Parameters
    ----------
    stick_axis : int
        Axis that moves the sander (left stick, horizontal).
    invert_stick : bool
        Whether to flip the stick's sign.
    trigger_axis : int
        Axis of the depth/force trigger (R2).
    trigger_rest, trigger_full : float
        The trigger axis's values released and fully pulled.
    mode_button : int or None
        Button that toggles depth control and constant force (triangle on a DualShock 4).
    """

    stick_axis: int = 0
    invert_stick: bool = False
    trigger_axis: int = 5
    trigger_rest: float = -1.0
    trigger_full: float = 1.0
    mode_button: int | None = 3


class PygameGamepad(Gamepad):
    """The ``index``-th SDL joystick, read through pygame's event queue.

    Parameters
    ----------
    index : int
        SDL device index.
    mapping : GamepadMapping
    clock : callable
        Time source for the stamps, s (``time.monotonic`` by default).

    Raises
    ------
    GamepadDisconnectedError
        If there is no such joystick; from :meth:`read` once it has been unplugged.
    """

    def __init__(
        self,
        index: int = 0,
        mapping: GamepadMapping | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.mapping = GamepadMapping() if mapping is None else mapping
        self._clock = clock
        pygame.init()  # display and audio stay off under the dummy drivers
        pygame.joystick.init()
        pygame.event.pump()
        if index >= pygame.joystick.get_count():
            raise GamepadDisconnectedError(
                f"no gamepad at SDL index {index} ({pygame.joystick.get_count()} connected)"
            )
        self._joystick = pygame.joystick.Joystick(index)
        self._joystick.init()
        self._id = self._joystick.get_instance_id()
        self.name = self._joystick.get_name()
        self._connected = True

    @property
    def connected(self) -> bool:
        """Whether the gamepad was still there at the last read."""
        return self._connected

    def read(self) -> GamepadState:
        if not self._connected:
            raise GamepadDisconnectedError(f"{self.name} is disconnected")
        # Draining the queue keeps it from filling with axis events; removals matter here.
        for event in pygame.event.get():
            if event.type == pygame.JOYDEVICEREMOVED and event.instance_id == self._id:
                self._connected = False
        if not self._connected:
            raise GamepadDisconnectedError(f"{self.name} was disconnected")
        m = self.mapping
        try:
            stick = float(self._joystick.get_axis(m.stick_axis))
            raw = float(self._joystick.get_axis(m.trigger_axis))
            mode = m.mode_button is not None and bool(self._joystick.get_button(m.mode_button))
        except pygame.error as err:
            self._connected = False
            raise GamepadDisconnectedError(f"{self.name}: {err}") from None
        stick = -stick if m.invert_stick else stick
        trigger = (raw - m.trigger_rest) / (m.trigger_full - m.trigger_rest)
        # within AXIS_TOLERANCE, the end; farther out or not finite, for the controller
        # to refuse: never full stick or full trigger
        return GamepadState(
            axis_reading(stick, -1.0, 1.0), axis_reading(trigger, 0.0, 1.0), mode, self._clock()
        )

    def close(self) -> None:
        if self._connected:
            self._joystick.quit()
        self._connected = False
