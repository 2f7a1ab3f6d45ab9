"""A fixed-rate pacer on absolute deadlines, for the nodes' loops.

``rospy.Rate`` sleeps for what is left of the period since its last return, and resets
after a jump; the pacer keeps deadlines ``t0 + k / rate`` on the monotonic clock instead,
so one late tick does not shift every later one, and it skips (and counts) the deadlines
it has missed by more than a period rather than running a burst of ticks to catch up.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from ..errors import ParameterOutOfRangeError

__all__ = ["Pacer"]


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
