"""Paths of the pad centre over a part, sampled in time.

A trajectory gives the pad centre's position and velocity at its own sample times
(:class:`Samples`, SI units); the simulator integrates the removal over those samples with
trapezoidal weights, so a trajectory that ends where it began (whole periods of a sinusoid)
is integrated with the periodic rectangle rule.
"""

from __future__ import annotations

import csv
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..checks import at_least, finite_array, positive, scalar
from ..errors import FieldError

__all__ = ["Recorded", "Samples", "Sinusoid", "Trajectory", "TrapezoidalMotion"]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Samples:
    """Pad-centre positions (m) and velocities (m/s) at sample times (s).

    Attributes
    ----------
    t, x, y, vx, vy : ndarray
        One value per sample; ``t`` strictly increasing.
    """

    t: Array
    x: Array
    y: Array
    vx: Array
    vy: Array

    def __post_init__(self) -> None:
        n = None
        for name in ("t", "x", "y", "vx", "vy"):
            unit = {"t": "s", "x": "m", "y": "m"}.get(name, "m/s")
            arr = finite_array(f"trajectory.{name}", getattr(self, name), unit)
            if arr.ndim != 1 or (n is not None and arr.size != n):
                raise FieldError(
                    f"trajectory.{name}", arr.shape, f"a 1-D array of {n or 'N'} samples"
                )
            n = arr.size
            object.__setattr__(self, name, arr)
        if n is None or n < 2:
            raise FieldError("trajectory", n, "at least 2 samples")
        steps = np.diff(self.t)
        if np.any(steps <= 0.0):
            i = int(np.argmax(steps <= 0.0))
            raise FieldError(
                f"trajectory.t[{i + 1}]", float(self.t[i + 1]), f"> t[{i}] = {self.t[i]!r} s"
            )

    @property
    def speed(self) -> Array:
        """Travel speed, m/s."""
        return np.asarray(np.hypot(self.vx, self.vy))

    @property
    def duration(self) -> float:
        """Time from the first to the last sample, s."""
        return float(self.t[-1] - self.t[0])

    def weights(self) -> Array:
        """Trapezoidal quadrature weights of the samples, s (they sum to the duration)."""
        dt = np.diff(self.t)
        w = np.empty_like(self.t)
        w[0] = 0.5 * dt[0]
        w[-1] = 0.5 * dt[-1]
        w[1:-1] = 0.5 * (dt[1:] + dt[:-1])
        return w


class Trajectory(ABC):
    """A path of the pad centre, sampled at its own sample times."""

    @abstractmethod
    def samples(self) -> Samples:
        """Positions and velocities at the sample times."""

    @property
    @abstractmethod
    def label(self) -> str:
        """A short description for tables and figure titles."""

    @property
    def passes(self) -> int | None:
        """How many times the pad crosses a point in the middle of its path, if known.

        A depth controller removes its depth once per pass, so the depth expected there is
        ``passes * depth``.
        """
        return None


@dataclass(frozen=True, slots=True)
class Sinusoid(Trajectory):
    """Back and forth along a line, ``s(t) = amplitude * sin(2 pi t / period)`` (ch. 4).

    Parameters
    ----------
    amplitude : float
        Half the stroke, m (104 mm flat, 85 mm curved in the thesis).
    period : float
        Period, s (4 s in the thesis).
    periods : int
        Number of whole periods, >= 1.
    sample_rate : float
        Samples per second, Hz; the simulator's time step is its inverse.
    centre_x, centre_y : float
        Centre of the stroke, m.
    direction : float
        Angle of the stroke from the part's x axis, rad.

    Examples
    --------
    >>> s = Sinusoid(0.085, 4.0, 1, 1000.0).samples()
    >>> s.t.size, round(float(s.speed.max()), 4)  # 4001 samples, peak 2 pi A / T
    (4001, 0.1335)
    """

    amplitude: float
    period: float
    periods: int
    sample_rate: float
    centre_x: float = 0.0
    centre_y: float = 0.0
    direction: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", at_least("trajectory.amplitude", self.amplitude, "m"))
        object.__setattr__(self, "period", positive("trajectory.period", self.period, "s"))
        if isinstance(self.periods, bool) or not isinstance(self.periods, int) or self.periods < 1:
            raise FieldError("trajectory.periods", self.periods, "a whole number >= 1")
        object.__setattr__(
            self, "sample_rate", positive("trajectory.sample_rate", self.sample_rate, "Hz")
        )
        for name in ("centre_x", "centre_y"):
            object.__setattr__(self, name, scalar(f"trajectory.{name}", getattr(self, name), "m"))
        object.__setattr__(self, "direction", scalar("trajectory.direction", self.direction, "rad"))

    @property
    def label(self) -> str:
        return (
            f"sinusoid A = {self.amplitude * 1e3:g} mm, T = {self.period:g} s, "
            f"{self.periods} period{'s' if self.periods > 1 else ''}"
        )

    @property
    def passes(self) -> int:
        return 2 * self.periods

    def samples(self) -> Samples:
        duration = self.periods * self.period
        n = max(1, round(duration * self.sample_rate))
        t = np.linspace(0.0, duration, n + 1)
        omega = 2.0 * math.pi / self.period
        s = self.amplitude * np.sin(omega * t)
        v = self.amplitude * omega * np.cos(omega * t)
        return _along_line(t, s, v, self.centre_x, self.centre_y, self.direction)


def _along_line(t: Array, s: Array, v: Array, x0: float, y0: float, direction: float) -> Samples:
    c, sn = math.cos(direction), math.sin(direction)
    # Exact zeros along the axes keep a pass along x exactly on the centreline.
    c, sn = (0.0 if abs(c) < 1e-15 else c), (0.0 if abs(sn) < 1e-15 else sn)
    return Samples(t, x0 + c * s, y0 + sn * s, c * v, sn * v)


@dataclass(frozen=True, slots=True)
class TrapezoidalMotion(Trajectory):
    """Strokes between two end points with a trapezoidal velocity profile (Figs 6.3, 7.1).

    Each stroke accelerates at ``max_acceleration`` up to ``max_speed``, cruises, and
    decelerates at ``max_deceleration`` to stop at the end point (a triangle when the
    stroke is too short to reach full speed); strokes alternate direction, with ``dwell``
    at rest between them. ``max_deceleration = inf`` stops at once, as the thesis's
    operator profiles allow.

    Parameters
    ----------
    start, end : tuple of float
        End points ``(x, y)``, m.
    max_speed : float
        m/s (0.126 m/s in sec. 6.1).
    max_acceleration : float
        m/s^2 (0.252 m/s^2 in sec. 6.1).
    max_deceleration : float or None
        m/s^2; None means equal to ``max_acceleration``; ``math.inf`` stops instantly.
    strokes : int
        Number of strokes, >= 1.
    dwell : float
        Rest between strokes, s.
    sample_rate : float
        Hz.

    Examples
    --------
    >>> m = TrapezoidalMotion((-0.08, 0.0), (0.08, 0.0), 0.126, 0.252, math.inf, 1, 0.0, 1000.0)
    >>> s = m.samples()
    >>> round(s.duration, 4), round(float(s.speed.max()), 3)  # 0.5 s ramp, 1.02 s cruise
    (1.5198, 0.126)
    """

    start: tuple[float, float]
    end: tuple[float, float]
    max_speed: float
    max_acceleration: float
    max_deceleration: float | None = None
    strokes: int = 1
    dwell: float = 0.0
    sample_rate: float = 1000.0
    _profile: tuple[float, float, float, float, float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("start", "end"):
            pt = getattr(self, name)
            if not isinstance(pt, Sequence) or len(pt) != 2:
                raise FieldError(f"trajectory.{name}", pt, "a point (x, y) in m")
            object.__setattr__(
                self,
                name,
                (
                    scalar(f"trajectory.{name}[0]", pt[0], "m"),
                    scalar(f"trajectory.{name}[1]", pt[1], "m"),
                ),
            )
        v = positive("trajectory.max_speed", self.max_speed, "m/s")
        a = positive("trajectory.max_acceleration", self.max_acceleration, "m/s^2")
        if self.max_deceleration is None:
            b = a
        elif isinstance(self.max_deceleration, float) and self.max_deceleration == math.inf:
            b = math.inf
        else:
            b = positive("trajectory.max_deceleration", self.max_deceleration, "m/s^2")
        if isinstance(self.strokes, bool) or not isinstance(self.strokes, int) or self.strokes < 1:
            raise FieldError("trajectory.strokes", self.strokes, "a whole number >= 1")
        object.__setattr__(self, "dwell", at_least("trajectory.dwell", self.dwell, "s"))
        object.__setattr__(
            self, "sample_rate", positive("trajectory.sample_rate", self.sample_rate, "Hz")
        )
        distance = math.dist(self.start, self.end)
        if distance <= 0.0:
            raise FieldError("trajectory.end", self.end, "a point other than the start")
        # Peak speed, then the durations of the ramp up, the cruise and the ramp down.
        brake = 0.0 if b == math.inf else 1.0 / (2.0 * b)
        reach = v * v * (1.0 / (2.0 * a) + brake)
        peak = v if reach <= distance else math.sqrt(distance / (1.0 / (2.0 * a) + brake))
        t_up = peak / a
        t_down = 0.0 if b == math.inf else peak / b
        t_cruise = (distance - peak * peak * (1.0 / (2.0 * a) + brake)) / peak
        object.__setattr__(self, "_profile", (peak, a, t_up, max(t_cruise, 0.0), t_down))

    @property
    def label(self) -> str:
        return (
            f"trapezoidal {self.strokes} stroke{'s' if self.strokes > 1 else ''}, "
            f"{self.max_speed:g} m/s, {self.max_acceleration:g} m/s^2"
        )

    @property
    def passes(self) -> int:
        return self.strokes

    @property
    def stroke_time(self) -> float:
        """Duration of one stroke, s."""
        _, _, t_up, t_cruise, t_down = self._profile
        return t_up + t_cruise + t_down

    def _stroke(self, tau: Array) -> tuple[Array, Array]:
        """Distance (m) and speed (m/s) along a stroke at times ``tau`` in [0, stroke_time)."""
        peak, a, t_up, t_cruise, t_down = self._profile
        t2 = t_up + t_cruise
        up = tau < t_up
        cruise = (tau >= t_up) & (tau < t2)
        s_up = 0.5 * a * t_up * t_up
        tb = np.clip(tau - t2, 0.0, None)
        b = peak / t_down if t_down > 0.0 else 0.0
        s = np.where(
            up,
            0.5 * a * tau * tau,
            np.where(
                cruise,
                s_up + peak * (tau - t_up),
                s_up + peak * t_cruise + peak * tb - 0.5 * b * tb * tb,
            ),
        )
        v = np.where(up, a * tau, np.where(cruise, peak, peak - b * tb))
        return s, v

    def samples(self) -> Samples:
        stroke = self.stroke_time
        cycle = stroke + self.dwell
        duration = self.strokes * stroke + (self.strokes - 1) * self.dwell
        n = max(1, round(duration * self.sample_rate))
        t = np.linspace(0.0, duration, n + 1)
        index = np.minimum((t // cycle).astype(int), self.strokes - 1)
        tau = t - index * cycle
        moving = tau < stroke
        s, v = self._stroke(np.where(moving, tau, 0.0))
        distance = math.dist(self.start, self.end)
        s = np.where(moving, s, distance)
        v = np.where(moving, v, 0.0)
        forward = index % 2 == 0
        pos = np.where(forward, s, distance - s)  # distance from the start point
        vel = np.where(forward, v, -v)
        ux = (self.end[0] - self.start[0]) / distance
        uy = (self.end[1] - self.start[1]) / distance
        return Samples(t, self.start[0] + ux * pos, self.start[1] + uy * pos, ux * vel, uy * vel)


@dataclass(frozen=True, slots=True)
class Recorded(Trajectory):
    """A recorded path: pad-centre positions at given times; velocities by differences.

    Parameters
    ----------
    t : array_like
        Sample times, s, strictly increasing.
    x, y : array_like
        Pad-centre positions, m.
    name : str
        Where the record came from, for labels.

    Notes
    -----
    Velocities are second-order central differences (``numpy.gradient`` with the sample
    times), one-sided at the two ends.

    Examples
    --------
    >>> r = Recorded([0.0, 0.5, 1.0], [0.0, 0.05, 0.1], [0.0, 0.0, 0.0])
    >>> r.samples().vx.round(12).tolist()
    [0.1, 0.1, 0.1]
    """

    t: Any
    x: Any
    y: Any
    name: str = "record"

    def __post_init__(self) -> None:
        for key, unit in (("t", "s"), ("x", "m"), ("y", "m")):
            arr = finite_array(f"trajectory.{key}", getattr(self, key), unit)
            if arr.ndim != 1 or arr.size < 2:
                raise FieldError(f"trajectory.{key}", arr.shape, "a 1-D array of >= 2 samples")
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        if not self.t.size == self.x.size == self.y.size:
            raise FieldError(
                "trajectory", (self.t.size, self.x.size, self.y.size), "t, x, y of equal length"
            )

    @property
    def label(self) -> str:
        return f"recorded {self.name} ({self.t.size} samples)"

    def samples(self) -> Samples:
        s = Samples(self.t, self.x, self.y, np.zeros(self.t.size), np.zeros(self.t.size))
        # Samples has checked that t increases before the differences divide by its steps.
        return Samples(
            s.t, s.x, s.y, np.gradient(s.x, s.t, edge_order=2), np.gradient(s.y, s.t, edge_order=2)
        )

    @classmethod
    def from_csv_text(
        cls, text: str, source: str, *, time_scale: float = 1.0, length_scale: float = 1.0
    ) -> Recorded:
        """Parse CSV ``text`` with columns ``t``, ``x``, ``y`` (named in a header row).

        Other columns are ignored. ``source`` names the file in errors and the trajectory;
        ``time_scale`` (s per file unit) and ``length_scale`` (m per file unit) convert the
        numbers to SI. A missing column, a number that does not parse, NaN or infinity
        raises :class:`~teleosand.errors.FieldError` naming the file, line and column.
        (Scenario files name the CSV file; :mod:`teleosand.files.scenario` reads it.)
        """
        p = Path(source)
        where = "trajectory.file"
        rows = list(csv.reader(text.splitlines()))
        if not rows:
            raise FieldError(where, str(p), "a CSV file with a header row t,x,y")
        header = [h.strip() for h in rows[0]]
        missing = [c for c in ("t", "x", "y") if c not in header]
        if missing:
            raise FieldError(
                where, f"{p}: header {header}", f"a header naming columns t, x, y (no {missing})"
            )
        cols = {c: header.index(c) for c in ("t", "x", "y")}
        data: dict[str, list[float]] = {"t": [], "x": [], "y": []}
        for line, row in enumerate(rows[1:], start=2):
            if not row or all(not cell.strip() for cell in row):
                continue
            for c, i in cols.items():
                cell = row[i].strip() if i < len(row) else ""
                try:
                    value = float(cell)
                except ValueError:
                    value = math.nan
                if not math.isfinite(value):
                    raise FieldError(
                        where, f"{p}:{line} {c} = {cell!r}", "a finite number in every row"
                    )
                data[c].append(value)
        scale = {"t": time_scale, "x": length_scale, "y": length_scale}
        t, x, y = (np.asarray(data[c]) * scale[c] for c in ("t", "x", "y"))
        return cls(t, x, y, name=p.name)
