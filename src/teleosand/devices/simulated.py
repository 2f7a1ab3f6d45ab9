"""Simulated force unit and robot behind the interfaces of the real ones.

Both run on a :class:`SimClock` that the loop advances, and integrate their dynamics lazily
up to the clock's time whenever they are commanded or read; nothing runs in the background.
The defaults are the thesis's hardware (App. A): a force unit of about 6 Hz bandwidth that
cannot hold a small force, and a robot that starts a commanded motion about 250 ms late.
:class:`IdealRobot` is the other end: a robot that is exactly where its commands put it (the
virtual sanding station's); with ``bandwidth=None`` and no minimum force or noise,
:class:`SimForceUnit` is the ideal force unit that goes with it.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from ..checks import at_least
from .base import ForceSample, ForceUnit, Robot, RobotState

__all__ = ["IdealRobot", "SimClock", "SimForceUnit", "SimRobot"]


class SimClock:
    """Simulated time, s; call it to read the time, :meth:`set` to move it on.

    Examples
    --------
    >>> c = SimClock()
    >>> c.set(0.25)
    >>> c()
    0.25
    """

    def __init__(self, t: float = 0.0) -> None:
        self.now = float(t)

    def __call__(self) -> float:
        return self.now

    def set(self, t: float) -> None:
        """Move the clock to ``t`` (s); time does not run backwards."""
        self.now = max(self.now, float(t))


class SimForceUnit(ForceUnit):
    """A force unit with a first-order response, a minimum force and noise.

    Parameters
    ----------
    clock : SimClock
    bandwidth : float or None
        -3 dB bandwidth of the first-order response, Hz (about 6 Hz, App. A); None for an
        ideal unit.
    min_force : float
        Smallest force held in contact, N; smaller positive commands are raised to it
        (sec. 4.2.2: the unit struggles with small forces). A command of 0 lifts the pad.
    noise : float
        Standard deviation of the force ripple, N, drawn afresh at every command.
    seed : int

    Notes
    -----
    The lag is the exact response of ``tau f' + f = u``, ``tau = 1 / (2 pi bandwidth)``,
    with the command held between calls. The force on the part is the lagged force plus the
    ripple, never below 0, and exactly 0 once the lifted pad's force has decayed below 1 mN.

    Examples
    --------
    >>> clock = SimClock()
    >>> unit = SimForceUnit(clock, bandwidth=6.0, min_force=0.0, noise=0.0)
    >>> unit.command(10.0, 0.0)
    >>> clock.set(1.0 / (2.0 * math.pi * 6.0))  # one time constant later
    >>> round(unit.measured().force, 3)
    6.321
    """

    def __init__(
        self,
        clock: SimClock,
        *,
        bandwidth: float | None = 6.0,
        min_force: float = 2.0,
        noise: float = 0.0,
        seed: int = 0,
    ) -> None:
        self._clock = clock
        self.tau = (
            0.0
            if bandwidth is None
            else 1.0 / (2.0 * math.pi * at_least("bandwidth", bandwidth, "Hz", strict=True))
        )
        self.min_force = at_least("min_force", min_force, "N")
        self.noise = at_least("noise", noise, "N")
        self._rng = np.random.default_rng(seed)
        self._t = clock()
        self._lagged = 0.0
        self._held = 0.0
        self._ripple = 0.0

    def _advance(self, t: float) -> None:
        if t > self._t:
            if self.tau > 0.0:
                self._lagged += -math.expm1(-(t - self._t) / self.tau) * (self._held - self._lagged)
            else:
                self._lagged = self._held
            self._t = t

    @property
    def force_on_part(self) -> float:
        """The force the pad presses on the part now, N (a simulation-only view)."""
        self._advance(self._clock())
        if self._held == 0.0 and self._lagged < 1e-3:
            return 0.0
        return max(self._lagged + self._ripple, 0.0)

    def command(self, force: float, t: float) -> None:
        f = self._checked_command(force)
        self._advance(max(float(t), self._clock()))
        self._held = 0.0 if f == 0.0 else max(f, self.min_force)
        if self.tau == 0.0:  # an ideal unit presses with the new command at once
            self._lagged = self._held
        if self.noise:
            self._ripple = self.noise * float(self._rng.standard_normal())

    def measured(self) -> ForceSample:
        self._require_open()
        return ForceSample(self.force_on_part, self._t)

    def close(self) -> None:
        self._held = 0.0
        super().close()


class SimRobot(Robot):
    """A robot that follows velocity commands late, within speed and acceleration limits.

    Parameters
    ----------
    clock : SimClock
    delay : float
        Time from a command to the start of the commanded motion, s (about 250 ms, App. A).
    max_speed : float
        m/s.
    max_acceleration : float
        m/s^2.
    start : tuple of float
        Initial tool position, m.
    velocity_noise : float
        Standard deviation of the velocity measurement noise on each axis, m/s.
    seed : int
    step : float
        Integration step, s.

    Examples
    --------
    >>> clock = SimClock()
    >>> robot = SimRobot(clock, delay=0.25)
    >>> robot.command_velocity((0.1, 0.0), 0.0)
    >>> clock.set(0.2)
    >>> robot.state().velocity  # the command has not arrived yet
    (0.0, 0.0)
    >>> clock.set(0.5)
    >>> round(robot.state().velocity[0], 6)
    0.1
    """

    #: The default limits, m/s and m/s^2.
    MAX_SPEED = 0.5
    MAX_ACCELERATION = 2.0

    def __init__(
        self,
        clock: SimClock,
        *,
        delay: float = 0.25,
        max_speed: float = MAX_SPEED,
        max_acceleration: float = MAX_ACCELERATION,
        start: tuple[float, float] = (0.0, 0.0),
        velocity_noise: float = 0.0,
        seed: int = 0,
        step: float = 1e-3,
    ) -> None:
        self._clock = clock
        self.delay = at_least("delay", delay, "s")
        self.max_speed = at_least("max_speed", max_speed, "m/s", strict=True)
        self.max_acceleration = at_least("max_acceleration", max_acceleration, "m/s^2", strict=True)
        self.velocity_noise = at_least("velocity_noise", velocity_noise, "m/s")
        self.step = at_least("step", step, "s", strict=True)
        self._rng = np.random.default_rng(seed)
        self._t = clock()
        self.position = (float(start[0]), float(start[1]))
        self.velocity = (0.0, 0.0)
        self._target = (0.0, 0.0)
        self._queue: deque[tuple[float, tuple[float, float]]] = deque()

    def _advance(self, t: float) -> None:
        while self._t < t:
            h = min(self.step, t - self._t)
            now = self._t + h
            while self._queue and self._queue[0][0] <= now + 1e-12:
                self._target = self._queue.popleft()[1]
            vx, vy = self.velocity
            dx, dy = self._target[0] - vx, self._target[1] - vy
            dv = math.hypot(dx, dy)
            reach = self.max_acceleration * h
            if dv > reach:  # accelerate towards the target along the difference
                dx, dy = dx * reach / dv, dy * reach / dv
            nx, ny = vx + dx, vy + dy
            speed = math.hypot(nx, ny)
            if speed > self.max_speed:
                nx, ny = nx * self.max_speed / speed, ny * self.max_speed / speed
            x, y = self.position
            self.position = (x + 0.5 * (vx + nx) * h, y + 0.5 * (vy + ny) * h)
            self.velocity = (nx, ny)
            self._t = now

    def command_velocity(self, velocity: tuple[float, float], t: float) -> None:
        vx, vy = self._checked_velocity(velocity)
        self._advance(self._clock())
        self._queue.append((float(t) + self.delay, (vx, vy)))

    def state(self) -> RobotState:
        self._require_open()
        self._advance(self._clock())
        vx, vy = self.velocity
        if self.velocity_noise:
            nx, ny = self._rng.standard_normal(2)
            vx, vy = vx + self.velocity_noise * float(nx), vy + self.velocity_noise * float(ny)
        return RobotState(self.position, (vx, vy), self._t)

    def close(self) -> None:
        self._queue.clear()
        self._target = (0.0, 0.0)
        super().close()


class IdealRobot(Robot):
    """A robot that is exactly where its velocity commands put it: no delay, lag or noise.

    A command ``(vx, vy)`` at time ``t`` is the tool's velocity over the interval since the
    previous command (or since ``t0``), and the position moves on by ``v (t - t_prev)`` at
    once - the rule by which :class:`~teleosand.control.StickMapping` integrates its
    commanded path, so the robot's state is that path at every tick. Read after the tick's
    command (:class:`~teleosand.teleop.TeleopLoop` with ``motion_first=True``), it gives the
    controller the motion the operator has just asked for.

    Parameters
    ----------
    start : tuple of float
        Initial tool position, m.
    t0 : float
        Time of the initial position, s.
    bounds : tuple of tuple of float, optional
        ``((x_lo, x_hi), (y_lo, y_hi))``: the position is kept within this box, m (the
        stick mapping's end of travel, to the last bit).

    Examples
    --------
    >>> robot = IdealRobot()
    >>> robot.command_velocity((0.1, 0.0), 0.5)
    >>> robot.state()
    RobotState(position=(0.05, 0.0), velocity=(0.1, 0.0), stamp=0.5, stamps=())
    """

    def __init__(
        self,
        start: tuple[float, float] = (0.0, 0.0),
        *,
        t0: float = 0.0,
        bounds: tuple[tuple[float, float], tuple[float, float]] | None = None,
    ) -> None:
        self.position = (float(start[0]), float(start[1]))
        self.velocity = (0.0, 0.0)
        inf = math.inf
        (self._x_lo, self._x_hi), (self._y_lo, self._y_hi) = (
            ((-inf, inf), (-inf, inf)) if bounds is None else bounds
        )
        self._t = float(t0)

    def command_velocity(self, velocity: tuple[float, float], t: float) -> None:
        vx, vy = self._checked_velocity(velocity)
        t = float(t)
        dt = t - self._t if t > self._t else 0.0
        self._t = max(self._t, t)
        x, y = self.position
        # The stick mapping's own arithmetic, so that the two paths agree to the last bit.
        self.position = (
            min(self._x_hi, max(self._x_lo, x + vx * dt)),
            min(self._y_hi, max(self._y_lo, y + vy * dt)),
        )
        self.velocity = (vx, vy)

    def state(self) -> RobotState:
        self._require_open()
        return RobotState(self.position, self.velocity, self._t)

    def close(self) -> None:
        self.velocity = (0.0, 0.0)
        super().close()
