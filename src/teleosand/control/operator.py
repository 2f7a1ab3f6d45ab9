"""From the operator's stick to the sander's commanded velocity (thesis ch. 5-7).

The operator moves the sander along one axis of the part with a joystick. The thesis's
experiments bound that motion by a maximum speed and acceleration, and at the end of the
sander's travel either stop it at once ("unlimited deceleration", ch. 5 and 6) or brake it
at a bounded rate so that it cannot cruise into the end (ch. 7); Figs 6.3 and 7.1 show the
resulting velocity envelopes. Chapter 6 replaced the analog stick by a binary one (stop,
full speed left, full speed right).

The limits apply to the *commanded* path, which :class:`StickMapping` integrates itself: the
robot follows the commands some 250 ms late (App. A), so the measured position would let the
sander overshoot the end of travel by ``max_speed * delay`` (45 mm at 0.18 m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InvalidParameterError, ParameterOutOfRangeError
from .signals import AXIS_TOLERANCE

__all__ = ["PROFILES", "MotionCommand", "OperatorProfile", "StickMapping"]


@dataclass(frozen=True, slots=True)
class OperatorProfile:
    """Limits on the sander's motion under the operator's stick.

    Parameters
    ----------
    max_speed : float
        Speed at full stick, m/s.
    max_acceleration : float
        Bound on every change of the commanded velocity away from the end of travel, m/s^2.
    end_deceleration : float
        Braking rate at the end of travel, m/s^2; ``math.inf`` stops the sander at the end
        at once (ch. 5, 6).
    deadband : float
        Stick deflections up to this (0..1) count as zero.
    binary : bool
        Whether any deflection past the deadband commands full speed (ch. 6).
    name : str
        For labels.

    Examples
    --------
    >>> PROFILES["ch6"].max_speed, PROFILES["ch6"].binary
    (0.126, True)
    """

    max_speed: float
    max_acceleration: float
    end_deceleration: float = math.inf
    deadband: float = 0.1
    binary: bool = False
    name: str = ""

    def __post_init__(self) -> None:
        for name, unit in (("max_speed", "m/s"), ("max_acceleration", "m/s^2")):
            x = float(getattr(self, name))
            if not (math.isfinite(x) and x > 0.0):
                raise ParameterOutOfRangeError(f"operator.{name}", x, f"finite and > 0 {unit}")
            object.__setattr__(self, name, x)
        b = float(self.end_deceleration)
        if not b > 0.0 or math.isnan(b):
            raise ParameterOutOfRangeError(
                "operator.end_deceleration", b, "> 0 m/s^2 (inf for an instant stop)"
            )
        object.__setattr__(self, "end_deceleration", b)
        if not 0.0 <= float(self.deadband) < 1.0:
            raise ParameterOutOfRangeError("operator.deadband", self.deadband, "in [0, 1)")


#: The thesis's operator profiles: ch. 5 (virtual), ch. 6 (physical, binary stick), ch. 7.
PROFILES: dict[str, OperatorProfile] = {
    "ch5": OperatorProfile(0.18, 0.18, math.inf, name="ch5"),
    "ch6": OperatorProfile(0.126, 0.252, math.inf, binary=True, name="ch6"),
    "ch7": OperatorProfile(0.18, 0.12, 0.12, name="ch7"),
}


@dataclass(frozen=True, slots=True)
class MotionCommand:
    """The commanded motion along the travel axis at one tick.

    Attributes
    ----------
    velocity : float
        Signed speed along the axis, m/s.
    position : float
        Commanded position along the axis, m.
    """

    velocity: float
    position: float


class StickMapping:
    """Stateful map from stick deflection (-1..1) to commanded velocity along an axis.

    Parameters
    ----------
    profile : OperatorProfile
    travel : tuple of float
        The ends of travel along the axis ``(lo, hi)``, m.
    start : float
        Commanded position at the first tick, m.

    Examples
    --------
    >>> m = StickMapping(PROFILES["ch5"], (-0.1, 0.1))
    >>> [round(m.update(0.1 * k, 1.0).velocity, 3) for k in range(4)]
    [0.0, 0.018, 0.036, 0.054]
    """

    def __init__(
        self, profile: OperatorProfile, travel: tuple[float, float], start: float = 0.0
    ) -> None:
        lo, hi = float(travel[0]), float(travel[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InvalidParameterError("travel", travel, "finite (lo, hi) with lo < hi, m")
        if not lo <= start <= hi:
            raise InvalidParameterError("start", start, f"within the travel [{lo}, {hi}] m")
        self.profile = profile
        self.travel = (lo, hi)
        self.position = float(start)
        self.velocity = 0.0
        self._t: float | None = None

    def target(self, stick: float) -> float:
        """Velocity (m/s) the stick asks for, before the rate and travel limits."""
        p = self.profile
        if not abs(stick) <= 1.0 + AXIS_TOLERANCE:  # NaN too
            return 0.0  # a broken stick reading asks for a stop, never for full speed
        s = max(-1.0, min(1.0, stick))
        if abs(s) <= p.deadband:
            return 0.0
        if p.binary:
            return math.copysign(p.max_speed, s)
        return math.copysign((abs(s) - p.deadband) / (1.0 - p.deadband) * p.max_speed, s)

    def update(self, t: float, stick: float) -> MotionCommand:
        """Advance to time ``t`` (s) with the stick at ``stick``; return the command."""
        dt = 0.0 if self._t is None or not t > self._t else t - self._t
        if math.isfinite(t):
            # A clock that steps back is adopted, as the controller adopts it: this update
            # moves nothing, the next runs on the new clock (held, the velocity would cruise on).
            self._t = t
        p = self.profile
        lo, hi = self.travel
        want = self.target(stick)
        step = p.max_acceleration * dt
        v = self.velocity + max(-step, min(step, want - self.velocity))
        # The end-of-travel envelope: the speed that can still brake to rest at the end.
        room = hi - self.position if v > 0.0 else self.position - lo
        room = max(room, 0.0)
        if p.end_deceleration == math.inf:
            cap = room / dt if dt > 0.0 else (math.inf if room > 0.0 else 0.0)
        else:
            # The speed v with v^2 = 2 b (room - v dt): braking from the position after this
            # step, so that the discrete steps slow down by exactly b dt each.
            bdt = p.end_deceleration * dt
            cap = -bdt + math.sqrt(bdt * bdt + 2.0 * p.end_deceleration * room)
        v = math.copysign(min(abs(v), cap), v)
        self.position = min(hi, max(lo, self.position + v * dt))
        self.velocity = v
        return MotionCommand(v, self.position)
