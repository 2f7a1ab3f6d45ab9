"""The loop of the robot PC: operator, robot and part model in, force and motion out.

Every tick reads the operator, the robot's state and the part's curvature under the tool,
asks the :class:`~teleosand.control.TeleopController` for the force, commands it, and
commands the robot's next velocity. A source that raises (a gamepad unplugged, a part model
that fails) is not retried within the tick: the loop keeps its last good reading, whose
stamp then ages, and the controller's watchdog puts the force in the safe state once it is
older than ``max_input_age``. Motion stops too: without fresh operator input the stick
counts as released and the robot brakes.

Every tick is one row of the loop's :class:`TeleopLog`, whose columns are the fields of
:class:`Frame`: the one time-series schema of the package - of a simulated run, a ROS node's
record, and the virtual station's trials as the experiment database stores them.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from ..control import (
    CommandReason,
    ControlInputs,
    ForceCommand,
    Mode,
    TeleopController,
)
from ..devices.base import ForceUnit, Robot, RobotState
from ..errors import InvalidParameterError, NoMessageYetError
from ..parts import Part
from ..removal import ContactCase
from .operators import Motion, OperatorInput, OperatorSource

__all__ = [
    "CASES",
    "REASONS",
    "CurvatureSource",
    "Frame",
    "LocalCurvature",
    "TeleopLog",
    "TeleopLoop",
    "case_name",
]


@dataclass(frozen=True, slots=True)
class LocalCurvature:
    """The part model's answer at the tool: ``k1 >= k2`` (1/m) and the k2 direction."""

    k1: float
    k2: float
    k2_direction: tuple[float, float]


CurvatureSource = Callable[[float, float], LocalCurvature]

#: The codes of the log's ``reason`` column: indices into this tuple.
REASONS: tuple[CommandReason, ...] = tuple(CommandReason)
_REASON_INDEX = {r: float(i) for i, r in enumerate(REASONS)}
#: The contact cases; the log's ``contact_case`` column holds their values (NaN: none).
CASES: tuple[ContactCase, ...] = tuple(ContactCase)


def case_name(case: ContactCase | float | None) -> str:
    """The name of a contact case, or of its code in the log (NaN: none).

    Examples
    --------
    >>> case_name(ContactCase.PARTIALLY_CONSTRAINED), case_name(1.0), case_name(math.nan)
    ('partially_constrained', 'unconstrained', '')
    """
    if case is None or (not isinstance(case, ContactCase) and math.isnan(case)):
        return ""
    return ContactCase(int(case)).name.lower()


@dataclass(frozen=True, slots=True)
class Frame:
    """One tick of the loop: one row of its log, by name, in SI units.

    The fields, in this order, are :attr:`TeleopLog.COLUMNS`. NaN marks a value the loop did
    not have (no operator input yet, a source that failed).

    Attributes
    ----------
    t : float
        Tick time, s.
    stick : float
        The stick deflection the motion was asked for, -1..1 (for a pointer, the deflection
        that follows it).
    target_x : float
        The pointer position the stick follows, m; NaN with a stick.
    trigger : float
        The operator's trigger, 0..1.
    mode_depth : float
        1 in depth control, 0 in constant-force mode.
    command_vx, command_vy : float
        The robot's velocity command, m/s.
    x, y : float
        The tool's measured position on the part, m.
    vx, vy : float
        Its measured velocity, m/s.
    k1, k2 : float
        The principal curvatures at the tool, 1/m.
    force_command : float
        The force commanded, N.
    force_requested : float
        The strategy's force before the limits, N.
    force_measured : float
        The force unit's measurement, N.
    reason : str
        Why the force is what it is (a :class:`~teleosand.control.CommandReason` value).
    contact_case : str
        The contact of the force on the part (:func:`case_name`): the law's solution in
        depth control; in the virtual station, the simulated contact of every frame; ``""``
        where none is known or the pad is lifted.
    stationary : bool
        Whether the stationary detector judged the sander stationary.
    stationary_p : float
        The detector's filtered probability of "stationary", 0..1.
    faults : int
        Source reads and device commands that have raised so far.
    """

    t: float
    stick: float
    target_x: float
    trigger: float
    mode_depth: float
    command_vx: float
    command_vy: float
    x: float
    y: float
    vx: float
    vy: float
    k1: float
    k2: float
    force_command: float
    force_requested: float
    force_measured: float
    reason: str
    contact_case: str
    stationary: bool
    stationary_p: float
    faults: int

    @classmethod
    def from_row(cls, row: tuple[float, ...]) -> Frame:
        """A :class:`TeleopLog` row (codes and flags as floats) by name."""
        values: list[Any] = list(row)
        values[_REASON] = REASONS[int(row[_REASON])].value
        values[_CASE] = case_name(row[_CASE])
        values[_STATIONARY] = bool(row[_STATIONARY])
        values[_FAULTS] = int(row[_FAULTS])
        return cls(*values)

    def row(self) -> tuple[Any, ...]:
        """The values in the order of :attr:`TeleopLog.COLUMNS`."""
        return tuple(getattr(self, name) for name in TeleopLog.COLUMNS)


@dataclass
class TeleopLog:
    """The loop's time series, one entry per tick (SI units); see :meth:`arrays`.

    Each row is a tuple of floats in the order of :attr:`COLUMNS`, the fields of
    :class:`Frame`: ``reason`` an index into :data:`REASONS`, ``contact_case`` a
    :class:`~teleosand.removal.ContactCase` value or NaN, ``stationary`` 0 or 1.
    ``limit`` keeps only the newest rows, for loops that run for hours (a ROS node).
    """

    limit: int | None = None
    rows: deque[tuple[float, ...]] = field(init=False)
    COLUMNS: ClassVar[tuple[str, ...]] = tuple(f.name for f in fields(Frame))

    def __post_init__(self) -> None:
        if self.limit is not None and self.limit < 1:
            raise InvalidParameterError("log_limit", self.limit, "None or at least 1 row")
        self.rows = deque(maxlen=self.limit)

    def arrays(self) -> dict[str, NDArray[np.float64]]:
        """Each column as an array of floats (codes and flags as in the rows)."""
        data = np.asarray(self.rows, dtype=np.float64).reshape(-1, len(self.COLUMNS))
        return {name: data[:, i].copy() for i, name in enumerate(self.COLUMNS)}

    def frames(self) -> list[Frame]:
        """Every row by name."""
        return [Frame.from_row(r) for r in self.rows]


_REASON = TeleopLog.COLUMNS.index("reason")
_CASE = TeleopLog.COLUMNS.index("contact_case")
_STATIONARY = TeleopLog.COLUMNS.index("stationary")
_FAULTS = TeleopLog.COLUMNS.index("faults")


class TeleopLoop:
    """One tick at a time: read, decide, command.

    Parameters
    ----------
    controller : TeleopController
    robot : Robot
    force_unit : ForceUnit
    operator : OperatorSource
    motion : callable
        ``motion(t, operator_input_or_None) -> (vx, vy)``: the robot's velocity command;
        None is passed when the operator's input is missing or not fresh by the
        controller's rule (:meth:`~teleosand.control.ControllerConfig.is_fresh`: stale,
        or stamped beyond ``max_future`` ahead).
    curvature : callable
        ``curvature(x, y) -> LocalCurvature`` at the tool position (m).
    velocity_feed : "measured" or float
        What velocity the controller gets: the robot's measured velocity, or the motion
        command issued that many seconds earlier (``robot delay`` reproduces the robot's
        velocity, ``robot delay - force lag`` previews it; 0 is the operator's newest
        command, which the robot has not executed yet).
    log_limit : int, optional
        Keep only this many newest rows of :attr:`log` (default: all).
    motion_first : bool
        Command the robot's motion at the start of the tick, before reading its state. On
        the robot PC the robot is read first and commanded last (the default): the
        controller sees the state that the earlier commands produced. A robot that is
        exactly where its commands put it (:class:`~teleosand.devices.IdealRobot`, the
        virtual station's) read after the tick's command gives the controller the motion
        the operator has just asked for.
    part : Part, optional
        The part under the tool, whose ends the controller must know: from the robot's
        position the loop hands it the distance to the nearer end and that end's normal
        (:meth:`~teleosand.parts.Part.end_distance`), so that the law accounts for a pad
        hanging over the end and the pad lifts beyond the overhang limit. None: no edge.

    Attributes
    ----------
    faults : int
        How many source reads or device commands have raised; a source that has not sent
        its first message (:class:`~teleosand.errors.NoMessageYetError`) gives no input,
        which is not counted.
    """

    def __init__(
        self,
        controller: TeleopController,
        robot: Robot,
        force_unit: ForceUnit,
        operator: OperatorSource,
        motion: Motion,
        curvature: CurvatureSource,
        *,
        velocity_feed: str | float = "measured",
        log_limit: int | None = None,
        motion_first: bool = False,
        part: Part | None = None,
    ) -> None:
        self.controller = controller
        self.robot = robot
        self.force_unit = force_unit
        self.operator = operator
        self.motion = motion
        self.curvature = curvature
        if velocity_feed != "measured" and not (
            isinstance(velocity_feed, float | int) and velocity_feed >= 0.0
        ):
            raise InvalidParameterError(
                "velocity_feed", velocity_feed, "'measured' or an age >= 0 s"
            )
        self.velocity_feed = velocity_feed
        self.log = TeleopLog(log_limit)
        self.motion_first = bool(motion_first)
        self.part = part
        self.faults = 0
        self.last_error: BaseException | None = None
        self._op: OperatorInput | None = None
        self._state: RobotState | None = None
        self._curv: tuple[LocalCurvature, float] | None = None
        self._commands: deque[tuple[float, tuple[float, float]]] = deque()
        self._last_command: tuple[float, tuple[float, float]] | None = None  # (issued at, v)
        self._threshold = controller.config.stationary_threshold
        self._fresh = False

    def _fault(self, err: BaseException) -> None:
        if isinstance(err, NoMessageYetError):
            return  # no input yet: the controller says so (no-input); nothing has failed
        self.faults += 1
        self.last_error = err

    def _commanded_velocity(self, t: float, age: float) -> tuple[float, float]:
        """The motion command issued ``age`` s before ``t`` (zero before the first)."""
        cutoff = t - age + 1e-9
        while len(self._commands) > 1 and self._commands[1][0] <= cutoff:
            self._commands.popleft()
        if self._commands and self._commands[0][0] <= cutoff:
            return self._commands[0][1]
        return (0.0, 0.0)

    def _command_motion(self, t: float) -> tuple[float, float]:
        """The motion for the latest operator input (None to the motion if not fresh)."""
        op = self._op
        # the controller's rule: an input too old, or stamped too far ahead (another host's
        # clock, a clock stepped back) drives neither the force nor the robot
        self._fresh = (
            op is not None
            and self.controller.config.is_fresh(t - op.stamp)
            and not self.controller.refused_ahead("operator", op.stamp)
        )
        try:
            v_cmd = self.motion(t, op if self._fresh else None)
        except Exception as err:  # a failing motion source brakes: the robot is told to stop
            self._fault(err)
            v_cmd = (0.0, 0.0)
        if self.velocity_feed != "measured":  # only a commanded feed reads them back
            if self._commands and t < self._commands[-1][0]:
                self._commands.clear()  # the clock stepped back: adopt it, as the controller does
            self._commands.append((t, v_cmd))
        self._last_command = (t, v_cmd)  # the stationary detector's lead on the robot
        try:
            self.robot.command_velocity(v_cmd, t)
        except Exception as err:
            self._fault(err)
        return v_cmd

    def _end(self, x: float) -> tuple[float | None, tuple[float, float] | None]:
        """Distance (m) to the part's nearer end from the tool at ``x``, and its normal."""
        if self.part is None:
            return None, None
        try:
            return float(self.part.end_distance(x)), (-1.0 if x < 0.0 else 1.0, 0.0)
        except Exception as err:  # a position the part cannot place: the watchdog judges it
            self._fault(err)
            return math.nan, None

    def tick(self, t: float) -> ForceCommand:
        """Run one tick at time ``t`` (s) and return the controller's command."""
        try:
            self._op = self.operator.read(t)
        except Exception as err:  # any failing source: keep the last reading, let it age
            self._fault(err)
        if self.motion_first:
            v_cmd = self._command_motion(t)
        try:
            self._state = self.robot.state()
        except Exception as err:
            self._fault(err)
        if self._state is not None:
            x, y = self._state.position
            try:
                self._curv = (self.curvature(x, y), self._state.stamp)
            except Exception as err:
                self._fault(err)

        inputs: ControlInputs | None = None
        op, state, curv = self._op, self._state, self._curv
        if op is not None and state is not None and curv is not None:
            if self.velocity_feed == "measured":
                velocity, v_stamp = state.velocity, state.stamp
            else:
                velocity = self._commanded_velocity(t, float(self.velocity_feed))
                v_stamp = t
            c = curv[0]
            robot = state.stamps or (("robot", state.stamp),)
            last = self._last_command
            edge_distance, edge_normal = self._end(state.position[0])
            inputs = ControlInputs(
                velocity,
                c.k1,
                c.k2,
                c.k2_direction,
                op.trigger,
                op.mode,
                min(op.stamp, state.stamp, curv[1], v_stamp),
                stick=op.stick,
                stamps=(("operator", op.stamp), *robot, ("curvature", curv[1])),
                commanded_velocity=None if last is None else last[1],
                command_stamp=None if last is None else last[0],
                edge_distance=edge_distance,
                edge_normal=edge_normal,
                position=state.position,
            )
        cmd = self.controller.step(t, inputs)
        try:
            self.force_unit.command(cmd.force, t)
        except Exception as err:
            self._fault(err)
        measured = math.nan
        try:
            measured = self.force_unit.measured().force
        except Exception as err:
            self._fault(err)

        if not self.motion_first:
            v_cmd = self._command_motion(t)

        nan = math.nan
        self.log.rows.append(
            (
                t,
                # what the motion was asked for: nothing while the input is stale
                op.stick if op and self._fresh else nan,
                op.target_x if op and self._fresh else nan,
                op.trigger if op else nan,
                float(op.mode is Mode.DEPTH) if op else nan,
                v_cmd[0],
                v_cmd[1],
                *(state.position if state else (nan, nan)),
                *(state.velocity if state else (nan, nan)),
                curv[0].k1 if curv else nan,
                curv[0].k2 if curv else nan,
                cmd.force,
                cmd.requested,
                measured,
                _REASON_INDEX[cmd.reason],
                nan if cmd.case is None else float(cmd.case),
                float(cmd.stationary > self._threshold),
                cmd.stationary,
                float(self.faults),
            )
        )
        return cmd

    def close(self) -> None:
        """Lift the pad and stop the robot (errors are counted, not raised)."""
        t = self.log.rows[-1][0] if self.log.rows else 0.0
        try:
            self.force_unit.command(0.0, t)
        except Exception as err:
            self._fault(err)
        try:
            self.robot.command_velocity((0.0, 0.0), t)
        except Exception as err:
            self._fault(err)

    def __enter__(self) -> TeleopLoop:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
