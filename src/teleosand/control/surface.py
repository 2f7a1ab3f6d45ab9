"""Sanding to the surface: the removal tracked tick by tick and the depth still to remove.

:class:`RemovalTracker` accumulates Preston's removal (thesis eq. 3.1) on the controller's own
grid from the forces it applies, with the simulator's own compiled kernel
(:mod:`teleosand.removal._accumulate`), so that the tracked map is the simulator's map of the
same run. :class:`SurfaceTarget` compares it with an :class:`~teleosand.parts.ExcessMap`: what
remains is the excess less the removal, and the depth to ask under the pad is bounded so that
the surface never goes below the nominal one by more than a tolerance.

Examples
--------
>>> import numpy as np
>>> from teleosand.parts import ExcessMap
>>> from teleosand.removal import Preston, Sander
>>> pad = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
>>> x, y = np.arange(-0.1, 0.1001, 1e-3), np.arange(-0.05, 0.0501, 1e-3)
>>> tracker = RemovalTracker(x, y, pad, Preston(1.362e-9))
>>> for k in range(101):  # 1 s at 0.05 m/s along x, 40 N
...     tracker.add(0.01 * k, -0.025 + 5e-4 * k, 0.0, 0.05, 0.0, 40.0, 0.0, 0.0, 0.0)
>>> round(float(tracker.removed.max()) * 1e6, 2)  # um
14.73
>>> goal = SurfaceTarget(ExcessMap(x, y, np.full((y.size, x.size), 20e-6)), tolerance=2e-6)
>>> d = goal.target_depth(tracker, 0.0, 0.0, 0.044, 50e-6)
>>> d.reason, round(d.depth * 1e6, 2)
('remaining', 7.27)
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from typing import Literal

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import curvature_pair, finite, finite_array, non_negative, positive
from ..errors import FieldError, InvalidParameterError
from ..parts import ExcessMap
from ..removal import OrbitSpeed, PadRotationSpeed, Preston, Sander, SpeedModel, _accumulate

__all__ = ["RemovalFit", "RemovalTracker", "SurfaceDemand", "SurfaceTarget", "fit_removal_factor"]

Array = NDArray[np.float64]
Reason = Literal["remaining", "done", "hole", "off_map", "stale_map"]


def _grid_axes(x: ArrayLike, y: ArrayLike) -> tuple[Array, Array, float]:
    """The axes as contiguous arrays and their common spacing, m."""
    xs = np.ascontiguousarray(finite_array("x", x, "m").ravel())
    ys = np.ascontiguousarray(finite_array("y", y, "m").ravel())
    if xs.size < 2 or ys.size < 2:
        raise InvalidParameterError("x, y", f"{xs.size} x {ys.size}", "at least 2 x 2 points")
    spacing = float(xs[1] - xs[0])
    for name, a in (("x", xs), ("y", ys)):
        steps = np.diff(a)
        if not (steps > 0.0).all() or not np.allclose(steps, spacing, rtol=1e-9, atol=0.0):
            raise InvalidParameterError(
                name, "uneven, decreasing or of another step",
                f"increasing by one step for x and y ({spacing!r} m)",
            )  # fmt: skip
    return xs, ys, spacing


class RemovalTracker:
    """Preston removal accumulated on a grid of the part frame, one tick at a time.

    Each :meth:`add` closes the interval since the previous tick with the trapezoidal rule:
    half of it at the previous tick's contact, half at this one's, which sums to the
    simulator's quadrature weights (:meth:`teleosand.sim.Samples.weights`). The pressure is
    added by the simulator's compiled kernel, on the rows and chords of the grid under the pad
    only, so a tick costs the pad's window, not the grid.

    Parameters
    ----------
    x, y : array_like
        The grid's axes in the part frame, m, increasing by the same step.
    sander : Sander
        The round orbital sander (pad radius, stiffness).
    preston : Preston
        Preston coefficient.
    speed_model : SpeedModel, optional
        Mean abrasive speed; the thesis's ``OrbitSpeed()`` by default. A model that varies
        over the pad (``PadRotationSpeed``) is refused: the compiled kernel takes one speed.
    max_step : float, optional
        Split an interval over which the pad moved further than this (m) into equal steps no
        longer, the contact interpolated linearly between the two ticks' (position, velocity,
        force, curvatures, the ``k2`` direction, the speed scale): the trapezoidal rule over
        the pad's path, as the virtual station samples its frames, where ticks far apart
        leave a ripple of the step's length on a small contact. None (the default): the
        ticks alone, the simulator's quadrature of the same samples.

    Notes
    -----
    The force is the force on the part (measured, or commanded through an ideal actuation);
    the pad is taken to lie wholly on the part (no overhang) and the sheet fresh (no wear).

    Examples
    --------
    >>> import numpy as np
    >>> from teleosand.removal import Preston, Sander
    >>> pad = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)
    >>> g = np.arange(-0.06, 0.0601, 1e-3)
    >>> tr = RemovalTracker(g, g, pad, Preston(1.362e-9))
    >>> tr.add(0.0, 0.0, 0.0, 0.0, 0.0, 40.0, 0.0, 0.0, 0.0)
    >>> tr.add(1.0, 0.0, 0.0, 0.0, 0.0, 40.0, 0.0, 0.0, 0.0)  # 1 s at rest, 40 N
    >>> round(float(tr.removed[60, 60]) * 1e6, 3)  # um at the centre
    14.735
    """

    def __init__(
        self,
        x: ArrayLike,
        y: ArrayLike,
        sander: Sander,
        preston: Preston,
        speed_model: SpeedModel | None = None,
        max_step: float | None = None,
    ) -> None:
        if not isinstance(sander, Sander):
            raise FieldError("sander", repr(sander), "a teleosand.removal.Sander")
        if not isinstance(preston, Preston):
            raise FieldError("preston", repr(preston), "a teleosand.removal.Preston")
        model = OrbitSpeed() if speed_model is None else speed_model
        if isinstance(model, PadRotationSpeed):
            raise FieldError(
                "speed_model", "PadRotationSpeed", "a speed constant over the pad (OrbitSpeed)"
            )
        self.x, self.y, self.spacing = _grid_axes(x, y)
        self.sander = sander
        self.preston = preston
        self.speed_model = model
        self.max_step = None if max_step is None else positive("max_step", max_step, "m")
        self._depth = np.zeros((self.y.size, self.x.size))
        # t, x, y, e2x, e2y, k1, k2, offset, rate, then vx, vy, force, speed scale
        self._last: tuple[float, ...] | None = None
        self._one = {n: np.empty(1) for n in ("cx", "cy", "e2x", "e2y", "k1", "k2", "d", "c")}
        self._half = np.full(1, sander.pad_radius)
        self._active = np.ones(1, dtype=np.bool_)
        self._scratch: Array | None = None  # pending()'s map, zero outside its calls

    @property
    def removed(self) -> Array:
        """The removal tracked so far, m, shape ``(y.size, x.size)`` (a read-only view)."""
        view = self._depth.view()
        view.setflags(write=False)
        return view

    @property
    def last_time(self) -> float | None:
        """Time of the last tick, s; None before the first."""
        return None if self._last is None else self._last[0]

    def reset(self) -> None:
        """Forget the removal so far (after a re-scan); the last tick is kept, so the next
        tick's interval still starts there."""
        self._depth[:] = 0.0

    def interrupt(self) -> None:
        """Forget the last tick, keeping the removal: the next tick starts a new interval
        (after a clock that stepped back, whose interval has no length to count)."""
        self._last = None

    def add(
        self,
        t: float,
        x: float,
        y: float,
        vx: float,
        vy: float,
        force: float,
        k1: float,
        k2: float,
        heading: float,
        speed_scale: float = 1.0,
    ) -> None:
        """Account for the interval since the last tick, ending at this tick's contact.

        Parameters
        ----------
        t : float
            Time of the tick, s, later than the last one.
        x, y : float
            Pad centre in the part frame, m.
        vx, vy : float
            Pad velocity in the part frame, m/s.
        force : float
            Normal force on the part, N, ``>= 0``.
        k1, k2 : float
            Principal curvatures under the pad centre, 1/m, ``k1 >= k2``.
        heading : float
            Signed angle from the direction of travel to the ``k2`` principal direction, rad,
            counter-clockwise (from the part's x axis when at rest). Its magnitude is the
            heading of the law; the sign tells the two mirror images apart.
        speed_scale : float
            The abrasive speed relative to the speed model's at this speed, ``>= 0`` (a
            drive measured at ``w`` of its nominal ``w0``: ``w / w0``); 1 is the simulator's.

        Raises
        ------
        InvalidParameterError
            A non-finite input, a negative force, ``k1 < k2``, or a tick not later than the
            last one; the tracked state is then left as it was.
        """
        now = self._contact(t, x, y, vx, vy, force, k1, k2, heading, speed_scale)
        if self._last is not None:
            self._interval(self._last, now, self._depth)
        self._last = now

    def pending(
        self,
        t: float,
        x: float,
        y: float,
        vx: float,
        vy: float,
        force: float,
        k1: float,
        k2: float,
        heading: float,
        speed_scale: float = 1.0,
        *,
        ahead: float = 0.0,
        decay: float = 0.0,
    ) -> tuple[slice, slice, Array]:
        """The removal not counted yet if this tick's contact is added and then held on.

        What :meth:`add` of the same arguments would add (half of the interval since the last
        tick at the last contact, half at this one) plus ``ahead`` seconds more of this
        force, then its decay, with the pad going on at ``(vx, vy)`` (and, with a decay,
        also back against it), without changing the tracked state: the look-ahead of a
        controller that must not let any cell go too deep before its next tick, nor while
        the force falls after it lifts the pad there.

        Parameters
        ----------
        t, x, y, vx, vy, force, k1, k2, heading, speed_scale
            As :meth:`add`.
        ahead : float
            Time the force is held after ``t``, s, ``>= 0``.
        decay : float
            Time constant of the force's fall after that, s, ``>= 0`` (a force unit's
            first-order response to a lift); the fall's removal is the trapezoidal rule at
            0.5, 1, 2, 3, 4 and 6 time constants, which over-counts a convex fall, and the
            rest beyond at the last.

        Returns
        -------
        (slice, slice, ndarray)
            The rows and columns of the grid the removal reaches, and the removal there, m.
        """
        now = self._contact(t, x, y, vx, vy, force, k1, k2, heading, speed_scale)
        held = float(non_negative("ahead", ahead, "s"))
        tau = float(non_negative("decay", decay, "s"))
        R = self.sander.pad_radius
        steps = [(held, 1.0)] if held > 0.0 else []
        if tau > 0.0 and now[11] > 0.0:
            steps += [(held + tau * k, math.exp(-k)) for k in (0.5, 1.0, 2.0, 3.0, 4.0, 6.0)]
        # The contacts ahead, the force held and then falling: along the velocity, and (with
        # a fall) back against it too, since a pad about to reverse at the end of a stroke
        # comes back over its own track while the force falls.
        paths = [[now]]
        for sign in (1.0, -1.0) if tau > 0.0 else (1.0,):
            path = paths[-1] if sign > 0.0 else [now]
            for s_ahead, share in steps:
                path.append(self._contact(
                    now[0] + s_ahead, now[1] + sign * now[9] * s_ahead,
                    now[2] + sign * now[10] * s_ahead, sign * now[9], sign * now[10],
                    now[11] * share, now[5], now[6], heading, now[12],
                ))  # fmt: skip
            if sign < 0.0:
                paths.append(path)
        centres = [(c[1], c[2]) for path in paths for c in path]
        if self._last is not None:
            centres.append((self._last[1], self._last[2]))
        cols = slice(
            int(np.searchsorted(self.x, min(c[0] for c in centres) - R)),
            int(np.searchsorted(self.x, max(c[0] for c in centres) + R, "right")),
        )
        rows = slice(
            int(np.searchsorted(self.y, min(c[1] for c in centres) - R)),
            int(np.searchsorted(self.y, max(c[1] for c in centres) + R, "right")),
        )
        scratch = self._scratch
        if scratch is None:
            scratch = self._scratch = np.zeros_like(self._depth)
        if self._last is not None:
            self._interval(self._last, now, scratch)
        for path in paths:
            for a, b in itertools.pairwise(path):
                self._interval(a, b, scratch)
            if len(path) > 1 and tau > 0.0:  # the fall beyond six time constants, at the last
                self._press(path[-1], tau, scratch)
        window = scratch[rows, cols].copy()
        scratch[rows, cols] = 0.0  # the kernel touches the pads' windows only: all clean again
        return rows, cols, window

    def _contact(
        self,
        t: float,
        x: float,
        y: float,
        vx: float,
        vy: float,
        force: float,
        k1: float,
        k2: float,
        heading: float,
        speed_scale: float,
    ) -> tuple[float, ...]:
        """The checked contact of a tick: ``(t, x, y, e2x, e2y, k1, k2, offset, rate)``."""
        tt = float(finite("t", t, "s"))
        px, py = float(finite("x", x, "m")), float(finite("y", y, "m"))
        ux, uy = float(finite("vx", vx, "m/s")), float(finite("vy", vy, "m/s"))
        f = float(non_negative("force", force, "N"))
        c1, c2 = (float(c) for c in curvature_pair(k1, k2))
        hd = float(finite("heading", heading, "rad"))
        scale = float(non_negative("speed_scale", speed_scale, ""))
        if self._last is not None and not tt > self._last[0]:
            raise InvalidParameterError(
                "t", tt, f"> {self._last[0]!r} s, the last tick's time (ticks in time order)"
            )
        R = self.sander.pad_radius
        force_a = np.array([f])
        offset, _ = _accumulate.contacts_for_forces(
            force_a, np.array([c1]), np.array([c2]), R, self.sander.stiffness
        )
        speed = math.hypot(ux, uy)
        travel = math.atan2(uy, ux) if speed > 0.0 else 0.0
        e2x, e2y = math.cos(travel + hd), math.sin(travel + hd)
        # an array, as the simulator asks, so that the speed is the same to the last bit
        mean = self.speed_model.mean_speed(self.sander, np.array([speed]))
        abrasive = float(np.broadcast_to(np.asarray(mean, dtype=np.float64), (1,))[0])
        if scale != 1.0:
            abrasive *= scale
        rate = self.preston.coefficient * abrasive if f > 0.0 else 0.0
        return (tt, px, py, e2x, e2y, c1, c2, float(offset[0]), rate, ux, uy, f, scale)

    def _interval(self, a: tuple[float, ...], b: tuple[float, ...], into: Array) -> None:
        """Add the interval from contact ``a`` to contact ``b`` to ``into``: half at each, or
        with ``max_step`` the trapezoidal rule over the interpolated path."""
        dt = b[0] - a[0]
        step = self.max_step
        moved = math.hypot(b[1] - a[1], b[2] - a[2])
        if step is None or moved <= step:
            self._press(a, 0.5 * dt, into)
            self._press(b, 0.5 * dt, into)
            return
        n = math.ceil(moved / step) + 1
        s = np.linspace(0.0, 1.0, n)

        def lerp(k: int) -> Array:
            return np.asarray(a[k] + s * (b[k] - a[k]))

        e2x, e2y = b[3], b[4]
        if a[3] * e2x + a[4] * e2y < 0.0:  # an axis: the same one either way round
            e2x, e2y = -e2x, -e2y
        ex, ey = a[3] + s * (e2x - a[3]), a[4] + s * (e2y - a[4])
        norm = np.hypot(ex, ey)
        ex, ey = ex / norm, ey / norm
        k1, k2, force = lerp(5), lerp(6), lerp(11)
        offset, _ = _accumulate.contacts_for_forces(
            force, k1, k2, self.sander.pad_radius, self.sander.stiffness
        )
        speed = np.hypot(lerp(9), lerp(10))
        mean = np.broadcast_to(
            np.asarray(self.speed_model.mean_speed(self.sander, speed), dtype=np.float64), (n,)
        )
        rate = np.where(force > 0.0, self.preston.coefficient * mean * lerp(12), 0.0)
        weight = np.full(n, dt / (n - 1))
        weight[0] = weight[-1] = 0.5 * dt / (n - 1)
        half = np.full(n, self.sander.pad_radius)
        _accumulate.accumulate(
            into, self.x, self.y, self.spacing, lerp(1), lerp(2), np.ascontiguousarray(ex),
            np.ascontiguousarray(ey), k1, k2, offset, rate * weight, half, half,
            np.ones(n, dtype=np.bool_), self.sander.pad_radius**2, self.sander.stiffness, 0, n,
        )  # fmt: skip

    def _press(self, s: tuple[float, ...], dt: float, into: Array | None = None) -> None:
        """Add ``dt`` seconds of the contact ``s`` with the simulator's kernel (to the tracked
        removal, or ``into`` another map of the grid)."""
        _, px, py, e2x, e2y, c1, c2, d, rate = s[:9]
        if rate == 0.0:
            return
        one = self._one
        for name, v in zip(("cx", "cy", "e2x", "e2y", "k1", "k2", "d", "c"),
                           (px, py, e2x, e2y, c1, c2, d, rate * dt), strict=True):  # fmt: skip
            one[name][0] = v
        depth = self._depth if into is None else into
        _accumulate.accumulate(
            depth, self.x, self.y, self.spacing, one["cx"], one["cy"], one["e2x"], one["e2y"],
            one["k1"], one["k2"], one["d"], one["c"], self._half, self._half, self._active,
            self.sander.pad_radius**2, self.sander.stiffness, 0, 1,
        )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def _disk_remaining(
    thickness: np.ndarray,
    removed: np.ndarray,
    X: np.ndarray,
    Y: np.ndarray,
    i0: int,
    i1: int,
    j0: int,
    j1: int,
    px: float,
    py: float,
    r2: float,
) -> tuple[int, bool, float, float]:
    """Over the cells of rows ``i0:i1`` and columns ``j0:j1`` within ``r2`` (m^2) of
    ``(px, py)``: their number, whether any is unknown (NaN), and the sum and the least of
    ``thickness - removed`` (m) - one pass, no temporary arrays."""
    count = 0
    total = 0.0
    low = math.inf
    h = X[1] - X[0] if X.size > 1 else 1.0
    for i in range(i0, i1):
        dy = Y[i] - py
        chord2 = r2 - dy * dy
        if chord2 < 0.0:
            continue
        chord = math.sqrt(chord2)
        # the row's chord, one spare column each side; the test below decides each cell
        a = max(j0, math.floor((px - chord - X[0]) / h) - 1)
        b = min(j1, math.ceil((px + chord - X[0]) / h) + 2)
        for j in range(a, b):
            dx = X[j] - px
            if dx * dx + dy * dy <= r2:
                left = thickness[i, j] - removed[i, j]
                if math.isnan(left):
                    return count + 1, True, total, low
                count += 1
                total += left
                low = min(low, left)
    return count, False, total, low


@dataclass(frozen=True, slots=True)
class SurfaceDemand:
    """The depth to ask under the pad now and why.

    Attributes
    ----------
    depth : float
        Average depth to remove, m (0 unless ``reason`` is ``"remaining"``).
    reason : {"remaining", "done", "hole", "off_map", "stale_map"}
        ``"remaining"``: excess left under the pad; ``"done"``: none left; ``"hole"``: a cell
        under the pad is unknown (never sand blind); ``"off_map"``: the pad reaches beyond the
        map; ``"stale_map"``: the map is older than its limit. Every reason but
        ``"remaining"`` asks the controller for its safe state.
    mean_remaining, min_remaining : float
        Mean and minimum of the remaining excess under the pad, m (NaN where not known).
    """

    depth: float
    reason: Reason
    mean_remaining: float = math.nan
    min_remaining: float = math.nan


@dataclass(frozen=True)
class SurfaceTarget:
    """The excess over the nominal surface and the depth still to remove under the pad.

    Parameters
    ----------
    excess : ExcessMap
        The filler above the nominal surface, on the tracker's grid.
    tolerance : float
        How far below the nominal surface the surface may go, m, ``>= 0``; never crossed.
    scanned_at : float, optional
        Time the map was measured, s, on the controller's clock.
    max_age : float, optional
        Oldest map accepted, s; with ``scanned_at``, an older map gives ``"stale_map"``.

    Notes
    -----
    The depth asked is the mean of the remaining excess over the pad's disk, bounded by the
    minimum remaining there plus the tolerance, and clipped to ``[0, trigger_max_depth]``.
    The mean is what a pass of average depth h-bar (eq. 3.5) removes; the bound keeps a
    uniform removal of that depth from taking any covered cell below the tolerance where the
    excess under the pad is uneven. The disk is the pad's own, which holds every contact
    region at any heading and contact case. Across one pass the removal peaks above its
    average (4/pi of it on a flat part, eq. 3.5); a controller that commands this depth
    must leave that margin in ``tolerance`` or scale the depth.

    Examples
    --------
    >>> import numpy as np
    >>> from teleosand.parts import ExcessMap
    >>> g = np.arange(-0.05, 0.0501, 1e-3)
    >>> h = np.full((g.size, g.size), 30e-6)
    >>> h[50, 55] = 5e-6  # one low cell under the pad
    >>> goal = SurfaceTarget(ExcessMap(g, g, h), tolerance=2e-6)
    >>> d = goal.target_depth(np.zeros(h.shape), 0.0, 0.0, 0.02, 50e-6)
    >>> d.reason, round(d.depth * 1e6, 3), round(d.mean_remaining * 1e6, 3)
    ('remaining', 7.0, 29.98)
    """

    excess: ExcessMap
    tolerance: float
    scanned_at: float | None = None
    max_age: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.excess, ExcessMap):
            raise FieldError("excess", repr(self.excess), "a teleosand.parts.ExcessMap")
        dx, dy = self.excess.spacing
        if not math.isclose(dx, dy, rel_tol=1e-9):
            raise FieldError("excess", f"steps {dx!r} x {dy!r} m", "the same step along x, y")
        object.__setattr__(self, "tolerance", float(non_negative("tolerance", self.tolerance, "m")))
        if self.scanned_at is not None:
            object.__setattr__(
                self, "scanned_at", float(finite("scanned_at", self.scanned_at, "s"))
            )
        if self.max_age is not None:
            object.__setattr__(self, "max_age", positive("max_age", self.max_age, "s"))

    def _removed(self, removed: RemovalTracker | ArrayLike) -> Array:
        r = removed.removed if isinstance(removed, RemovalTracker) else np.asarray(removed, float)
        if isinstance(removed, RemovalTracker) and not (
            np.array_equal(removed.x, self.excess.x) and np.array_equal(removed.y, self.excess.y)
        ):
            raise FieldError("tracker", "another grid", "the excess map's grid (x, y)")
        if r.shape != self.excess.shape:
            raise FieldError("removed", f"shape {r.shape}", f"the map's shape {self.excess.shape}")
        return r

    def remaining(self, removed: RemovalTracker | ArrayLike) -> Array:
        """Excess left over the nominal surface, m: the map less ``removed`` (a tracker or
        a removal map, m); NaN where the map is unknown."""
        return np.asarray(self.excess.thickness - self._removed(removed))

    def target_depth(
        self,
        removed: RemovalTracker | ArrayLike,
        x: float,
        y: float,
        radius: float,
        trigger_max_depth: float,
        *,
        now: float | None = None,
        lowest_bound: bool = True,
    ) -> SurfaceDemand:
        """The depth to ask with the pad centred at ``(x, y)``.

        Parameters
        ----------
        removed : RemovalTracker or array_like
            The removal so far since the map was measured (m, on the map's grid).
        x, y : float
            Pad centre in the part frame, m.
        radius : float
            Radius of the disk under the pad, m (the pad radius).
        trigger_max_depth : float
            The operator's ceiling on the depth, m, ``>= 0``.
        now : float, optional
            The controller's time, s, checked against ``scanned_at + max_age``.
        lowest_bound : bool
            Bound the depth by the lowest remaining cell plus the tolerance (the default), so
            that a uniform removal of it keeps every covered cell within the tolerance. False
            asks the mean and leaves the tolerance to a caller that checks each cell's own
            removal before it presses (the controller's look-ahead): where the pad always
            covers a bare rim, the bound would hold the depth to the tolerance however much
            filler the cells that the pass takes most from still hold.

        Returns
        -------
        SurfaceDemand
        """
        px, py = float(finite("x", x, "m")), float(finite("y", y, "m"))
        r = positive("radius", radius, "m")
        cap = float(non_negative("trigger_max_depth", trigger_max_depth, "m"))
        if (
            self.max_age is not None
            and self.scanned_at is not None
            and (now is None or float(finite("now", now, "s")) - self.scanned_at > self.max_age)
        ):
            return SurfaceDemand(0.0, "stale_map")
        m = self.excess
        slack = 1e-9 * max(m.x[-1] - m.x[0], m.y[-1] - m.y[0])
        if (
            px - r < m.x[0] - slack or px + r > m.x[-1] + slack
            or py - r < m.y[0] - slack or py + r > m.y[-1] + slack
        ):  # fmt: skip
            return SurfaceDemand(0.0, "off_map")
        # the window's index ranges on the sorted axes: the pad's cells only, not the map
        j0, j1 = int(np.searchsorted(m.x, px - r)), int(np.searchsorted(m.x, px + r, "right"))
        i0, i1 = int(np.searchsorted(m.y, py - r)), int(np.searchsorted(m.y, py + r, "right"))
        count, hole, total, low = _disk_remaining(
            m.thickness, self._removed(removed), m.x, m.y, i0, i1, j0, j1, px, py, r * r
        )
        if count == 0:
            return SurfaceDemand(0.0, "off_map")
        if hole:
            return SurfaceDemand(0.0, "hole")
        mean = total / count
        depth = min(mean, low + self.tolerance, cap) if lowest_bound else min(mean, cap)
        if depth <= 0.0:
            return SurfaceDemand(0.0, "done", mean, low)
        return SurfaceDemand(depth, "remaining", mean, low)

    def rescanned(
        self, excess: ExcessMap, tracker: RemovalTracker | None = None, *, scanned_at: float | None
    ) -> SurfaceTarget:
        """The target after a re-scan: what remains is ``excess``, the new measurement.

        The tracker's removal, which the new map already holds, is reset (if given), so that
        it counts from the scan on.
        """
        new = replace(self, excess=excess, scanned_at=scanned_at)
        if tracker is not None:
            new._removed(tracker)  # the same grid, checked before anything changes
            tracker.reset()
        return new


@dataclass(frozen=True, slots=True)
class RemovalFit:
    """How much more the part lost than the tracker counted, between two scans.

    Attributes
    ----------
    factor : float
        Measured removal over tracked removal (weighted least squares through the origin):
        the factor the Preston coefficient in use is off by.
    standard_error : float
        Its standard error, from the maps' sigma (or, without sigma, the scatter about the
        fit), taking the cells' errors as independent. A map fitted over a window shares
        points between neighbouring cells and smooths the removal's edges, so its error is
        larger: of the re-scans with 0.5 mm of range noise through a 40 mm window, 0.002
        stated against 0.04 found.
    cells : int
        The cells the fit used: known in both maps, with a tracked removal of at least
        ``min_share`` of the largest.
    """

    factor: float
    standard_error: float
    cells: int


def fit_removal_factor(
    before: ExcessMap, after: ExcessMap, tracked: ArrayLike, *, min_share: float = 0.2
) -> RemovalFit:
    """The factor between the removal two scans measured and the removal tracked between them.

    Preston's removal is linear in its coefficient, so where the tracker counted ``r`` with a
    coefficient off by ``f`` the part lost ``f r``: the measured removal ``m = before -
    after`` on each cell is ``f r`` plus the two maps' errors, and ``f`` is their weighted
    least-squares slope through the origin, ``sum(w m r) / sum(w r^2)``, weights ``1 /
    (sigma_before^2 + sigma_after^2)``.

    Parameters
    ----------
    before, after : ExcessMap
        The excess when the tracked removal started counting, and now; the same grid.
    tracked : array_like
        The removal tracked between them, m, on that grid.
    min_share : float
        Cells whose tracked removal is below this share of the largest are left out (their
        measured removal is mostly the maps' noise).

    Raises
    ------
    FieldError
        Maps on other grids, or a tracked removal of another shape.
    InvalidParameterError
        Nothing tracked, or fewer than ten cells to fit.

    Examples
    --------
    >>> import numpy as np
    >>> g = np.arange(-0.02, 0.0201, 1e-3)
    >>> r = np.full((g.size, g.size), 10e-6)
    >>> fit = fit_removal_factor(ExcessMap(g, g, r * 3), ExcessMap(g, g, r * 3 - 0.7 * r), r)
    >>> round(fit.factor, 6), fit.cells
    (0.7, 1681)
    """
    if not (np.array_equal(before.x, after.x) and np.array_equal(before.y, after.y)):
        raise FieldError("after", "a map on another grid", "the grid of the map before")
    r = np.asarray(tracked, dtype=np.float64)
    if r.shape != before.shape:
        raise FieldError("tracked", f"shape {r.shape}", f"the maps' shape {before.shape}")
    share = float(non_negative("min_share", min_share, ""))
    top = float(np.nanmax(r)) if r.size else 0.0
    if not top > 0.0:
        raise InvalidParameterError("tracked", "no removal", "a removal tracked since the scan")
    m = before.thickness - after.thickness
    var = np.zeros(r.shape)
    for sigma in (before.sigma, after.sigma):
        if sigma is not None:
            var = var + np.asarray(sigma, dtype=np.float64) ** 2
    use = np.isfinite(m) & np.isfinite(var) & (r >= share * top)
    with_sigma = before.sigma is not None or after.sigma is not None
    if with_sigma:
        use &= var > 0.0
    n = int(use.sum())
    if n < 10:
        raise InvalidParameterError("tracked", f"{n} cells to fit", "at least 10 cells")
    w = 1.0 / var[use] if with_sigma else np.ones(n)
    ru, mu = r[use], m[use]
    srr = float(np.sum(w * ru * ru))
    factor = float(np.sum(w * mu * ru) / srr)
    if with_sigma:
        se = math.sqrt(1.0 / srr)
    else:
        scatter = float(np.sum((mu - factor * ru) ** 2)) / max(n - 1, 1)
        se = math.sqrt(scatter / srr)
    return RemovalFit(factor, se, n)
