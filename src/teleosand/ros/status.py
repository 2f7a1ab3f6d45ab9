"""The controller node's status: one JSON object per ``std_msgs/String`` message.

``diagnostic_msgs`` is not among the Debian 12 ROS packages this project installs, and a
status that carries the contact case, the stationary flag and the safe-state reason in one
flat object is what ``rostopic echo`` and a few lines of Python want to read. The keys:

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
``saturated``, ``slew_limited``, ``model_limited``, ``detail``
    As in :class:`~teleosand.control.ForceCommand`.
``mode``
    ``depth`` or ``force``, what the trigger sets.
``faults``, ``recent_faults``, ``last_error``
    Source or device failures so far (a malformed message, a topic not yet heard from), those
    since the previous status message, and the latest one's message (kept after recovery:
    ``recent_faults`` says whether it is current).
``ticks``, ``skipped``
    Loop ticks so far and deadlines skipped because a tick ran late.
"""

from __future__ import annotations

from typing import Any

from ..control import ForceCommand, Mode

__all__ = ["status_payload"]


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
        "detail": cmd.detail,
        "mode": None if mode is None else mode.value,
        "faults": faults,
        "recent_faults": recent_faults,
        "last_error": "" if last_error is None else f"{type(last_error).__name__}: {last_error}",
        "ticks": ticks,
        "skipped": skipped,
    }
