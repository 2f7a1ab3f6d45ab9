"""The pygame gamepad through SDL's virtual joystick: real SDL events, no device."""

from __future__ import annotations

import ctypes
import glob
import os
from collections.abc import Iterator
from pathlib import Path

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

pygame = pytest.importorskip("pygame")

from teleosand.devices.gamepad import GamepadMapping, PygameGamepad  # noqa: E402
from teleosand.errors import GamepadDisconnectedError  # noqa: E402

_GAMECONTROLLER = 1  # SDL_JOYSTICK_TYPE_GAMECONTROLLER


def _sdl() -> ctypes.CDLL:
    """pygame's bundled SDL2 (pygame.libs/ beside the package in the PyPI wheels)."""
    here = Path(pygame.__file__).parent
    found = sorted(glob.glob(str(here.parent / "pygame.libs" / "libSDL2-2*.so*")))
    found += sorted(glob.glob(str(here / "libSDL2*")))
    if not found:
        pytest.skip("no bundled libSDL2 next to pygame")
    lib = ctypes.CDLL(found[0])
    lib.SDL_JoystickAttachVirtual.argtypes = [ctypes.c_int] * 4
    lib.SDL_JoystickOpen.restype = ctypes.c_void_p
    lib.SDL_JoystickSetVirtualAxis.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int16]
    lib.SDL_JoystickSetVirtualButton.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint8]
    lib.SDL_JoystickDetachVirtual.argtypes = [ctypes.c_int]
    lib.SDL_GetError.restype = ctypes.c_char_p
    return lib


class Virtual:
    def __init__(self, lib: ctypes.CDLL) -> None:
        self.lib = lib
        pygame.init()
        pygame.joystick.init()
        self.index = lib.SDL_JoystickAttachVirtual(_GAMECONTROLLER, 6, 16, 1)
        assert self.index >= 0, lib.SDL_GetError()
        self.handle = lib.SDL_JoystickOpen(self.index)
        assert self.handle, lib.SDL_GetError()
        pygame.event.pump()

    def axis(self, axis: int, value: float) -> None:
        raw = max(-32768, min(32767, round(value * 32767)))
        assert self.lib.SDL_JoystickSetVirtualAxis(self.handle, axis, raw) == 0

    def button(self, button: int, down: bool) -> None:
        assert self.lib.SDL_JoystickSetVirtualButton(self.handle, button, int(down)) == 0

    def detach(self) -> None:
        self.lib.SDL_JoystickDetachVirtual(self.index)


@pytest.fixture
def virtual() -> Iterator[Virtual]:
    v = Virtual(_sdl())
    yield v
    v.detach()
    pygame.event.pump()
    pygame.quit()


def test_axes_trigger_and_button_arrive_as_sdl_events(virtual: Virtual) -> None:
    with PygameGamepad(virtual.index, clock=lambda: 1.5) as pad:
        virtual.axis(0, 0.5)
        virtual.axis(5, 1.0)  # trigger fully pulled
        virtual.button(3, True)
        s = pad.read()
        assert s.stick == pytest.approx(0.5, abs=1e-3)
        assert s.trigger == pytest.approx(1.0, abs=1e-3)
        assert s.mode_pressed
        assert s.stamp == 1.5
        virtual.axis(5, -1.0)  # released
        virtual.button(3, False)
        s = pad.read()
        assert s.trigger == pytest.approx(0.0, abs=1e-3)
        assert not s.mode_pressed


def test_mapping_inverts_and_moves_axes(virtual: Virtual) -> None:
    mapping = GamepadMapping(stick_axis=2, invert_stick=True, trigger_axis=4, mode_button=None)
    with PygameGamepad(virtual.index, mapping) as pad:
        virtual.axis(2, 0.25)
        virtual.axis(4, 0.0)
        s = pad.read()
        assert s.stick == pytest.approx(-0.25, abs=1e-3)
        assert s.trigger == pytest.approx(0.5, abs=1e-3)


def test_disconnect_raises(virtual: Virtual) -> None:
    pad = PygameGamepad(virtual.index)
    pad.read()
    virtual.detach()
    with pytest.raises(GamepadDisconnectedError):
        pad.read()
    with pytest.raises(GamepadDisconnectedError):
        pad.read()
    pad.close()


def test_missing_gamepad_raises() -> None:
    pygame.init()
    try:
        with pytest.raises(GamepadDisconnectedError):
            PygameGamepad(pygame.joystick.get_count() + 3)
    finally:
        pygame.quit()


def test_an_axis_beyond_its_range_is_not_clamped_to_full(virtual: Virtual) -> None:
    # An axis past the mapping's full-trigger value: a broken reading, never full trigger.
    mapping = GamepadMapping(trigger_rest=-1.0, trigger_full=0.5)
    with PygameGamepad(virtual.index, mapping) as pad:
        virtual.axis(5, 1.0)
        s = pad.read()
        assert s.trigger == pytest.approx(2.0 / 1.5, abs=1e-3)  # for the controller to refuse
        virtual.axis(5, 0.5)
        assert pad.read().trigger == 1.0
