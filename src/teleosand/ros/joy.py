"""From a ``sensor_msgs/Joy`` message's axes and buttons to stick, trigger and mode button.

The defaults follow the ROS ``joy`` driver (``joy_node``) with a DualShock 4 under Linux's
``hid-sony`` driver: ``joy_node`` negates the kernel's axes, so the left stick reads +1 when
pushed *left*, and the triggers rest at +1 and read -1 fully pulled (axes 2 and 5);
buttons 0..3 are cross, circle, triangle, square.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..control import axis_reading
from ..errors import InvalidParameterError, MalformedMessageError

__all__ = ["JoyMapping", "JoyReader", "MalformedMessageError"]


@dataclass(frozen=True, slots=True)
class JoyMapping:
    """Which Joy axes and buttons do what.

    Parameters
    ----------
    stick_axis : int
        Axis that moves the sander (left stick, horizontal).
    invert_stick : bool
        Whether to flip the axis's sign so that positive moves along +axis of travel;
        true for ``joy_node``, whose left stick reads +1 pushed left.
    trigger_axis : int
        Axis of the depth/force trigger (R2 is axis 5 under ``joy_node``).
    trigger_rest, trigger_full : float
        The trigger axis's values released and fully pulled.
    mode_button : int or None
        Button that toggles depth control and constant force (triangle, 2); None: none.

    Examples
    --------
    >>> JoyMapping().trigger_rest, JoyMapping().trigger_full
    (1.0, -1.0)
    """

    stick_axis: int = 0
    invert_stick: bool = True
    trigger_axis: int = 5
    trigger_rest: float = 1.0
    trigger_full: float = -1.0
    mode_button: int | None = 2

    def __post_init__(self) -> None:
        for name in ("stick_axis", "trigger_axis"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise InvalidParameterError(f"joy/{name}", value, "an axis index >= 0")
        b = self.mode_button
        if b is not None and (isinstance(b, bool) or not isinstance(b, int) or b < 0):
            raise InvalidParameterError("joy/mode_button", b, "a button index >= 0, or -1: none")
        rest, full = float(self.trigger_rest), float(self.trigger_full)
        if not (math.isfinite(rest) and math.isfinite(full) and rest != full):
            raise InvalidParameterError(
                "joy/trigger_full", full, f"finite and different from trigger_rest = {rest!r}"
            )
        object.__setattr__(self, "trigger_rest", rest)
        object.__setattr__(self, "trigger_full", full)


class JoyReader:
    """Reads stick, trigger and mode button from Joy axes and buttons, per a mapping.

    The Linux joystick API reports a trigger axis as exactly 0 until it first moves, which
    ``joy_node`` passes on; with a trigger resting at +1 that would read as half pulled.
    So until the trigger axis has read anything but exactly 0.0 once, it counts as
    released (only when ``trigger_rest`` is not 0 itself).

    Parameters
    ----------
    mapping : JoyMapping

    Examples
    --------
    >>> r = JoyReader(JoyMapping())
    >>> r.read([0.0] * 6, [0] * 4)  # startup: trigger axis still at the kernel's 0
    (0.0, 0.0, False)
    >>> r.read([-0.5, 0.0, 1.0, 0.0, 0.0, -1.0], [0, 0, 1, 0])  # stick right, R2 pulled
    (0.5, 1.0, True)
    """

    def __init__(self, mapping: JoyMapping) -> None:
        self.mapping = mapping
        self._trigger_moved = mapping.trigger_rest == 0.0

    def read(self, axes: Sequence[float], buttons: Sequence[int]) -> tuple[float, float, bool]:
        """``(stick, trigger, mode_pressed)``: stick -1..1, trigger 0..1.

        Values within :data:`~teleosand.control.AXIS_TOLERANCE` of their range (a driver's
        rounding) are clamped into it. Farther out, a value is passed on as it is, and a NaN
        or infinite axis as NaN: a broken reading, never full stick or full trigger, which
        the controller's watchdog rejects in the same tick and the stick mapping reads as
        a stop.

        Raises
        ------
        MalformedMessageError
            If the message has too few axes or buttons for the mapping.
        """
        m = self.mapping
        need_axes = max(m.stick_axis, m.trigger_axis) + 1
        if len(axes) < need_axes:
            raise MalformedMessageError(
                f"Joy message with {len(axes)} axes: the mapping reads axis "
                f"{need_axes - 1} (joy/stick_axis, joy/trigger_axis)"
            )
        if m.mode_button is not None and len(buttons) <= m.mode_button:
            raise MalformedMessageError(
                f"Joy message with {len(buttons)} buttons: the mapping reads button "
                f"{m.mode_button} (joy/mode_button)"
            )
        raw_stick = float(axes[m.stick_axis])
        raw_trigger = float(axes[m.trigger_axis])
        stick = axis_reading(-raw_stick if m.invert_stick else raw_stick, -1.0, 1.0)
        if raw_trigger != 0.0:
            self._trigger_moved = True
        if not self._trigger_moved:
            trigger = 0.0
        else:
            share = (raw_trigger - m.trigger_rest) / (m.trigger_full - m.trigger_rest)
            trigger = axis_reading(share, 0.0, 1.0)
        pressed = m.mode_button is not None and bool(buttons[m.mode_button])
        return stick, trigger, pressed
