"""What goes into one tick of the controller and what comes out."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from ..removal import ContactCase

__all__ = [
    "AXIS_TOLERANCE",
    "SAFE_REASONS",
    "CommandReason",
    "ControlInputs",
    "ForceCommand",
    "Mode",
    "axis_reading",
]

#: How far beyond its end a stick (-1..1) or trigger (0..1) reading may lie and still read as
#: that end: a driver's rounding, such as ``joy_node``'s -32768 / 32767. Farther out the
#: reading is broken and refused, never clamped to full stick or full trigger.
AXIS_TOLERANCE = 1e-3


def axis_reading(value: float, lo: float, hi: float) -> float:
    """A device's axis reading in ``[lo, hi]``: within :data:`AXIS_TOLERANCE`, the end.

    The one rule of every reader (ROS Joy, the pygame gamepad) and of the controller: a
    value at most ``AXIS_TOLERANCE`` beyond an end reads as that end; one farther out is
    returned as it is, and a value that is not finite as NaN, for the controller to refuse
    (``INVALID_INPUT``): never clamped to full stick or full trigger.

    Examples
    --------
    >>> axis_reading(1.0005, -1.0, 1.0), axis_reading(-0.0004, 0.0, 1.0)
    (1.0, 0.0)
    >>> axis_reading(1.5, 0.0, 1.0), axis_reading(float("inf"), -1.0, 1.0)
    (1.5, nan)
    """
    x = float(value)
    if not math.isfinite(x):
        return math.nan
    if lo - AXIS_TOLERANCE <= x <= hi + AXIS_TOLERANCE:
        return min(max(x, lo), hi) + 0.0  # + 0.0: no -0.0 in logs
    return x


class Mode(enum.Enum):
    """What the trigger sets: the average depth (depth control) or the force."""

    DEPTH = "depth"
    FORCE = "force"
    #: The depth under the pad is what remains of the excess over the nominal surface
    #: (``ControllerConfig.surface``), at most the trigger's share of the maximum depth.
    SURFACE = "surface"


class CommandReason(enum.Enum):
    """Why the force command is what it is."""

    #: The removal law: the force that removes the trigger's share of the maximum depth.
    DEPTH_CONTROL = "depth-control"
    #: Constant-force mode: the trigger's share of the maximum force.
    CONSTANT_FORCE = "constant-force"
    #: Depth mode with the sander held still: the constant force of constant-force mode
    #: (thesis sec. 5.2, footnote 1).
    STATIONARY = "stationary"
    #: The trigger is released: zero force, the force unit lifts the pad.
    HOVER = "hover"
    #: No input has arrived yet.
    NO_INPUT = "no-input"
    #: The inputs are older than the watchdog's age.
    STALE_INPUT = "stale-input"
    #: An input is NaN, infinite, out of range, too large for a float, stamped further in
    #: the future than ``max_future``, the clock stepped back, or the law rejected it.
    INVALID_INPUT = "invalid-input"
    #: The measured orbital speed is below ``min_orbital_speed``: the sander is stalling,
    #: and pressing harder would only stall it further.
    SANDER_STALLED = "sander-stalled"
    #: The pad hangs over the part's end beyond ``max_overhang``: zero force, the pad lifts.
    OFF_PART = "off-part"
    #: To-surface mode: the removal law's force for the depth that remains under the pad.
    TO_SURFACE = "to-surface"
    #: To-surface mode with nothing left to remove under the pad, or a next tick that would
    #: take the surface below the tolerance: zero force, the pad lifts.
    SURFACE_REACHED = "surface-reached"
    #: To-surface mode without a known excess under the pad (a hole in the map, the pad off
    #: the map, a map older than its limit, no position, no map): zero force, the pad lifts.
    SURFACE_UNKNOWN = "surface-unknown"


#: Reasons whose command is the safe state, zero force.
SAFE_REASONS = frozenset(
    {
        CommandReason.HOVER,
        CommandReason.NO_INPUT,
        CommandReason.STALE_INPUT,
        CommandReason.INVALID_INPUT,
        CommandReason.SANDER_STALLED,
        CommandReason.OFF_PART,
        CommandReason.SURFACE_REACHED,
        CommandReason.SURFACE_UNKNOWN,
    }
)


@dataclass(frozen=True, slots=True)
class ControlInputs:
    """Everything one tick of the controller reads, in SI units.

    The fields are not checked here: whatever arrives from the robot, the part model and
    the gamepad is handed to :meth:`TeleopController.step`, whose watchdog judges it.

    Attributes
    ----------
    velocity : tuple of float
        Measured tool velocity over the part ``(vx, vy)`` in the part frame, m/s.
    k1, k2 : float
        Principal curvatures at the tool, 1/m, ``k1 >= k2``, positive where convex.
    k2_direction : tuple of float or float
        The principal direction of ``k2`` in the part frame: a unit vector ``(ex, ey)``, or
        its angle from the x axis, rad.
    trigger : float
        The operator's trigger, 0 (released) to 1 (pulled fully).
    mode : Mode
    stamp : float
        When the oldest of these values was measured, s, on the controller's clock.
    orbital_speed : float or None
        Measured orbital speed of the sander, rad/s; None uses the sander preset's.
    stick : float or None
        The operator's stick, -1..1, which moves the sander; None where it is not known.
        It does not set the force, but a broken reading makes the whole input invalid.
    stamps : tuple of (str, float)
        Each source's own stamp by name (``("operator", 12.3)``), s, on the controller's
        clock. The watchdog judges every one on its own, besides ``stamp``: the oldest
        cannot hide one stamped in the future.
    commanded_velocity : tuple of float or None
        The operator's newest velocity command to the robot ``(vx, vy)``, m/s, which the
        robot executes some delay later: the stationary detector's lead on the robot
        (:class:`~teleosand.control.MotionCueDetector`). None when unknown; the detector
        then falls back to the measured speed.
    command_stamp : float or None
        When ``commanded_velocity`` was issued, s, on the controller's clock; None: at the
        tick.
    edge_distance : float or None
        Signed distance from the pad centre to the nearer end of the part, m, positive while
        the centre is on the part (:meth:`~teleosand.parts.Part.end_distance` at the tool);
        None where no edge is known (the part is taken to go on under the whole pad).
    edge_normal : tuple of float or None
        That end's outward unit normal in the part frame; None takes it along the
        direction of travel (an end met head on).
    moments : tuple of float or None
        The measured moments ``(M_x, M_y)`` of the contact pressure on the pad about the pad
        face's centre, N m, about the part frame's x and y axes (as ``velocity``), z out of
        the part into the tool (the conventions of :mod:`teleosand.removal.tilt`;
        :func:`~teleosand.removal.tilt.pad_load_from_wrench` moves a sensor's wrench to the
        face). Read with ``ControllerConfig.moments = "measured"``; the source's stamp goes
        in ``stamps`` (as ``"moments"``).
    tilt : tuple of float or None
        The measured tilt ``(tilt_x, tilt_y)`` of the pad relative to the part's tangent
        plane about the part frame's x and y axes, rad; read with ``moments = "tilt"`` and
        no fixed tilt.
    position : tuple of float or None
        The pad centre ``(x, y)`` in the part frame, m: where the to-surface mode looks up
        what remains (:attr:`Mode.SURFACE`); None where it is not known.
    """

    velocity: tuple[float, float]
    k1: float
    k2: float
    k2_direction: tuple[float, float] | float
    trigger: float
    mode: Mode
    stamp: float
    orbital_speed: float | None = None
    stick: float | None = None
    stamps: tuple[tuple[str, float], ...] = ()
    commanded_velocity: tuple[float, float] | None = None
    command_stamp: float | None = None
    edge_distance: float | None = None
    edge_normal: tuple[float, float] | None = None
    moments: tuple[float, float] | None = None
    tilt: tuple[float, float] | None = None
    position: tuple[float, float] | None = None


@dataclass(frozen=True, slots=True)
class ForceCommand:
    """The force command of one tick and why.

    Attributes
    ----------
    t : float
        Tick time, s.
    force : float
        Force to command, N: 0 (pad lifted) or within the force unit's range.
    reason : CommandReason
    requested : float
        The strategy's force before the range and slew limits, N (0 in a safe state).
    stationary : float
        The stationary detector's value, 0..1: its decision (1 or 0) from the operator's
        commands, else the thesis mixture's filtered probability.
    case : ContactCase or None
        Contact case of the law's solution (depth control only).
    saturated : bool
        Whether the range limits changed the force.
    slew_limited : bool
        Whether the slew-rate limit changed the force.
    detail : str
        For a fault, which input was wrong and how.
    model_limited : bool
        Whether the pad model's bound lowered the force: the largest force whose pad
        compression stays within ``sander.max_compression`` at the measured curvature.
    tilted : bool
        Whether the tilted pad's law gave the force (``ControllerConfig.moments`` not
        ``"none"``); False where it fell back to the level law, which ``detail`` says.
    """

    t: float
    force: float
    reason: CommandReason
    requested: float = 0.0
    stationary: float = 0.0
    case: ContactCase | None = None
    saturated: bool = False
    slew_limited: bool = False
    detail: str = ""
    model_limited: bool = False
    tilted: bool = False

    @property
    def safe(self) -> bool:
        """Whether this is the safe state (zero force, pad lifted)."""
        return self.reason in SAFE_REASONS

    @property
    def fault(self) -> bool:
        """Whether the watchdog forced the safe state (anything but a released trigger or
        the surface reached)."""
        return self.safe and self.reason not in (
            CommandReason.HOVER,
            CommandReason.SURFACE_REACHED,
        )
