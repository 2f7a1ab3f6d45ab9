"""Configuration of the teleoperation controller: frozen, validated, SI units."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..checks import at_least
from ..errors import InvalidParameterError, ParameterOutOfRangeError
from ..removal import PadRotationSpeed, Preston, RoundPad, Sander, Tool
from ..removal.law import WidthModel
from ..removal.tool import BeltMotion, OrbitalMotion, RectangularPad, RotaryMotion
from ..removal.wear import TimeWear, VolumeWear, WearModel, check_used
from .detector import MotionCueDetector, StationaryDetector, load_default_detector
from .surface import SurfaceTarget

__all__ = [
    "MOMENT_SOURCES",
    "STATIONARY_METHODS",
    "TRIGGER_SCALES",
    "ControllerConfig",
    "TriggerScale",
]

#: The stationary detectors: the operator's commands checked against the measurement
#: (:class:`~teleosand.control.MotionCueDetector`), or the thesis's mixture (sec. 5.2).
STATIONARY_METHODS = ("cues", "thesis")

#: Where the pad's moments come from: none (the level law), measured each tick
#: (:attr:`ControlInputs.moments <teleosand.control.ControlInputs.moments>`), or a tilt held
#: fixed (``ControllerConfig.tilt``) or measured each tick (``ControlInputs.tilt``).
MOMENT_SOURCES = ("none", "measured", "tilt")


@dataclass(frozen=True, slots=True)
class TriggerScale:
    """What a fully pulled trigger asks for; the trigger scales it linearly.

    Parameters
    ----------
    max_depth : float
        Average depth at full trigger in depth mode, m.
    max_force : float
        Force at full trigger in constant-force mode, N; also the constant force applied in
        depth mode while the sander is stationary (thesis sec. 5.2, footnote 1).
    """

    max_depth: float
    max_force: float

    def __post_init__(self) -> None:
        for name, unit in (("max_depth", "m"), ("max_force", "N")):
            x = float(getattr(self, name))
            if not (math.isfinite(x) and x > 0.0):
                raise ParameterOutOfRangeError(f"targets.{name}", x, f"finite and > 0 {unit}")
            object.__setattr__(self, name, x)


#: The thesis's trigger maxima (sec. 6.1): the constant-curvature part and the
#: variable-curvature part of the physical experiment.
TRIGGER_SCALES: dict[str, TriggerScale] = {
    "ch6-constant": TriggerScale(10e-6, 18.5),
    "ch6-variable": TriggerScale(1.2e-6, 20.0),
}


@dataclass(frozen=True, slots=True)
class ControllerConfig:
    """Everything the controller needs besides its inputs.

    Parameters
    ----------
    tool : Tool or Sander
        The abrasive tool (:class:`~teleosand.removal.Tool`); a :class:`Sander` is its round
        orbital tool (:meth:`Tool.from_sander <teleosand.removal.Tool.from_sander>`), and
        :attr:`sander` gives it back. A round orbital tool uses the round law
        (:class:`~teleosand.removal.BoundLaw`), any other the tool law
        (:class:`~teleosand.removal.ToolLaw`).
    preston : Preston
    targets : TriggerScale
        Full-trigger depth and force; ch. 6's constant-curvature part (10 um, 18.5 N).
    min_force, max_force : float
        The force unit's range in contact, N. Contact commands are clamped into it; only the
        safe state commands 0. The default 60 N covers the 43 N that depth control asks on
        the fully constrained part of Table 4.1 at 0.134 m/s (the thesis does not state the
        ACF's range).
    slew_rate : float
        Bound on the change of a contact command, N/s. Touch-down starts at ``min_force``
        and lift-off to 0 is immediate (see :class:`TeleopController`).
    trigger_release : float
        Trigger values up to this (0..1) count as released: hover.
    max_input_age : float
        The watchdog's age, s: older inputs are stale.
    max_future : float
        How far (s) any input's own stamp may lie ahead of the tick's time (clock jitter,
        two hosts' clocks a little apart) before it is invalid. A stamp in the future
        would keep that input fresh for as long beyond ``max_input_age``: it must be
        below it, and should be well under it (5 ms by default).
    max_speed : float
        Measured speeds above this (m/s) are invalid: the sander cannot move that fast.
    max_curvature : float
        Curvatures larger in magnitude (1/m) are invalid (a 10 mm radius by default).
    max_orbital_speed : float
        Measured orbital speeds above this (rad/s) are invalid (12 000 rpm is 1257 rad/s).
    stationary_tau : float
        Time constant of the stationary-probability filter, s (thesis sec. 5.2).
    stationary_threshold : float
        The sander is stationary while the filtered probability exceeds this.
    detector : StationaryDetector or None
        The thesis's mixture: the ``"thesis"`` method, and the ``"cues"`` method's fallback
        while no operator command is known. The package's default; None disables
        stationary detection.
    width : {"exact", "thesis"}
        Removal-width model of the law (where the pad hangs over an end, the exact width of
        the cut contact is used whatever this says).
    max_slew_gap : float
        The longest gap between ticks that the slew limit counts, s: after a longer one (a
        stalled loop, a slow loop) a command changes by at most ``slew_rate *
        max_slew_gap``, not by the rate times the gap. The default 20 ms leaves the
        60 Hz virtual station and faster loops their full slew rate.
    min_orbital_speed : float
        Measured orbital speeds below this (rad/s) are a stalling sander: the safe state
        (``SANDER_STALLED``), not the larger force the law asks for at a lower speed. The
        default 100 rad/s (955 rpm) is under a third of the thesis sander's 350 rad/s.
    law_orbital_floor : float
        Share of the sander's nominal orbital speed (``sander.orbital_speed``), 0 to 1, down
        to which depth control compensates a slower sander with more force. The law's
        abrasive speed scales with the orbital speed, so it would ask for ever more force as
        the sander slows; but a sander slows under load, and pressing harder slows it more.
        Below the floor the law works at the floor's speed: the force stays that of a sander
        at the floor (at most 1/0.8 = 1.25 times the depth's worth at the default 0.8, a
        droop a loaded sander shows), the sander removes less, and the command's ``detail``
        names it. 1 compensates nothing.
    stationary_method : {"cues", "thesis"}
        ``"cues"``: the operator's commands, which lead the robot, checked against the
        measured velocity (``cues``); ``"thesis"``: the mixture on the measured speed alone.
        On held-out operator sessions the cues reach precision 0.99 at recall 1.0 and flag
        no reversal, where the mixture reaches precision 0.57-0.73 and flags nearly all
        (``scripts/detector_study.py``; see the controller's documentation page).
    cues : MotionCueDetector
        The ``"cues"`` method's parameters; ``cues.command_lead`` must be the robot's delay
        behind its commands (250 ms by default, App. A).
    max_overhang : float
        Share of the pad's diameter, 0 to 1, that may hang over the part's end; beyond it the
        controller commands the safe state (:attr:`CommandReason.OFF_PART
        <teleosand.control.CommandReason.OFF_PART>`). The thesis allows 30 % (ch. 5). The
        cut contact at an end is that of a round pad: other tools take no part's end (an
        input ``edge_distance`` is refused), and ``max_overhang`` does not apply to them.
    pad_orientation : float or None
        For a rectangular pad: the angle (rad) from the part frame's x axis to the pad's
        length axis, held by the robot while the tool travels; each tick's angle to the
        travel is then ``pad_orientation`` less the direction of the measured velocity. None
        (the default) takes the tool's ``RectangularPad.angle`` as fixed relative to the
        travel, whatever the direction. A round pad takes None.
    moments : {"none", "measured", "tilt"}
        ``"none"`` (the default): the level law. ``"measured"``: the inputs carry the two
        moments about the pad face (:attr:`ControlInputs.moments
        <teleosand.control.ControlInputs.moments>`) and depth control asks the tilted pad's
        force (:func:`~teleosand.removal.force_for_depth_tilted`). ``"tilt"``: the pad is
        held at a tilt, ``tilt`` if given, else each tick's ``ControlInputs.tilt``. Tilted
        laws need an orbital or belt tool (a speed constant over the pad).
    tilt : (float, float) or None
        A fixed tilt ``(tilt_x, tilt_y)`` of the pad relative to the part's tangent plane,
        about the part frame's x and y axes, rad, with ``moments="tilt"``.
    wear : VolumeWear or TimeWear or None
        The sheet's wear (:mod:`teleosand.removal.wear`): the controller tracks the sheet's
        state from its own commands (Preston's volume ``k_p F v dt`` of each tick's force
        held since the last, at the measured speed) and asks the law in depth mode for
        ``depth / eta``, exact on every surface since the removal is linear in ``k_p``.
        None (the default): a sheet that does not wear. Needs an abrasive speed constant
        over the pad (an orbital pad that does not turn, or a belt).
    paper_used : float
        The sheet's state at start (m^3 removed for :class:`~teleosand.removal.VolumeWear`,
        s of sanding for :class:`~teleosand.removal.TimeWear`); 0 for a fresh sheet.
        :meth:`TeleopController.paper_changed
        <teleosand.control.TeleopController.paper_changed>` sets it again.
    surface : SurfaceTarget or None
        The excess over the nominal surface and the tolerance below it never to cross, for
        :attr:`Mode.SURFACE <teleosand.control.Mode.SURFACE>`: the controller tracks its
        own removal on the map's grid (:class:`~teleosand.control.RemovalTracker`) and asks
        for the depth that remains under the pad. Needs a round orbital pad whose abrasive
        speed is constant over it, and the level law (``moments = "none"``).
    force_response : float
        Time constant of the force unit's first-order response to a command, s
        (``1 / (2 pi bandwidth)``: 26.5 ms for the thesis's 6 Hz unit, App. A); 0 (the
        default): it presses with each command at once. With a surface target the
        controller tracks the force the unit presses by this model, and keeps the decay
        after a lift in its look-ahead on the tolerance. A unit that cannot press lightly
        is told by ``min_force``.

    Examples
    --------
    >>> cfg = ControllerConfig(Sander(0.0285, 0.0047, 350.0, 672e3, 0.009), Preston(1.362e-9))
    >>> cfg.targets.max_depth, cfg.slew_rate, cfg.max_input_age
    (1e-05, 500.0, 0.1)
    >>> cfg.max_slew_gap, cfg.min_orbital_speed
    (0.02, 100.0)
    """

    tool: Tool | Sander
    preston: Preston
    targets: TriggerScale = TRIGGER_SCALES["ch6-constant"]
    min_force: float = 0.0
    max_force: float = 60.0
    slew_rate: float = 500.0
    trigger_release: float = 0.05
    max_input_age: float = 0.1
    max_future: float = 0.005
    max_speed: float = 1.0
    max_curvature: float = 100.0
    max_orbital_speed: float = 2000.0
    stationary_tau: float = 0.05
    stationary_threshold: float = 0.5
    detector: StationaryDetector | None = field(default_factory=load_default_detector)
    width: WidthModel = "exact"
    max_slew_gap: float = 0.02
    min_orbital_speed: float = 100.0
    law_orbital_floor: float = 0.8
    stationary_method: str = "cues"
    cues: MotionCueDetector = field(default_factory=MotionCueDetector)
    max_overhang: float = 0.3
    pad_orientation: float | None = None
    moments: str = "none"
    tilt: tuple[float, float] | None = None
    wear: WearModel | None = None
    paper_used: float = 0.0
    surface: SurfaceTarget | None = None
    force_response: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.tool, Sander):
            object.__setattr__(self, "tool", Tool.from_sander(self.tool))
        if not isinstance(self.tool, Tool):
            raise InvalidParameterError("tool", self.tool, "a Tool or a Sander")
        if not isinstance(self.preston, Preston):
            raise InvalidParameterError("preston", self.preston, "a Preston")
        if not isinstance(self.targets, TriggerScale):
            raise InvalidParameterError("targets", self.targets, "a TriggerScale")
        object.__setattr__(self, "min_force", at_least("min_force", self.min_force, "N"))
        object.__setattr__(
            self,
            "max_force",
            at_least("max_force", self.max_force, "N", self.min_force, strict=True),
        )
        if self.targets.max_force > self.max_force:
            raise ParameterOutOfRangeError(
                "targets.max_force", self.targets.max_force, f"<= max_force = {self.max_force} N"
            )
        for name, unit in (
            ("slew_rate", "N/s"),
            ("max_input_age", "s"),
            ("max_speed", "m/s"),
            ("max_curvature", "1/m"),
            ("max_orbital_speed", "rad/s"),
            ("stationary_tau", "s"),
            ("max_slew_gap", "s"),
            ("min_orbital_speed", "rad/s"),
        ):
            object.__setattr__(self, name, at_least(name, getattr(self, name), unit, strict=True))
        if not self.min_orbital_speed < self.max_orbital_speed:
            raise ParameterOutOfRangeError(
                "min_orbital_speed",
                self.min_orbital_speed,
                f"< max_orbital_speed = {self.max_orbital_speed} rad/s",
            )
        object.__setattr__(self, "max_future", at_least("max_future", self.max_future, "s"))
        if not self.max_future < self.max_input_age:  # it keeps an input fresh that much longer
            raise ParameterOutOfRangeError(
                "max_future",
                self.max_future,
                f"< max_input_age = {self.max_input_age} s (a stamp that far ahead stays fresh "
                "that much longer)",
            )
        floor = at_least("law_orbital_floor", self.law_orbital_floor, "", strict=True)
        if floor > 1.0:
            raise ParameterOutOfRangeError(
                "law_orbital_floor", floor, "> 0 and <= 1 (a share of the nominal orbital speed)"
            )
        object.__setattr__(self, "law_orbital_floor", floor)
        for name in ("trigger_release", "stationary_threshold"):
            x = float(getattr(self, name))
            if not 0.0 <= x < 1.0:
                raise ParameterOutOfRangeError(name, x, "in [0, 1)")
            object.__setattr__(self, name, x)
        if self.detector is not None and not isinstance(self.detector, StationaryDetector):
            raise InvalidParameterError("detector", self.detector, "a StationaryDetector or None")
        if self.width not in ("exact", "thesis"):
            raise InvalidParameterError("width", self.width, "'exact' or 'thesis'")
        if self.stationary_method not in STATIONARY_METHODS:
            raise InvalidParameterError(
                "stationary_method", self.stationary_method, "'cues' or 'thesis'"
            )
        if not isinstance(self.cues, MotionCueDetector):
            raise InvalidParameterError("cues", self.cues, "a MotionCueDetector")
        overhang = at_least("max_overhang", self.max_overhang, "")
        if overhang >= 1.0:
            raise ParameterOutOfRangeError(
                "max_overhang", overhang, ">= 0 and < 1 (a share of the pad diameter)"
            )
        object.__setattr__(self, "max_overhang", overhang)
        self._check_tool()
        self._check_wear()
        self._check_surface()
        object.__setattr__(
            self, "force_response", at_least("force_response", self.force_response, "s")
        )

    def _check_surface(self) -> None:
        """A to-surface target the controller can track: a round orbital pad, level."""
        if self.surface is None:
            return
        if not isinstance(self.surface, SurfaceTarget):
            raise InvalidParameterError("surface", self.surface, "a SurfaceTarget or None")
        tool = self.tool
        assert isinstance(tool, Tool)
        kind = tool.kind
        if not (
            tool.is_round_orbital
            and isinstance(kind, OrbitalMotion)
            and not isinstance(kind.speed_model, PadRotationSpeed)
        ):
            raise InvalidParameterError(
                "surface",
                f"{type(tool.shape).__name__} {type(kind).__name__}",
                "a round orbital pad whose abrasive speed is constant over it (the tracked "
                "removal is the simulator's kernel for that pad)",
            )
        if self.moments != "none":
            raise InvalidParameterError(
                "moments", self.moments, "'none' with a surface target (the tracked pressure "
                "is the level pad's)",
            )  # fmt: skip

    def _check_wear(self) -> None:
        """A wear model the controller can track, and the sheet's state at start."""
        if self.wear is None:
            used = at_least("paper_used", self.paper_used, "")
            if used != 0.0:
                raise InvalidParameterError(
                    "paper_used", used, "0 without a wear model (give wear= for the sheet)"
                )
            object.__setattr__(self, "paper_used", used)
            return
        if not isinstance(self.wear, VolumeWear | TimeWear):
            raise InvalidParameterError("wear", self.wear, "a VolumeWear, a TimeWear or None")
        kind = self.tool.kind if isinstance(self.tool, Tool) else None
        if isinstance(kind, RotaryMotion) or (
            isinstance(kind, OrbitalMotion) and kind.pad_speed > 0.0
        ):
            raise InvalidParameterError(
                "wear",
                self.wear.label,
                "None for this tool: the sheet's volume rate needs an abrasive speed constant "
                "over the pad (an orbital pad that does not turn, or a belt)",
            )
        object.__setattr__(self, "paper_used", check_used(self.wear, self.paper_used))

    def _check_tool(self) -> None:
        """What the tool allows: the thesis's width model, orientation, tilted law."""
        tool = self.tool
        assert isinstance(tool, Tool)
        if self.width != "exact" and not tool.is_round_orbital:
            raise InvalidParameterError(
                "width", self.width, "'exact' for this tool (the thesis's width is a round pad's)"
            )
        if self.pad_orientation is not None:
            if not isinstance(tool.shape, RectangularPad):
                raise InvalidParameterError(
                    "pad_orientation",
                    self.pad_orientation,
                    "absent (None) for a round pad: it has no orientation to hold",
                )
            angle = float(self.pad_orientation)
            if not math.isfinite(angle):
                raise ParameterOutOfRangeError("pad_orientation", angle, "a finite angle in rad")
            object.__setattr__(self, "pad_orientation", angle)
        if self.moments not in MOMENT_SOURCES:
            raise InvalidParameterError("moments", self.moments, "'none', 'measured' or 'tilt'")
        if self.tilt is not None:
            if self.moments != "tilt":
                raise InvalidParameterError(
                    "tilt",
                    self.tilt,
                    "absent (None) unless moments = 'tilt' (a fixed tilt of the pad)",
                )
            try:
                tx, ty = (float(x) for x in self.tilt)
            except (TypeError, ValueError):
                raise InvalidParameterError(
                    "tilt", self.tilt, "a pair of angles (about x, about y) in rad"
                ) from None
            for name, x in (("tilt_x", tx), ("tilt_y", ty)):
                if not (math.isfinite(x) and abs(x) < 0.5 * math.pi):
                    raise ParameterOutOfRangeError(
                        f"tilt.{name}", x, "finite and between -pi/2 and pi/2 rad"
                    )
            object.__setattr__(self, "tilt", (tx, ty))
        if self.moments != "none" and isinstance(tool.kind, RotaryMotion):
            raise InvalidParameterError(
                "moments",
                self.moments,
                "'none' for a rotary tool (the tilted pad's law needs an abrasive speed "
                "constant over the pad: an orbital or belt tool)",
            )
        if (
            self.moments != "none"
            and isinstance(tool.kind, OrbitalMotion)
            and tool.kind.pad_speed > 0.0
        ):
            raise InvalidParameterError(
                "moments",
                self.moments,
                "'none' for a rotating random-orbital pad (its abrasive speed varies over "
                "the pad; the tilted law needs it constant)",
            )

    @property
    def sander(self) -> Sander:
        """The round orbital :class:`Sander` of :attr:`tool`, for what needs a round pad.

        Raises
        ------
        InvalidParameterError
            If the tool is not a round orbital sander.
        """
        tool = self.tool
        assert isinstance(tool, Tool)
        if not tool.is_round_orbital:
            raise InvalidParameterError(
                "tool",
                _described(tool),
                "a round orbital sander here (this needs the round pad's law), e.g. the "
                "preset 'thesis-curved' or 'thesis-flat'",
            )
        return tool.as_sander()

    @property
    def drive_speed(self) -> float | None:
        """The tool's nominal drive speed, rad/s, that a measured ``orbital_speed`` compares
        with: the orbital speed of an orbital tool, the spindle speed of a rotary tool; None
        for a belt, whose speed (m/s) is no angular speed."""
        tool = self.tool
        assert isinstance(tool, Tool)
        kind = tool.kind
        if isinstance(kind, OrbitalMotion):
            return kind.orbital_speed
        if isinstance(kind, RotaryMotion):
            return kind.spindle_speed
        assert isinstance(kind, BeltMotion)
        return None

    @property
    def pad_reach(self) -> float:
        """How far the pad reaches from its centre, m: the round pad's radius, a rectangle's
        half-diagonal (a part's end nearer than this is under the pad)."""
        tool = self.tool
        assert isinstance(tool, Tool)
        shape = tool.shape
        if isinstance(shape, RectangularPad):
            return 0.5 * math.hypot(shape.length, shape.width)
        return shape.radius

    @property
    def pad_radius(self) -> float | None:
        """The round pad's radius, m; None for a rectangular pad."""
        tool = self.tool
        assert isinstance(tool, Tool)
        shape = tool.shape
        return shape.radius if isinstance(shape, RoundPad) else None

    def is_fresh(self, age: float) -> bool:
        """Whether an input ``age`` s old passes the watchdog's freshness rule.

        Fresh is at most ``max_input_age`` old and at most ``max_future`` ahead (a negative
        age); a NaN age is not fresh. The controller judges every stamp by it, and the loop
        its motion, so that an operator the controller refuses does not drive the robot.

        Examples
        --------
        >>> cfg = ControllerConfig(Sander(0.0285, 0.0047, 350.0, 672e3, 0.009), Preston(1.3e-9))
        >>> cfg.is_fresh(0.05), cfg.is_fresh(0.2), cfg.is_fresh(-0.002), cfg.is_fresh(-3.0)
        (True, False, True, False)
        """
        return -self.max_future <= age <= self.max_input_age


def _described(tool: Tool) -> str:
    """The tool in words, for messages: ``"a 114 x 102 mm rectangular orbital pad"``."""
    shape = tool.shape
    kind = {OrbitalMotion: "orbital", RotaryMotion: "rotary", BeltMotion: "belt"}[type(tool.kind)]
    if isinstance(shape, RectangularPad):
        size = f"{shape.length * 1e3:.4g} x {shape.width * 1e3:.4g} mm rectangular"
    else:
        size = f"{2e3 * shape.radius:.4g} mm round"
    return f"a {size} {kind} pad"
