"""Stationary-sander detection (thesis sec. 5.2).

Depth control asks for no force when the sander stops (eq. 3.46 with ``v_l = 0``), but an
operator who holds the sander still means to sand there. The thesis fits a two-component
Gaussian mixture to recorded sander speeds: both components sit near zero speed, one narrow
(the sander at rest, measurement noise only), one wide (the sander moving). The posterior
probability of the narrow component is low-pass filtered with a 0.05 s time constant, so that
the speed passing through zero at a reversal does not count, and while the filtered value
exceeds 0.5 the controller applies a constant force instead of the law.

Fitting uses scikit-learn; the per-tick posterior is evaluated in closed form with ``math``
(about 0.2 us), since ``GaussianMixture.predict_proba`` costs some 100 us a call.

The mixture sees the speed only, and cannot tell rest from creep (slow but moving) or from a
minimum-jerk reversal, whose speed and deceleration both vanish at the turn. The controller
knows more: the operator's velocity commands, which the robot executes about 250 ms later.
:class:`MotionCueDetector` uses them, checked against the measured velocity, and is the
controller's default; :class:`MixtureTracker` runs the thesis's method with the same
interface, as the alternative and as the fallback while no command is known.
"""

from __future__ import annotations

import json
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..checks import at_least
from ..errors import InvalidParameterError, NonFiniteParameterError, ParameterOutOfRangeError
from ..extras import optional_imports

__all__ = [
    "DETECTOR_FORMAT",
    "MixtureTracker",
    "MotionCueDetector",
    "MotionCueTracker",
    "StationaryDetector",
    "StationaryFilter",
    "fit_stationary_detector",
    "load_default_detector",
]

#: Value of the ``format`` key of a detector's JSON.
DETECTOR_FORMAT = "teleosand-stationary-detector"
_EXP_LIMIT = 700.0  # math.exp overflows just past 709


@dataclass(frozen=True, slots=True)
class StationaryDetector:
    """A two-component 1-D Gaussian mixture over sander speed, m/s.

    Parameters
    ----------
    weights : tuple of float
        Mixing weights of the two components, summing to 1.
    means : tuple of float
        Component means, m/s.
    stds : tuple of float
        Component standard deviations, m/s, > 0.
    source : str
        Where the mixture was fitted, for the record.

    Notes
    -----
    The component with the smaller standard deviation is "stationary". The mixture is fitted
    to the speeds and their mirror images (``+-|v|``), so that it is symmetric about zero as
    the thesis's fit found (Fig. 5.2), and is evaluated at the speed ``|v|``.

    Examples
    --------
    >>> d = StationaryDetector((0.3, 0.7), (0.0, 0.0), (0.001, 0.08))
    >>> round(d.probability(0.0), 4), round(d.probability(0.05), 4)
    (0.9717, 0.0)
    """

    weights: tuple[float, float]
    means: tuple[float, float]
    stds: tuple[float, float]
    source: str = ""
    _k: tuple[float, float, float, float, float] = field(
        init=False, repr=False, compare=False, default=(0.0, 0.0, 0.0, 0.0, 0.0)
    )

    def __post_init__(self) -> None:
        for name, unit in (("weights", ""), ("means", "m/s"), ("stds", "m/s")):
            value = tuple(float(x) for x in getattr(self, name))
            if len(value) != 2:
                raise InvalidParameterError(f"detector.{name}", value, "two numbers")
            for x in value:
                if not math.isfinite(x):
                    raise NonFiniteParameterError(f"detector.{name}", x, f"finite {unit}")
            object.__setattr__(self, name, value)
        if min(self.stds) <= 0.0:
            raise ParameterOutOfRangeError("detector.stds", self.stds, "> 0 m/s")
        if min(self.weights) <= 0.0 or abs(sum(self.weights) - 1.0) > 1e-6:
            raise ParameterOutOfRangeError("detector.weights", self.weights, "> 0, summing to 1")
        object.__setattr__(self, "_k", self._constants())  # once: the tick reads them only

    @property
    def stationary_component(self) -> int:
        """Index of the narrow component, the sander at rest."""
        return 0 if self.stds[0] <= self.stds[1] else 1

    def _constants(self) -> tuple[float, float, float, float, float]:
        s = self.stationary_component
        m = 1 - s
        ws, wm = self.weights[s], self.weights[m]
        ss, sm = self.stds[s], self.stds[m]
        # log-odds of "moving" against "stationary" = c0 + am (v - mm)^2 - as (v - ms)^2
        c0 = math.log(wm / sm) - math.log(ws / ss)
        return c0, 0.5 / (sm * sm), self.means[m], 0.5 / (ss * ss), self.means[s]

    def probability(self, speed: float) -> float:
        """Posterior probability (0..1) that the sander at ``speed`` (m/s) is stationary.

        Closed form of the mixture's posterior, computed as a logistic of the log-odds so
        that it neither overflows nor loses precision far out in the tails.
        """
        c0, am, mm, as_, ms = self._k
        if not abs(speed) < 1e100:  # far out the squares overflow; the sander is moving
            return 0.0 if speed == speed else math.nan
        r = c0 - am * (speed - mm) ** 2 + as_ * (speed - ms) ** 2
        if r > _EXP_LIMIT:
            return 0.0
        if r < -_EXP_LIMIT:
            return 1.0
        return 1.0 / (1.0 + math.exp(r))

    def probabilities(self, speeds: ArrayLike) -> np.ndarray[Any, np.dtype[np.float64]]:
        """:meth:`probability` over an array of speeds (m/s)."""
        c0, am, mm, as_, ms = self._constants()
        v = np.asarray(speeds, dtype=np.float64)
        r = np.clip(c0 - am * (v - mm) ** 2 + as_ * (v - ms) ** 2, -_EXP_LIMIT, _EXP_LIMIT)
        return np.asarray(1.0 / (1.0 + np.exp(r)))

    def crossover_speed(self) -> float:
        """The speed (m/s) above which "moving" is the likelier component (posterior 0.5).

        A reversal at deceleration ``a`` keeps the speed below it for ``2 v_c / a``; the
        filter (time constant ``tau``) ignores it while that is below ``tau ln 2``.
        """
        lo, hi = max(self.means[self.stationary_component], 0.0), 10.0
        if self.probability(lo) <= 0.5:
            return lo
        for _ in range(200):  # bisection: the posterior falls monotonically past the mean
            mid = 0.5 * (lo + hi)
            if self.probability(mid) > 0.5:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    def to_json(self) -> str:
        """The mixture's parameters as JSON (see :meth:`from_json`)."""
        return json.dumps(
            {
                "format": DETECTOR_FORMAT,
                "version": 1,
                "unit": "m/s",
                "weights": list(self.weights),
                "means": list(self.means),
                "stds": list(self.stds),
                "stationary_component": self.stationary_component,
                "source": self.source,
            },
            indent=2,
        )

    @classmethod
    def from_json(cls, text: str) -> StationaryDetector:
        """Read a detector written by :meth:`to_json`.

        Raises
        ------
        InvalidParameterError
            If the text is not such a JSON object.
        """
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise InvalidParameterError("detector", text[:40], f"JSON ({err.msg})") from None
        if not isinstance(data, dict) or data.get("format") != DETECTOR_FORMAT:
            raise InvalidParameterError(
                "detector", str(data)[:60], f"a JSON object with format = {DETECTOR_FORMAT!r}"
            )
        try:
            return cls(
                (float(data["weights"][0]), float(data["weights"][1])),
                (float(data["means"][0]), float(data["means"][1])),
                (float(data["stds"][0]), float(data["stds"][1])),
                str(data.get("source", "")),
            )
        except (KeyError, TypeError, ValueError, IndexError) as err:
            if isinstance(err, InvalidParameterError):
                raise
            raise InvalidParameterError(
                "detector", str(data)[:60], "keys weights, means, stds: two numbers each"
            ) from None


def fit_stationary_detector(
    speeds: Sequence[float] | ArrayLike, *, seed: int = 0, source: str = ""
) -> StationaryDetector:
    """Fit the two-component mixture to recorded speeds (m/s) with scikit-learn.

    Parameters
    ----------
    speeds : array_like
        Sander speeds or signed velocities along the stroke, m/s; only ``|v|`` is used.
    seed : int
        Seed of the mixture's initialisation.
    source : str
        Stored in the detector.

    Returns
    -------
    StationaryDetector
    """
    with optional_imports("fit"):
        from sklearn.mixture import GaussianMixture

    v = np.abs(np.asarray(speeds, dtype=np.float64).ravel())
    if v.size < 10 or not np.all(np.isfinite(v)):
        raise InvalidParameterError("speeds", v.size, "at least 10 finite speeds in m/s")
    mirrored = np.concatenate([v, -v])[:, None]
    # Both components start at zero mean, one narrow and one wide. On mirrored data the
    # responsibilities are then even functions of v, so EM keeps the means at zero: the
    # symmetric fit the thesis found. Left free, EM drifts to an asymmetric optimum whose
    # narrow component sits on the cruise speed of one direction.
    wide = max(float(np.std(mirrored)), 1e-9)
    narrow = min(max(float(np.percentile(v, 5)), 1e-6), 0.1 * wide)
    gm = GaussianMixture(
        n_components=2,
        covariance_type="full",
        weights_init=np.array([0.3, 0.7]),
        means_init=np.zeros((2, 1)),
        precisions_init=np.array([[[narrow**-2]], [[wide**-2]]]),
        max_iter=500,
        tol=1e-6,
        random_state=seed,
    )
    gm.fit(mirrored)
    stds = np.sqrt(np.asarray(gm.covariances_).reshape(2))
    return StationaryDetector(
        (float(gm.weights_[0]), float(gm.weights_[1])),
        (float(gm.means_[0, 0]), float(gm.means_[1, 0])),
        (float(stds[0]), float(stds[1])),
        source or f"fitted to {v.size} speeds",
    )


def load_default_detector() -> StationaryDetector:
    """The detector shipped with the package (``default_detector.json``).

    It was fitted by ``scripts/fit_default_detector.py`` to a synthetic operator recording
    (:func:`teleosand.control.recording.synthetic_operator_recording`, seed 0).

    Examples
    --------
    >>> d = load_default_detector()
    >>> d.probability(0.0) > 0.5 > d.probability(0.05)
    True
    """
    text = resources.files(__package__).joinpath("default_detector.json").read_text("utf-8")
    return StationaryDetector.from_json(text)


class StationaryFilter:
    """First-order low-pass of the stationary probability, and the 0.5 decision.

    Parameters
    ----------
    tau : float
        Time constant, s (0.05 s in the thesis).
    threshold : float
        The sander counts as stationary while the filtered probability exceeds this.

    Notes
    -----
    The update is the exact response of ``tau y' + y = p`` with ``p`` held over the step,
    so it does not depend on the tick rate.

    Examples
    --------
    >>> f = StationaryFilter(0.05)
    >>> _ = f.update(0.0, 1.0)
    >>> round(f.update(0.05, 1.0), 4)  # one time constant of p = 1: 1 - 1/e
    0.6321
    """

    __slots__ = ("_t", "tau", "threshold", "value")

    def __init__(self, tau: float = 0.05, threshold: float = 0.5) -> None:
        if not (math.isfinite(tau) and tau > 0.0):
            raise ParameterOutOfRangeError("stationary_tau", tau, "finite and > 0 s")
        if not (0.0 < threshold < 1.0):
            raise ParameterOutOfRangeError("stationary_threshold", threshold, "in (0, 1)")
        self.tau = tau
        self.threshold = threshold
        self.value = 0.0
        self._t: float | None = None

    def reset(self) -> None:
        """Forget the history: the filtered probability restarts at 0 (not stationary)."""
        self.value = 0.0
        self._t = None

    def update(self, t: float, p: float) -> float:
        """Feed probability ``p`` at time ``t`` (s); return the filtered probability."""
        if self._t is not None and t > self._t:
            self.value += -math.expm1(-(t - self._t) / self.tau) * (p - self.value)
        self._t = t if self._t is None else max(self._t, t)
        return self.value

    @property
    def stationary(self) -> bool:
        """Whether the filtered probability exceeds the threshold."""
        return self.value > self.threshold


class MixtureTracker:
    """The thesis's detector at run time: the mixture's posterior, low-pass filtered.

    Parameters
    ----------
    detector : StationaryDetector
    tau : float
        The filter's time constant, s.
    threshold : float
        The decision threshold on the filtered probability.

    Notes
    -----
    Same interface as :class:`MotionCueTracker`; the commanded velocity is ignored.
    """

    __slots__ = ("_filter", "detector")

    def __init__(self, detector: StationaryDetector, tau: float, threshold: float) -> None:
        self.detector = detector
        self._filter = StationaryFilter(tau, threshold)

    @property
    def value(self) -> float:
        """The filtered probability of "stationary", 0..1."""
        return self._filter.value

    def reset(self) -> None:
        """Forget the history."""
        self._filter.reset()

    def update(
        self,
        t: float,
        vx: float,
        vy: float,
        command: tuple[float, float] | None = None,
        command_stamp: float | None = None,
    ) -> float:
        """Feed the measured velocity (m/s) at time ``t`` (s); return the filtered probability."""
        return self._filter.update(t, self.detector.probability(math.hypot(vx, vy)))


@dataclass(frozen=True, slots=True)
class MotionCueDetector:
    """Stationary detection from the operator's commands, checked against the measurement.

    The robot follows the operator's velocity commands ``command_lead`` s late, so the
    controller knows the robot's velocity now and over the next ``command_lead`` s from the
    commands it has sent. The sander is **stationary** from the moment the commands say the
    robot is at rest and will stay at rest for ``look_ahead`` s more, and stays stationary
    until they say it moves. A reversal passes through zero and moves on at once, and a
    creep is a command that is slow but not zero: neither is rest. The measured velocity
    vetoes both decisions: a robot whose vector-averaged measured speed exceeds
    ``moving_speed`` is not stationary, whatever was commanded.

    Without a command (none given, none finite, or none newer than ``command_timeout``)
    the controller's mixture decides (:class:`MixtureTracker`, the thesis's method), or
    nothing is stationary if it has none.

    Parameters
    ----------
    command_lead : float
        How long after a command the robot executes it, s (App. A: about 250 ms; 0 for a
        robot that is where its commands put it).
    look_ahead : float
        How long the commands must stay at rest beyond the robot's present before the
        sander counts as stationary, s. Only ``command_lead`` of it is known: the rest of it
        the commands must already have been at rest (the time since the last motion).
    rest_command : float
        Commanded speeds up to this are rest, m/s (a released stick commands exactly zero).
    moving_speed : float
        A vector-averaged measured speed above this is motion, m/s.
    velocity_tau : float
        Time constant of the measured velocity's vector average, s.
    command_timeout : float
        A command older than this (s) no longer counts, or than two tick gaps if that is
        longer: the loop commands the robot after the controller's step, so the newest
        command it hands is always one tick gap old, and a loop at 10 Hz or slower (a gap
        of ``command_timeout`` or more) would otherwise never use a command.

    Examples
    --------
    >>> d = MotionCueDetector()
    >>> d.command_lead, d.look_ahead
    (0.25, 0.15)
    """

    command_lead: float = 0.25
    look_ahead: float = 0.15
    rest_command: float = 1e-5
    moving_speed: float = 0.01
    velocity_tau: float = 0.02
    command_timeout: float = 0.1

    def __post_init__(self) -> None:
        for name, unit in (("command_lead", "s"), ("look_ahead", "s"), ("rest_command", "m/s")):
            object.__setattr__(self, name, at_least(f"cues.{name}", getattr(self, name), unit))
        for name, unit in (
            ("moving_speed", "m/s"),
            ("velocity_tau", "s"),
            ("command_timeout", "s"),
        ):
            value = at_least(f"cues.{name}", getattr(self, name), unit, strict=True)
            object.__setattr__(self, name, value)


class MotionCueTracker:
    """A :class:`MotionCueDetector` at run time: its history and its decision.

    Parameters
    ----------
    cues : MotionCueDetector
    fallback : MixtureTracker, optional
        What decides while there is no usable command; fed every tick, so that it is
        ready when the commands stop.

    Attributes
    ----------
    value : float
        With a command: 1.0 while the sander is judged stationary, else 0.0. Without: the
        fallback's filtered probability (0.0 with no fallback).

    Examples
    --------
    >>> tr = MotionCueTracker(MotionCueDetector(command_lead=0.1, look_ahead=0.05))
    >>> for k in range(100):  # the operator commands rest from t = 0 on
    ...     v = tr.update(k * 0.01, 0.0, 0.0, (0.0, 0.0), k * 0.01)
    >>> v
    1.0
    >>> tr.update(1.0, 0.0, 0.0, (0.1, 0.0), 1.0)  # moves again: the robot, 0.1 s later
    1.0
    >>> [tr.update(1.0 + k * 0.01, 0.0, 0.0, (0.1, 0.0), 1.0 + k * 0.01) for k in (9, 10)]
    [1.0, 0.0]
    """

    __slots__ = (
        "_command_at",
        "_first_command",
        "_held",
        "_t",
        "_tick",
        "_transitions",
        "_vx",
        "_vy",
        "cues",
        "fallback",
        "value",
    )

    def __init__(self, cues: MotionCueDetector, fallback: MixtureTracker | None = None) -> None:
        self.cues = cues
        self.fallback = fallback
        self.value = 0.0
        self._held = False
        self._transitions: deque[tuple[float, bool]] = deque()  # (stamp, command at rest)
        self._first_command = math.inf
        self._command_at = -math.inf
        self._t: float | None = None
        self._tick = math.nan  # the last update's time, s
        self._vx = self._vy = 0.0

    def reset(self) -> None:
        """Forget the history: not stationary, no commands seen."""
        self.value = 0.0
        self._held = False
        self._transitions.clear()
        self._first_command = math.inf
        self._command_at = -math.inf
        self._t = None
        self._tick = math.nan
        self._vx = self._vy = 0.0
        if self.fallback is not None:
            self.fallback.reset()

    def _averaged_speed(self, t: float, vx: float, vy: float) -> float:
        """Update the measured velocity's vector average; return its magnitude, m/s."""
        if not (math.isfinite(vx) and math.isfinite(vy)):
            return math.inf  # a broken measurement is no evidence of rest
        if self._t is None:
            self._vx, self._vy, self._t = vx, vy, t
        elif t > self._t:
            k = -math.expm1(-(t - self._t) / self.cues.velocity_tau)
            self._vx += k * (vx - self._vx)
            self._vy += k * (vy - self._vy)
            self._t = t
        return math.hypot(self._vx, self._vy)

    def _record(self, t: float, command: object, stamp: object) -> None:
        """Keep a command's rest/motion transition; a broken or future command is none."""
        if command is None:
            return
        try:
            cx, cy = float(command[0]), float(command[1])  # type: ignore[index]
            s = t if stamp is None else float(stamp)  # type: ignore[arg-type]
        except (TypeError, ValueError, IndexError, KeyError, OverflowError):
            return
        if not (math.isfinite(cx) and math.isfinite(cy) and self._command_at <= s <= t):
            return
        rest = math.hypot(cx, cy) <= self.cues.rest_command
        if not self._transitions or self._transitions[-1][1] is not rest:
            self._transitions.append((s, rest))
        self._command_at = s
        self._first_command = min(self._first_command, s)

    def update(
        self,
        t: float,
        vx: float,
        vy: float,
        command: tuple[float, float] | None = None,
        command_stamp: float | None = None,
    ) -> float:
        """Feed one tick; return 1.0 if the sander is stationary, else 0.0 (see ``value``).

        Parameters
        ----------
        t : float
            Tick time, s.
        vx, vy : float
            Measured velocity, m/s.
        command : tuple of float, optional
            The operator's newest velocity command to the robot, m/s.
        command_stamp : float, optional
            When that command was issued, s; ``t`` if None.
        """
        c = self.cues
        speed = self._averaged_speed(t, vx, vy)
        p = 0.0 if self.fallback is None else self.fallback.update(t, vx, vy)
        self._record(t, command, command_stamp)
        now = t - c.command_lead  # the robot executes now what was commanded then
        gap, self._tick = t - self._tick, t
        # the last tick's command is one gap old: a slow loop's is still current
        timeout = max(c.command_timeout, 2.0 * gap) if gap > 0.0 else c.command_timeout
        if not (self._first_command <= now and 0.0 <= t - self._command_at <= timeout):
            self._held = False
            self.value = p
            return p
        tr = self._transitions
        while len(tr) > 1 and tr[1][0] <= now:
            tr.popleft()
        at_rest = tr[0][1] and speed <= c.moving_speed
        if at_rest and not self._held:
            # Entering: the rest must last look_ahead, as far as the commands tell; what
            # they cannot tell yet (look_ahead beyond command_lead), it must have lasted.
            known = min(c.look_ahead, c.command_lead)
            at_rest = (len(tr) == 1 or tr[1][0] > now + known) and (
                tr[0][0] <= now - (c.look_ahead - known)
            )
        self._held = at_rest
        self.value = 1.0 if at_rest else 0.0
        return self.value
