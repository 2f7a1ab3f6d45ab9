"""Fixed-rate pacers on absolute deadlines, for the nodes' loops.

``rospy.Rate`` sleeps for what is left of the period since its last return, and resets
after a jump; :class:`Pacer` keeps deadlines ``t0 + k / rate`` on the monotonic clock instead,
so one late tick does not shift every later one, and it skips (and counts) the deadlines
it has missed by more than a period rather than running a burst of ticks to catch up.

:class:`SimTimePacer` keeps the same deadlines on ROS time driven by ``/clock``
(``/use_sim_time``): it ticks when the clock has reached the next deadline, never twice at
one time, not at all while the clock stands still or before its first message, and starts
afresh when the clock jumps back (a bag played again, a simulator reset).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from ..errors import ParameterOutOfRangeError

__all__ = ["Pacer", "SimTimePacer"]


class Pacer:
    """Sleep until the next deadline of a fixed rate.

    Parameters
    ----------
    rate : float
        Ticks per second, Hz.
    clock : callable
        Monotonic time source, s.
    sleep : callable
        Sleeps for a duration, s.

    Attributes
    ----------
    ticks : int
        How many times :meth:`wait` has returned.
    skipped : int
        Deadlines missed by more than a period and skipped.

    Examples
    --------
    >>> now = [0.0]
    >>> def sleep(d): now[0] += d
    >>> p = Pacer(100.0, clock=lambda: now[0], sleep=sleep)
    >>> [round(p.wait(), 6) for _ in range(3)]
    [0.0, 0.01, 0.02]
    >>> now[0] += 0.05  # a stall of five periods
    >>> round(p.wait(), 6), p.skipped
    (0.07, 4)
    """

    def __init__(
        self,
        rate: float,
        *,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        r = float(rate)
        if not (math.isfinite(r) and r > 0.0):
            raise ParameterOutOfRangeError("rate", r, "finite and > 0 Hz")
        self.period = 1.0 / r
        self._clock = clock
        self._sleep = sleep
        self._t0: float | None = None
        self._k = 0
        self.ticks = 0
        self.skipped = 0

    def wait(self) -> float:
        """Sleep until the next deadline; return the clock's time then, s."""
        now = self._clock()
        if self._t0 is None:
            self._t0 = now
        else:
            self._k += 1
            deadline = self._t0 + self._k * self.period
            late = now - deadline
            if late > self.period:
                missed = math.floor(late / self.period)
                self._k += missed
                self.skipped += missed
                deadline = self._t0 + self._k * self.period
            if deadline > now:
                self._sleep(deadline - now)
                now = self._clock()
        self.ticks += 1
        return now


class SimTimePacer:
    """Wait until a clock that others drive (``/clock``) reaches the next deadline of a rate.

    Parameters
    ----------
    rate : float
        Ticks per second of the driven clock, Hz.
    clock_after : callable
        ``clock_after(last, timeout)``: the clock's time, s, once it differs from ``last``
        (s, or None for any time), or after ``timeout`` s of wall time, whichever is first.
        0 before the clock's first message (ROS time under ``/use_sim_time``).
    stopped : callable
        True when the wait should give up (shutdown).
    on_jump : callable, optional
        ``on_jump(previous, now)`` when the clock has gone back from ``previous`` to ``now``, s.
    poll : float
        Wall time between checks of ``stopped`` while the clock stands still, s.

    Attributes
    ----------
    ticks : int
        How many times :meth:`wait` has returned a time.
    skipped : int
        Deadlines the clock stepped over without a tick (a coarse or jumping clock, a late
        loop): the tick comes at the clock's time, once, not once per deadline.
    resets : int
        How many times the clock went back and the deadlines started again from it.

    Notes
    -----
    A tick's time is the clock's time when it has reached the deadline, so that every input
    stamped by that clock is judged against the same clock; ticks are strictly increasing.
    Deadlines are compared with a tolerance of a millionth of a period, so that a clock
    stepping in exact multiples of the period (200 Hz for a 100 Hz loop) hits them.

    Examples
    --------
    >>> times = iter([0.0, 0.0, 0.005, 0.01, 0.01, 0.015, 0.04, 0.02])
    >>> p = SimTimePacer(100.0, clock_after=lambda last, timeout: next(times),
    ...                  stopped=lambda: False)
    >>> [p.wait() for _ in range(4)], p.skipped, p.resets
    ([0.005, 0.015, 0.04, 0.02], 1, 1)
    """

    def __init__(
        self,
        rate: float,
        *,
        clock_after: Callable[[float | None, float], float],
        stopped: Callable[[], bool],
        on_jump: Callable[[float, float], None] | None = None,
        poll: float = 0.1,
    ) -> None:
        r = float(rate)
        if not (math.isfinite(r) and r > 0.0):
            raise ParameterOutOfRangeError("rate", r, "finite and > 0 Hz")
        if not (math.isfinite(poll) and poll > 0.0):
            raise ParameterOutOfRangeError("poll", poll, "finite and > 0 s")
        self.period = 1.0 / r
        self._clock_after = clock_after
        self._stopped = stopped
        self._on_jump = on_jump
        self._poll = float(poll)
        self._seen: float | None = None  # the clock's latest time, s
        self._t0: float | None = None  # time of the first tick since the (re)start, s
        self._k = 0  # index of the latest tick's deadline
        self._last: float | None = None  # time of the latest tick, s
        self.ticks = 0
        self.skipped = 0
        self.resets = 0

    def wait(self) -> float | None:
        """Block until the clock reaches the next deadline: its time then, s; None if stopped."""
        while not self._stopped():
            now = float(self._clock_after(self._seen, self._poll))
            if now == self._seen or not now > 0.0:
                continue  # standing still, or no clock yet
            self._seen = now
            if self._last is not None and now < self._last:
                self.resets += 1
                if self._on_jump is not None:
                    self._on_jump(self._last, now)
                self._t0 = None
            if self._t0 is None:
                self._t0, self._k = now, 0
            else:
                k = math.floor((now - self._t0) / self.period + 1e-6)
                if k <= self._k:
                    continue
                self.skipped += k - self._k - 1
                self._k = k
            self._last = now
            self.ticks += 1
            return now
        return None
