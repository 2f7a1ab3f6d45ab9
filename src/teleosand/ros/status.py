"""The controller node's status, three ways: JSON, numbers, diagnostics.

``~status`` (``std_msgs/String``) carries one flat JSON object, what ``rostopic echo`` and a
few lines of Python want to read; ``~status_values`` (``std_msgs/Float32MultiArray``) the
numbers of the same tick in the fixed order of :data:`STATUS_VALUES`, for ``rqt_plot``; and
``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``) a level, a message and key-values for
``rqt_robot_monitor`` and the diagnostic aggregator (:func:`diagnostic_level`,
:func:`diagnostic_values`). The JSON keys:

``t``
    Tick time, s (ROS time).
``force``, ``requested``
    Commanded and strategy-requested force, N.
``reason``
    :class:`~teleosand.control.CommandReason` value: ``depth-control``, ``constant-force``,
    ``stationary``, ``hover``, ``no-input``, ``stale-input``, ``invalid-input``,
    ``sander-stalled``, ``off-part``.
``safe``, ``fault``
    Whether the command is the safe state (zero force), and whether the watchdog forced it.
``case``
    Contact case of depth control (``flat``, ``unconstrained``, ``partially-constrained``,
    ``fully-constrained``), else null.
``stationary``, ``stationary_probability``
    Whether the sander counts as held still, and the filtered probability behind it.
``saturated``, ``slew_limited``, ``model_limited``, ``tilted``, ``detail``
    As in :class:`~teleosand.control.ForceCommand`: ``tilted`` whether the tilted pad's law
    (``~moments``) gave the force, ``detail`` why the level law served where it did not.
``mode``
    ``depth`` or ``force``, what the trigger sets.
``faults``, ``recent_faults``, ``last_error``
    Faults so far: source or device failures (a malformed message, a wrong frame, a failed
    command) and entries of the watchdog into a fault state after the inputs had been good
    (stale, invalid, a stalled sander); those since the previous status message; and the
    latest failure's message (kept after recovery: ``recent_faults`` says whether it is
    current). A topic not heard from yet is no fault: the reason is ``no-input``.
``ticks``, ``skipped``
    Loop ticks so far and deadlines skipped because a tick ran late.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..control import CommandReason, ForceCommand, Mode

__all__ = [
    "DIAGNOSTIC_ERROR",
    "DIAGNOSTIC_OK",
    "DIAGNOSTIC_WARN",
    "STATUS_VALUES",
    "diagnostic_level",
    "diagnostic_values",
    "due_on_schedule",
    "status_payload",
    "status_values",
]

#: ``diagnostic_msgs/DiagnosticStatus`` levels (the message's constants, without ROS).
DIAGNOSTIC_OK, DIAGNOSTIC_WARN, DIAGNOSTIC_ERROR = 0, 1, 2

#: The layout of ``~status_values``: ``data[i]`` is ``STATUS_VALUES[i]``; the message's one
#: dimension is labelled with these names joined by commas. ``force``, ``requested`` in N;
#: ``speed`` (the measured tool speed) in m/s; ``trigger`` and ``stationary_probability``
#: 0..1; ``stationary``, ``safe``, ``fault`` 0 or 1; ``case`` the
#: :class:`~teleosand.removal.ContactCase` value (0 flat, 1 unconstrained, 2 partially,
#: 3 fully constrained; -1 outside depth control); ``mode`` 0 depth, 1 force, 2 to-surface,
#: -1 before any operator input; ``faults`` and ``skipped`` as in the JSON; ``tick_rate`` in
#: Hz (ticks per second of the loop's clock since the previous message). Unknown values are
#: NaN.
STATUS_VALUES = (
    "force",
    "requested",
    "speed",
    "trigger",
    "stationary_probability",
    "stationary",
    "safe",
    "fault",
    "case",
    "mode",
    "faults",
    "skipped",
    "tick_rate",
)

_MODE_CODE = {Mode.DEPTH: 0.0, Mode.FORCE: 1.0, Mode.SURFACE: 2.0}
# Faults of the inputs themselves; no input yet (start-up) and a pad off the part (the
# operator's stroke) are warnings.
_ERROR_REASONS = frozenset(
    {CommandReason.STALE_INPUT, CommandReason.INVALID_INPUT, CommandReason.SANDER_STALLED}
)
_WARN_REASONS = frozenset({CommandReason.NO_INPUT, CommandReason.OFF_PART})


def status_payload(
    cmd: ForceCommand,
    *,
    threshold: float,
    mode: Mode | None,
    faults: int,
    recent_faults: int,
    last_error: BaseException | None,
    ticks: int,
    skipped: int,
) -> dict[str, Any]:
    """The status object of one tick (see the module's docstring for the keys).

    Parameters
    ----------
    cmd : ForceCommand
    threshold : float
        The stationary detector's threshold on the filtered probability.
    mode : Mode or None
        The operator's mode; None before any operator input.
    faults, recent_faults : int
    last_error : BaseException or None
    ticks, skipped : int

    Examples
    --------
    >>> from teleosand.control import CommandReason
    >>> cmd = ForceCommand(1.5, 0.0, CommandReason.STALE_INPUT, detail="operator 0.2 s old")
    >>> s = status_payload(cmd, threshold=0.5, mode=Mode.DEPTH, faults=0, recent_faults=0,
    ...                    last_error=None, ticks=10, skipped=0)
    >>> s["reason"], s["safe"], s["fault"], s["case"], s["stationary"]
    ('stale-input', True, True, None, False)
    """
    case = None
    if cmd.case is not None:
        case = cmd.case.name.lower().replace("_", "-")
    return {
        "t": cmd.t,
        "force": cmd.force,
        "requested": cmd.requested,
        "reason": cmd.reason.value,
        "safe": cmd.safe,
        "fault": cmd.fault,
        "case": case,
        "stationary": cmd.stationary > threshold,
        "stationary_probability": cmd.stationary,
        "saturated": cmd.saturated,
        "slew_limited": cmd.slew_limited,
        "model_limited": cmd.model_limited,
        "tilted": cmd.tilted,
        "detail": cmd.detail,
        "mode": None if mode is None else mode.value,
        "faults": faults,
        "recent_faults": recent_faults,
        "last_error": "" if last_error is None else f"{type(last_error).__name__}: {last_error}",
        "ticks": ticks,
        "skipped": skipped,
    }


def status_values(
    payload: Mapping[str, Any],
    cmd: ForceCommand,
    *,
    speed: float | None,
    trigger: float | None,
    tick_rate: float | None,
) -> list[float]:
    """The numbers of one status, in the order of :data:`STATUS_VALUES`.

    Parameters
    ----------
    payload : mapping
        The tick's :func:`status_payload`.
    cmd : ForceCommand
    speed : float or None
        Measured tool speed, m/s; None if unknown.
    trigger : float or None
        Trigger, 0..1; None before any operator input.
    tick_rate : float or None
        Measured loop rate, Hz.

    Examples
    --------
    >>> from teleosand.control import CommandReason
    >>> cmd = ForceCommand(1.0, 12.5, CommandReason.CONSTANT_FORCE, requested=12.5)
    >>> p = status_payload(cmd, threshold=0.5, mode=Mode.FORCE, faults=2, recent_faults=0,
    ...                    last_error=None, ticks=100, skipped=1)
    >>> dict(zip(STATUS_VALUES, status_values(p, cmd, speed=0.1, trigger=0.5,
    ...                                        tick_rate=None)))["mode"]
    1.0
    """

    def number(x: float | None) -> float:
        return math.nan if x is None else float(x)

    mode = payload["mode"]
    values = {
        "force": cmd.force,
        "requested": cmd.requested,
        "speed": number(speed),
        "trigger": number(trigger),
        "stationary_probability": cmd.stationary,
        "stationary": float(payload["stationary"]),
        "safe": float(cmd.safe),
        "fault": float(cmd.fault),
        "case": -1.0 if cmd.case is None else float(int(cmd.case)),
        "mode": -1.0 if mode is None else _MODE_CODE[Mode(mode)],
        "faults": float(payload["faults"]),
        "skipped": float(payload["skipped"]),
        "tick_rate": number(tick_rate),
    }
    return [float(values[name]) for name in STATUS_VALUES]


def diagnostic_level(cmd: ForceCommand, *, recent_faults: int, recent_skipped: int) -> int:
    """The diagnostic level of the controller: OK, WARN or ERROR.

    ERROR while the watchdog holds the safe state for a fault of the inputs (stale, invalid,
    a stalled sander); WARN before the first input, with the pad off the part, or when
    faults or skipped deadlines happened since the previous diagnostic; OK otherwise
    (a released trigger included).

    Parameters
    ----------
    cmd : ForceCommand
    recent_faults, recent_skipped : int
        Faults and skipped deadlines since the previous diagnostic.

    Examples
    --------
    >>> from teleosand.control import CommandReason
    >>> hover = ForceCommand(1.0, 0.0, CommandReason.HOVER)
    >>> diagnostic_level(hover, recent_faults=0, recent_skipped=0) == DIAGNOSTIC_OK
    True
    >>> diagnostic_level(hover, recent_faults=0, recent_skipped=3) == DIAGNOSTIC_WARN
    True
    >>> stale = ForceCommand(1.0, 0.0, CommandReason.STALE_INPUT)
    >>> diagnostic_level(stale, recent_faults=0, recent_skipped=0) == DIAGNOSTIC_ERROR
    True
    """
    if cmd.reason in _ERROR_REASONS:
        return DIAGNOSTIC_ERROR
    if cmd.reason in _WARN_REASONS or recent_faults > 0 or recent_skipped > 0:
        return DIAGNOSTIC_WARN
    return DIAGNOSTIC_OK


def diagnostic_values(
    payload: Mapping[str, Any],
    *,
    ages: Mapping[str, float | None],
    tick_rate: float | None,
    rate: float,
    clock: str,
) -> list[tuple[str, str]]:
    """The key-values of the controller's diagnostic status, as text.

    Parameters
    ----------
    payload : mapping
        The tick's :func:`status_payload`.
    ages : mapping
        Age of each input at the tick (``operator``, ``twist``, ...), s; None: not heard yet.
    tick_rate : float or None
        Measured loop rate, Hz.
    rate : float
        Configured loop rate, Hz.
    clock : str
        What paces the loop: ``wall`` or ``ros (/clock)``.

    Examples
    --------
    >>> from teleosand.control import CommandReason
    >>> cmd = ForceCommand(1.0, 0.0, CommandReason.NO_INPUT)
    >>> p = status_payload(cmd, threshold=0.5, mode=None, faults=0, recent_faults=0,
    ...                    last_error=None, ticks=3, skipped=0)
    >>> dict(diagnostic_values(p, ages={"operator": None}, tick_rate=99.96, rate=100.0,
    ...                        clock="wall"))["age operator (s)"]
    'none yet'
    """

    def text(x: Any) -> str:
        if x is None:
            return ""
        if isinstance(x, bool):
            return str(x).lower()
        if isinstance(x, float):
            return f"{x:.6g}"
        return str(x)

    out = [
        ("mode", text(payload["mode"]) or "none yet"),
        ("reason", text(payload["reason"])),
        ("detail", text(payload["detail"])),
        ("contact case", text(payload["case"]) or "none"),
        ("force (N)", text(payload["force"])),
        ("requested force (N)", text(payload["requested"])),
        ("stationary", text(payload["stationary"])),
        ("stationary probability", text(payload["stationary_probability"])),
    ]
    for name, age in ages.items():
        out.append((f"age {name} (s)", "none yet" if age is None else f"{age:.4f}"))
    out += [
        ("tick rate (Hz)", "" if tick_rate is None else f"{tick_rate:.2f}"),
        ("configured rate (Hz)", text(float(rate))),
        ("clock", clock),
        ("ticks", text(payload["ticks"])),
        ("late ticks (skipped deadlines)", text(payload["skipped"])),
        ("faults", text(payload["faults"])),
        ("last error", text(payload["last_error"])),
    ]
    return out


def due_on_schedule(next_at: float | None, t: float, period: float) -> tuple[bool, float]:
    """Whether a message on a schedule of ``period`` (s) is due at ``t`` (s), and its next time.

    The next time moves by whole periods from the previous one, so that the rate is the
    schedule's and not the ticks' (a message due part of a tick before the tick that sends it
    does not delay the next); after a stall, or a clock stepped back, it starts again from ``t``.

    Examples
    --------
    >>> next_at, sent = None, []
    >>> for k in range(100):  # 100 Hz ticks, a 10 Hz schedule
    ...     due, next_at = due_on_schedule(next_at, 0.0105 + 0.01 * k, 0.1)
    ...     if due:
    ...         sent.append(k)
    >>> len(sent), sent[:3]
    (10, [0, 10, 20])
    """
    if next_at is None or t - next_at >= period or next_at - t > period:
        return True, t + period
    if t >= next_at:
        return True, next_at + period
    return False, next_at
