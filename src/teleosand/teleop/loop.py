"""The loop of the robot PC: operator, robot and part model in, force and motion out.

Every tick reads the operator, the robot's state and the part's curvature under the tool,
asks the :class:`~teleosand.control.TeleopController` for the force, commands it, and
commands the robot's next velocity. A source that raises (a gamepad unplugged, a part model
that fails) is not retried within the tick: the loop keeps its last good reading, whose
stamp then ages, and the controller's watchdog puts the force in the safe state once it is
older than ``max_input_age``. Motion stops too: without fresh operator input the stick
counts as released and the robot brakes.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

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
from .operators import Motion, OperatorInput, OperatorSource

__all__ = [
    "CurvatureSource",
    "LocalCurvature",
    "TeleopLog",
    "TeleopLoop",
]


@dataclass(frozen=True, slots=True)
class LocalCurvature:
    """The part model's answer at the tool: ``k1 >= k2`` (1/m) and the k2 direction."""

    k1: float
    k2: float
    k2_direction: tuple[float, float]


CurvatureSource = Callable[[float, float], LocalCurvature]


@dataclass
class TeleopLog:
    """The loop's time series, one entry per tick (SI units); see :meth:`arrays`.

    ``limit`` keeps only the newest rows, for loops that run for hours (a ROS node).
    """

    limit: int | None = None
    rows: deque[tuple[float, ...]] = field(init=False)
    COLUMNS: tuple[str, ...] = (
        "t",
        "stick",
        "trigger",
        "mode_depth",
        "command_vx",
        "command_vy",
        "x",
        "y",
        "vx",
        "vy",
        "k1",
        "k2",
        "force_command",
        "force_requested",
        "reason",
        "stationary",
        "force_measured",
        "faults",
    )

    def __post_init__(self) -> None:
        if self.limit is not None and self.limit < 1:
            raise ValueError(f"limit = {self.limit!r}: None or at least 1 row")
        self.rows = deque(maxlen=self.limit)

    def arrays(self) -> dict[str, NDArray[np.float64]]:
        """Each column as an array; ``reason`` holds indices into :class:`CommandReason`."""
        data = np.asarray(self.rows, dtype=np.float64).reshape(-1, len(self.COLUMNS))
        return {name: data[:, i].copy() for i, name in enumerate(self.COLUMNS)}


REASONS: tuple[CommandReason, ...] = tuple(CommandReason)
_REASON_INDEX = {r: float(i) for i, r in enumerate(REASONS)}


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
        None is passed when the operator's input is missing or stale.
    curvature : callable
        ``curvature(x, y) -> LocalCurvature`` at the tool position (m).
    velocity_feed : "measured" or float
        What velocity the controller gets: the robot's measured velocity, or the motion
        command issued that many seconds earlier (``robot delay`` reproduces the robot's
        velocity, ``robot delay - force lag`` previews it; 0 is the operator's newest
        command, which the robot has not executed yet).
    log_limit : int, optional
        Keep only this many newest rows of :attr:`log` (default: all).

    Attributes
    ----------
    faults : int
        How many source reads or device commands have raised.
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
            raise ValueError(f"velocity_feed = {velocity_feed!r}: 'measured' or an age >= 0 s")
        self.velocity_feed = velocity_feed
        self.log = TeleopLog(log_limit)
        self.faults = 0
        self.last_error: BaseException | None = None
        self._op: OperatorInput | None = None
        self._state: RobotState | None = None
        self._curv: tuple[LocalCurvature, float] | None = None
        self._commands: deque[tuple[float, tuple[float, float]]] = deque()
        self._max_age = controller.config.max_input_age

    def _fault(self, err: BaseException) -> None:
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

    def tick(self, t: float) -> ForceCommand:
        """Run one tick at time ``t`` (s) and return the controller's command."""
        try:
            self._op = self.operator.read(t)
        except Exception as err:  # any failing source: keep the last reading, let it age
            self._fault(err)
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
            inputs = ControlInputs(
                velocity,
                c.k1,
                c.k2,
                c.k2_direction,
                op.trigger,
                op.mode,
                min(op.stamp, state.stamp, curv[1], v_stamp),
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

        fresh = op is not None and t - op.stamp <= self._max_age
        v_cmd = self.motion(t, op if fresh else None)
        self._commands.append((t, v_cmd))
        try:
            self.robot.command_velocity(v_cmd, t)
        except Exception as err:
            self._fault(err)

        nan = math.nan
        self.log.rows.append(
            (
                t,
                op.stick if op else nan,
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
                _REASON_INDEX[cmd.reason],
                cmd.stationary,
                measured,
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
