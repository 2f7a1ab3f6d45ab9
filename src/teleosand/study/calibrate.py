"""Preston calibration: the coefficient k_p (and the pad modulus) fitted to measured coupons.

The thesis's Preston coefficient "must be found experimentally" (sec. 3.1, footnote; its
k_p = 1.362e-9 m s^2/kg came from an earlier project). A process engineer sands coupons with
known force, speed and path, measures the removal along each centreline with a drop indicator
(App. A.4: positions off a ruler, readings of 0.002 mm resolution) and fits the simulator to
the readings. A :class:`Coupon` is one such run: its :class:`~teleosand.files.scenario.Scenario`
and its :class:`~teleosand.sim.measured.MeasuredProfile`.

**The model.** Reading ``j`` of coupon ``i`` is ``d_ij = k_p g_ij(E) + e_ij``, with ``g_ij``
the simulated centreline depth for ``k_p = 1`` at the reading's position (linear
interpolation of the simulator's grid row ``y = 0``) and ``E`` the pad modulus. Preston's law
(eq. 3.1) is linear in ``k_p`` once the force history is fixed, so each coupon is simulated
once per modulus with ``k_p = 1`` and scaled: for a given ``E`` the least-squares ``k_p`` is
exact, ``sum(d g) / sum(g^2)``. The errors ``e_ij`` take in the indicator's noise, its
quantisation to the resolution and the ruler's position error; they are taken as independent,
with one variance for all readings, estimated from the residuals.

**Forces.** A coupon's force history is that of its scenario as written: its strategy is
evaluated once with the scenario's own preset (the Preston coefficient and pad the controller
was configured with when the coupon was sanded), and those commands are replayed, unchanged,
for every ``k_p`` and ``E`` tried. A constant force is its own replay; a depth controller's
(or a removal-rate controller's) forces depended on the coefficient *it was given*, not on
the true one, so the replay is exact for them too, and such coupons are accepted.

**The modulus** (``fit_modulus=True``) sets the contact width on curved parts and is
nonlinear: the residual sum of squares is profiled over ``E`` (``k_p`` solved exactly at each
``E``): a log-spaced grid over ``modulus_bounds`` and a bounded Brent search around its best
point. A flat part's removal does not depend on the modulus; coupons that are all flat cannot
fit it and are refused.

**Intervals** are profile-likelihood intervals: the set of values whose profiled residual sum
of squares exceeds the minimum by at most ``s^2 F(level; 1, n - p)``, with ``s^2`` the
residual variance (``n`` readings, ``p`` = 1 or 2 parameters), never below the quantisation's
own ``resolution^2 / 12``. For ``k_p`` alone this is the exact t interval of linear least
squares, ``k +- t(n - 1) s / sqrt(sum g^2)``; with the modulus it is the F-calibrated profile
interval, whose coverage the acceptance study checks (``scripts/calibration_coverage.py``).
They are the default, and the only method, because they are exact for the linear coefficient
with a few readings per coupon, where a bootstrap's percentile interval runs narrow, and they
follow the curved, correlated (k_p, E) region that a symmetric standard error would not.

Examples
--------
>>> from teleosand.files.scenario import load_builtin
>>> coupons = synthetic_coupons([load_builtin("table41-flat-force")], preston=1.5e-9,
...                             position_error=0.5e-3, rng=np.random.default_rng(1))
>>> cal = calibrate(coupons, position_error=0.5e-3)
>>> lo, hi = cal.preston_interval
>>> bool(lo < 1.5e-9 < hi), round(cal.preston / 1e-9, 1), round(100 * (hi - lo) / cal.preston, 1)
(True, 1.5, 2.4)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import optimize, stats

from ..errors import InvalidParameterError
from ..extras import optional_imports
from ..files.measurement import read_profile, write_profile
from ..files.presets import Preset, write_preset
from ..files.reader import Fields, read_toml
from ..files.scenario import Scenario, builtin_names, load_builtin, load_scenario
from ..removal import Preston, Tool
from ..sim import GivenForces
from ..sim.engine import tool_label
from ..sim.measured import MeasuredProfile

__all__ = [
    "Calibration",
    "Coupon",
    "CouponFile",
    "calibrate",
    "load_coupons",
    "plot_modulus_profile",
    "plot_residuals",
    "synthetic_coupons",
    "write_demo",
]

Array = NDArray[np.float64]

_GRID_POINTS = 17  # log-spaced moduli over the bounds before the Brent refinement
_LOG_TOL = 1e-5  # tolerance of the searches in log(E): a relative 1e-5 on the modulus
_HERMITE_NODES = 40  # for the mean over the ruler's position error


@dataclass(frozen=True)
class Coupon:
    """One sanded coupon: the run, as a scenario, and the removal measured on it.

    Parameters
    ----------
    scenario : Scenario
        The part, path, force strategy and tool of the run. Its preset's Preston coefficient
        and pad are what the controller was given when the coupon was sanded (they matter
        only to a strategy that uses them, such as depth control; see the module's notes).
    profile : MeasuredProfile
        The removal measured along the centreline, positions in the part frame, m.
    name : str
        A label for tables and figures; the scenario's name if empty.

    Examples
    --------
    >>> from teleosand.files.scenario import load_builtin
    >>> c = Coupon(load_builtin("table41-flat-force"), MeasuredProfile([-0.1, 0.0], [9e-6, 8e-6]))
    >>> c.name
    'table41-flat-force'
    """

    scenario: Scenario
    profile: MeasuredProfile
    name: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, Scenario):
            raise InvalidParameterError(
                "coupon.scenario", repr(self.scenario), "a teleosand.files.scenario.Scenario"
            )
        if not isinstance(self.profile, MeasuredProfile):
            raise InvalidParameterError(
                "coupon.profile", repr(self.profile), "a teleosand.sim.MeasuredProfile"
            )
        half = 0.5 * self.scenario.part.length
        outside = np.abs(self.profile.x) > half * (1.0 + 1e-12)
        if outside.any():
            x = float(self.profile.x[np.argmax(outside)])
            raise InvalidParameterError(
                "coupon.profile.x",
                f"{x * 1e3:.6g} mm",
                f"positions on the {self.scenario.part.length * 1e3:g} mm part "
                f"(|x| <= {half * 1e3:g} mm), in the part frame (0 at its centre)",
            )
        object.__setattr__(self, "name", str(self.name) or self.scenario.name)


@dataclass(frozen=True, eq=False)
class Calibration:
    """The coefficient (and modulus) fitted to coupons, with their intervals and residuals.

    Attributes
    ----------
    preston : float
        Fitted Preston coefficient k_p, m s^2/kg.
    preston_interval : tuple of float
        Its profile-likelihood interval at ``level``, m s^2/kg.
    modulus : float
        The pad modulus, Pa: fitted if ``fit_modulus``, else the coupons' tool's.
    modulus_interval : tuple of float or None
        The modulus's interval at ``level``, Pa (0 or inf on a side where the profile stays
        under the threshold up to ``modulus_bounds``); None unless fitted.
    fit_modulus : bool
    level : float
        Confidence level of the intervals (0.95).
    sigma : float
        Residual standard deviation of one reading, m (never below ``resolution/sqrt(12)``).
    dof : int
        Residual degrees of freedom: readings less fitted parameters.
    coupons : tuple of str
        The coupons' names.
    positions, measured, fitted, residuals : tuple of ndarray
        Per coupon: the reading positions (m), the readings (m), the fitted depths there
        (m) and ``measured - fitted`` (m).
    curves : tuple of (ndarray, ndarray)
        Per coupon, the fitted centreline on the simulator's grid: x (m), depth (m).
    tool : Tool
        The coupons' tool, its modulus replaced by the fitted one if ``fit_modulus``.
    sse : float
        The minimum residual sum of squares, m^2.
    threshold : float
        The profiled sum of squares at the intervals' ends, m^2.
    modulus_profile : tuple of (ndarray, ndarray) or None
        Every modulus tried (Pa, sorted) and its profiled sum of squares (m^2); None unless
        fitted.
    modulus_bounds : tuple of float or None
        The search's bounds, Pa; None unless fitted.
    """

    preston: float
    preston_interval: tuple[float, float]
    modulus: float
    modulus_interval: tuple[float, float] | None
    fit_modulus: bool
    level: float
    sigma: float
    dof: int
    coupons: tuple[str, ...]
    positions: tuple[Array, ...]
    measured: tuple[Array, ...]
    fitted: tuple[Array, ...]
    residuals: tuple[Array, ...]
    curves: tuple[tuple[Array, Array], ...]
    tool: Tool
    sse: float
    threshold: float
    modulus_profile: tuple[Array, Array] | None = None
    modulus_bounds: tuple[float, float] | None = None

    @property
    def readings(self) -> int:
        """The number of readings over all coupons."""
        return int(sum(r.size for r in self.residuals))

    @property
    def preston_width(self) -> float:
        """Width of the coefficient's interval, m s^2/kg."""
        return self.preston_interval[1] - self.preston_interval[0]

    def describe(self) -> str:
        """One line: the estimates and their intervals, for a preset's description.

        Examples
        --------
        >>> from teleosand.files.scenario import load_builtin
        >>> cal = calibrate(synthetic_coupons([load_builtin("table41-flat-force")],
        ...                                   preston=1.5e-9, rng=np.random.default_rng(1)))
        >>> cal.describe().split(":")[0]
        'k_p = 1.485e-09 m s^2/kg fitted to 1 coupon (59 readings)'
        """
        lo, hi = self.preston_interval
        n = len(self.coupons)
        text = (
            f"k_p = {self.preston:.4g} m s^2/kg fitted to {n} coupon{'s' if n != 1 else ''}"
            f" ({self.readings} readings): {self.level:.0%} interval [{lo:.4g}, {hi:.4g}]"
        )
        if self.modulus_interval is not None:
            elo, ehi = self.modulus_interval
            text += (
                f"; pad modulus {self.modulus / 1e3:.4g} kPa, interval "
                f"[{elo / 1e3:.4g}, {ehi / 1e3:.4g}] kPa"
            )
        return text + f"; reading sigma {self.sigma * 1e6:.3g} um"

    def summary(self) -> str:
        """A table of the fit, per coupon, for people (the CLI prints it)."""
        lo, hi = self.preston_interval
        pct = f"{self.level:.0%}"
        lines = [
            f"{'k_p':<16}{self.preston:.5g} m s^2/kg, {pct} interval [{lo:.5g}, {hi:.5g}] "
            f"({100 * (hi - lo) / (2 * self.preston):.3g} % half-width)",
        ]
        if self.modulus_interval is not None:
            elo, ehi = self.modulus_interval
            lines.append(
                f"{'pad modulus':<16}{self.modulus / 1e3:.5g} kPa, {pct} interval "
                f"[{elo / 1e3:.5g}, {ehi / 1e3:.5g}] kPa"
            )
        else:
            lines.append(
                f"{'pad modulus':<16}{self.modulus / 1e3:.5g} kPa (the tool's, not fitted)"
            )
        lines.append(
            f"{'reading sigma':<16}{self.sigma * 1e6:.4g} um over {self.readings} readings, "
            f"{self.dof} degrees of freedom"
        )
        lines.append(f"{'tool':<16}{tool_label(self.tool)}")
        lines.append("")
        lines.append(
            f"{'coupon':<32}{'readings':>9}{'rms resid. (um)':>17}{'max |resid.| (um)':>19}"
        )
        for name, r in zip(self.coupons, self.residuals, strict=True):
            rms = float(np.sqrt(np.mean(r * r))) * 1e6
            worst = float(np.max(np.abs(r))) * 1e6
            lines.append(f"{name:<32}{r.size:>9}{rms:>17.3f}{worst:>19.3f}")
        return "\n".join(lines)

    def record(self) -> dict[str, Any]:
        """The fit as plain JSON-ready values, SI units in the keys' names."""
        rec: dict[str, Any] = {
            "preston_m_s2_per_kg": self.preston,
            "preston_interval": list(self.preston_interval),
            "level": self.level,
            "modulus_Pa": self.modulus,
            "fit_modulus": self.fit_modulus,
            "modulus_interval_Pa": (
                None if self.modulus_interval is None else list(self.modulus_interval)
            ),
            "sigma_m": self.sigma,
            "dof": self.dof,
            "readings": self.readings,
            "tool": tool_label(self.tool),
            "coupons": [
                {
                    "name": name,
                    "x_m": x.tolist(),
                    "measured_m": m.tolist(),
                    "fitted_m": f.tolist(),
                    "residual_m": r.tolist(),
                }
                for name, x, m, f, r in zip(
                    self.coupons, self.positions, self.measured, self.fitted, self.residuals,
                    strict=True,
                )
            ],
        }  # fmt: skip
        return rec

    def to_preset(self, name: str = "calibrated") -> Preset:
        """The coupons' tool (modulus replaced if fitted) with the fitted coefficient, the
        intervals in its description."""
        return Preset(name, self.describe(), self.tool, Preston(self.preston))

    def write_preset(self, path: str | Path) -> Path:
        """Write :meth:`to_preset` as a preset file that every ``preset`` option and field
        accepts (:func:`teleosand.files.presets.load_preset`); its name is the file's stem."""
        p = Path(path)
        lo, hi = self.preston_interval
        comment = (
            "Preston coefficient fitted by teleosand calibrate to "
            f"{', '.join(self.coupons)}.\n"
            f"k_p {self.level:.0%} interval: [{lo!r}, {hi!r}] m s^2/kg"
        )
        if self.modulus_interval is not None:
            comment += f"\npad modulus fitted: {self.modulus_interval[0]!r} to "
            comment += f"{self.modulus_interval[1]!r} Pa ({self.level:.0%} interval)"
        write_preset(p, self.to_preset(p.stem), comment)
        return p


# --- the model --------------------------------------------------------------------------


class _Replay:
    """Each coupon's force commands, replayed with ``k_p = 1`` for any pad modulus; the
    simulations cached by modulus."""

    def __init__(
        self, scenarios: Sequence[Scenario], positions: Sequence[Array], position_error: float
    ) -> None:
        self.positions = list(positions)
        if position_error > 0.0:  # E[g(x + e)] over a normal e: Gauss-Hermite nodes
            nodes, weights = np.polynomial.hermite.hermgauss(_HERMITE_NODES)
            self.offsets = math.sqrt(2.0) * position_error * nodes
            self.weights = weights / math.sqrt(math.pi)
        else:
            self.offsets, self.weights = np.zeros(1), np.ones(1)
        self.tool = scenarios[0].preset.tool
        self.replays: list[Scenario] = []
        for s in scenarios:
            commands = s.run(centreline_only=True).force_command
            strategy = GivenForces(np.array(commands), name=f"replay of {s.strategy.label}")
            self.replays.append(dataclasses.replace(s, strategy=strategy))
        self._cache: dict[float, list[tuple[Array, Array]]] = {}

    def curves(self, modulus: float) -> list[tuple[Array, Array]]:
        """Per coupon, the simulator's centreline (x, depth) for ``k_p = 1``, m, m s^2/kg."""
        key = float(modulus)
        if key not in self._cache:
            out = []
            for s in self.replays:
                tool = dataclasses.replace(s.preset.tool, pad_modulus=key)
                preset = Preset(s.preset.name, s.preset.description, tool, Preston(1.0))
                r = dataclasses.replace(s, preset=preset).run(centreline_only=True)
                out.append((np.asarray(r.x), np.asarray(r.centreline)))
            self._cache[key] = out
        return self._cache[key]

    def spread(self, modulus: float) -> list[Array]:
        """Per coupon, the variance of the ``k_p = 1`` depth over the position error at
        each reading (0 without one)."""
        out = []
        for xs, (x, d), mean in zip(
            self.positions, self.curves(modulus), self.unit(modulus), strict=True
        ):
            at = xs[:, None] + self.offsets[None, :]
            out.append(np.maximum((np.interp(at, x, d) ** 2) @ self.weights - mean * mean, 0.0))
        return out

    def unit(self, modulus: float) -> list[Array]:
        """Per coupon, the expected ``k_p = 1`` depth at each reading's recorded position
        (over the position error), m / (m s^2/kg)."""
        out = []
        for xs, (x, d) in zip(self.positions, self.curves(modulus), strict=True):
            at = xs[:, None] + self.offsets[None, :]
            out.append(np.interp(at, x, d) @ self.weights)
        return out

    @property
    def evaluated(self) -> list[float]:
        return sorted(self._cache)


@dataclass(frozen=True, slots=True)
class _Sums:
    """The weighted sums the least squares needs at one modulus: ``sum w d^2``,
    ``sum w d g`` and ``sum w g^2``."""

    dd: float
    dg: float
    gg: float

    @property
    def sse(self) -> float:
        """The least weighted sum of squares over k_p at this modulus, m^2."""
        return max(self.dd - self.dg * self.dg / self.gg, 0.0) if self.gg > 0.0 else self.dd


def _sums(units: Sequence[Array], depths: Sequence[Array], weights: Sequence[Array]) -> _Sums:
    trio = zip(units, depths, weights, strict=True)
    dd, dg, gg = (float(v) for v in np.sum([[w @ (d * d), w @ (d * g), w @ (g * g)]
                                            for g, d, w in trio], axis=0))  # fmt: skip
    return _Sums(dd, dg, gg)


def _noise_variance(
    residuals: Sequence[Array], spread: Sequence[Array], dof: int, floor: float
) -> float:
    """The variance ``s0^2`` (m^2) of a reading's noise apart from its position error:
    ``sum r^2 / (s0^2 + V) = dof``, ``V`` each reading's variance from its position error;
    never below ``floor``."""
    r2 = np.concatenate([r * r for r in residuals])
    v = np.concatenate(list(spread))

    def excess(s0: float) -> float:
        return float(np.sum(r2 / (s0 + v))) - dof

    lo = max(floor, 1e-300)
    if excess(lo) <= 0.0:
        return lo
    hi = max(float(r2.mean()), lo) * 2.0
    while excess(hi) > 0.0:
        hi *= 2.0
    return float(optimize.brentq(excess, lo, hi, rtol=1e-10))


def _check_coupons(coupons: Sequence[Coupon]) -> list[Coupon]:
    items = list(coupons)
    if not items:
        raise InvalidParameterError("coupons", "none", "at least one Coupon")
    for i, c in enumerate(items):
        if not isinstance(c, Coupon):
            raise InvalidParameterError(f"coupons[{i}]", repr(c), "a Coupon")
    for i, c in enumerate(items):
        for earlier in items[:i]:
            if np.array_equal(c.profile.x, earlier.profile.x) and np.array_equal(
                c.profile.depth, earlier.profile.depth
            ):
                raise InvalidParameterError(
                    f"the readings of coupon {c.name}",
                    f"those of coupon {earlier.name}",
                    "one coupon's readings given once: counted twice, they would narrow the "
                    "interval by sqrt(2) without a new measurement",
                )
    tool = items[0].scenario.preset.tool
    for c in items[1:]:
        if c.scenario.preset.tool != tool:
            raise InvalidParameterError(
                f"the tool of coupon {c.name}",
                tool_label(c.scenario.preset.tool),
                f"the tool of the other coupons ({tool_label(tool)}): a Preston coefficient "
                "belongs to one tool and abrasive; calibrate each tool on its own coupons",
            )
    return items


def calibrate(
    coupons: Sequence[Coupon],
    *,
    fit_modulus: bool = False,
    level: float = 0.95,
    modulus_bounds: tuple[float, float] | None = None,
    position_error: float = 0.0,
) -> Calibration:
    """Fit the Preston coefficient (and the pad modulus) to the coupons' measured centrelines.

    Parameters
    ----------
    coupons : sequence of Coupon
        Coupons sanded with one tool (the pad's modulus aside).
    fit_modulus : bool
        Fit the pad modulus too (it sets the contact width on curved parts); otherwise the
        coupons' tool's modulus is used.
    level : float
        Confidence level of the intervals, between 0 and 1 (0.95 by default).
    modulus_bounds : tuple of float, optional
        Where the modulus is searched, Pa; a fifth to five times the tool's by default.
    position_error : float
        Standard deviation of where each reading was taken about its recorded position, m
        (a ruler read to the millimetre: about 0.5e-3); 0 by default. The model is then the
        mean of the simulated depth over a normal error of that deviation: without it, a
        profile's peaks and edges, smoothed by the error in the readings, pull k_p low
        (0.2 % with 0.5 mm on the thesis's flat coupon, enough to lose coverage).

    Returns
    -------
    Calibration

    Raises
    ------
    InvalidParameterError
        For no coupons, coupons of different tools, fewer readings than parameters plus one,
        a level outside (0, 1), bad bounds; with ``fit_modulus``, for coupons whose removal
        does not depend on the modulus (flat parts) or a best modulus at a bound of the
        search (widen ``modulus_bounds``).

    Notes
    -----
    Least squares of the readings against the simulated centreline at their positions, the
    coefficient solved exactly for each modulus, the modulus by profiling (see the module's
    notes); intervals by profile likelihood with the F quantile (the t quantile for ``k_p``
    alone).

    Examples
    --------
    >>> from teleosand.files.scenario import load_builtin
    >>> curved = [load_builtin("table41-unconstrained-force"), load_builtin("table41-full-force")]
    >>> coupons = synthetic_coupons(curved, preston=1.2e-9, modulus=500e3,
    ...                             rng=np.random.default_rng(3))
    >>> cal = calibrate(coupons, fit_modulus=True)
    >>> lo, hi = cal.modulus_interval
    >>> bool(lo < 500e3 < hi), bool(cal.preston_interval[0] < 1.2e-9 < cal.preston_interval[1])
    (True, True)
    """
    items = _check_coupons(coupons)
    if not (isinstance(level, int | float) and 0.0 < level < 1.0):
        raise InvalidParameterError("level", level, "a confidence level > 0 and < 1 (e.g. 0.95)")
    if not (isinstance(position_error, int | float) and 0.0 <= position_error < math.inf):
        raise InvalidParameterError("position_error", position_error, "finite and >= 0 m")
    replay = _Replay(
        [c.scenario for c in items], [c.profile.x for c in items], float(position_error)
    )
    depths = [c.profile.depth for c in items]
    n = sum(d.size for d in depths)
    p = 2 if fit_modulus else 1
    if n <= p:
        raise InvalidParameterError(
            "coupons", f"{n} readings", f"more than {p} readings (one per parameter, and more)"
        )
    quant = [(c.profile.resolution or 0.0) ** 2 / 12.0 for c in items for _ in c.profile.x]
    floor = float(np.mean(quant))  # the indicator's quantisation alone, m^2 per reading
    nominal = replay.tool.pad_modulus

    weights = [np.ones(d.size) for d in depths]  # relative: 1 where the profile is level

    def sums(modulus: float) -> _Sums:
        return _sums(replay.unit(modulus), depths, weights)

    def sse(modulus: float) -> float:
        return sums(modulus).sse

    bounds: tuple[float, float] | None = None
    if fit_modulus:
        bounds = _bounds(modulus_bounds, nominal)
    elif modulus_bounds is not None:
        raise InvalidParameterError(
            "modulus_bounds", modulus_bounds, "None unless fit_modulus is True"
        )

    def best_modulus() -> float:
        return _best_modulus(sse, bounds) if bounds is not None else nominal

    modulus = best_modulus()
    if position_error > 0.0:
        # A reading on a slope varies with where the indicator stood: weigh the readings by
        # their variance, s0^2 + k_p^2 var(g), from a first, unweighted fit.
        first = sums(modulus)
        kp0 = first.dg / first.gg if first.gg > 0.0 else 0.0
        rs = [d - kp0 * g for d, g in zip(depths, replay.unit(modulus), strict=True)]
        spread = [kp0 * kp0 * v for v in replay.spread(modulus)]
        s0 = _noise_variance(rs, spread, n - p, floor)
        weights = [s0 / (s0 + v) for v in spread]
        modulus = best_modulus()
    best = sums(modulus)
    if best.gg <= 0.0:
        raise InvalidParameterError(
            "coupons", "no simulated removal at any reading",
            "readings where the path sands: the simulated centreline is 0 at every position",
        )  # fmt: skip
    kp = best.dg / best.gg
    if kp <= 0.0:
        raise InvalidParameterError(
            "coupons", f"a fitted k_p of {kp:.4g} m s^2/kg",
            "readings of removal (positive depths) where the simulation removes material",
        )  # fmt: skip
    sse_min = best.sse
    s2 = max(sse_min / (n - p), floor)
    threshold = sse_min + s2 * float(stats.f.ppf(level, 1, n - p))

    def k_range(s: _Sums) -> tuple[float, float]:
        """The k_p whose sum of squares at this modulus is under the threshold."""
        disc = max(s.dg * s.dg - s.gg * (s.dd - threshold), 0.0)
        root = math.sqrt(disc)
        return (s.dg - root) / s.gg, (s.dg + root) / s.gg

    modulus_interval: tuple[float, float] | None = None
    profile: tuple[Array, Array] | None = None
    if fit_modulus:
        assert bounds is not None
        modulus_interval = _modulus_interval(sse, modulus, threshold, bounds)
        lo_e = max(modulus_interval[0], bounds[0])
        hi_e = min(modulus_interval[1], bounds[1])
        kp_lo = _extreme(lambda e: k_range(sums(e))[0], lo_e, hi_e, modulus, minimum=True)
        kp_hi = _extreme(lambda e: k_range(sums(e))[1], lo_e, hi_e, modulus, minimum=False)
        tried = np.array(replay.evaluated)
        profile = (tried, np.array([sse(e) for e in tried]))
    else:
        kp_lo, kp_hi = k_range(best)

    units = replay.unit(modulus)
    fitted = tuple(kp * g for g in units)
    residuals = tuple(d - f for d, f in zip(depths, fitted, strict=True))
    curves = tuple((x, kp * d) for x, d in replay.curves(modulus))
    tool = dataclasses.replace(replay.tool, pad_modulus=modulus) if fit_modulus else replay.tool
    return Calibration(
        preston=kp,
        preston_interval=(kp_lo, kp_hi),
        modulus=modulus,
        modulus_interval=modulus_interval,
        fit_modulus=fit_modulus,
        level=float(level),
        sigma=math.sqrt(s2),
        dof=n - p,
        coupons=tuple(c.name for c in items),
        positions=tuple(c.profile.x for c in items),
        measured=tuple(depths),
        fitted=fitted,
        residuals=residuals,
        curves=curves,
        tool=tool,
        sse=sse_min,
        threshold=threshold,
        modulus_profile=profile,
        modulus_bounds=bounds,
    )


def _bounds(given: tuple[float, float] | None, nominal: float) -> tuple[float, float]:
    if given is None:
        return nominal / 5.0, nominal * 5.0
    try:
        lo, hi = (float(v) for v in given)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            "modulus_bounds", given, "a pair (low, high) of moduli, Pa"
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise InvalidParameterError("modulus_bounds", given, "0 < low < high, finite, Pa")
    return lo, hi


def _best_modulus(sse: Callable[[float], float], bounds: tuple[float, float]) -> float:
    """The modulus of least profiled sum of squares: the best of a log grid, then Brent."""
    lo, hi = math.log(bounds[0]), math.log(bounds[1])
    grid = np.linspace(lo, hi, _GRID_POINTS)
    values = np.array([sse(math.exp(u)) for u in grid])
    spread = float(values.max() - values.min())
    if spread <= 1e-9 * max(float(values.max()), 1e-300):
        raise InvalidParameterError(
            "fit_modulus", True,
            "False for these coupons: their simulated removal does not depend on the pad "
            "modulus (on a flat part the pressure is the force over the pad, whatever its "
            "stiffness); sand curved coupons to fit the modulus",
        )  # fmt: skip
    j = int(np.argmin(values))
    a, b = grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)]
    res = optimize.minimize_scalar(
        lambda u: sse(math.exp(u)), bounds=(a, b), method="bounded",
        options={"xatol": _LOG_TOL},
    )  # fmt: skip
    u = float(res.x) if float(res.fun) <= values[j] else float(grid[j])
    if u - lo < 10.0 * _LOG_TOL or hi - u < 10.0 * _LOG_TOL:
        raise InvalidParameterError(
            "modulus_bounds", (bounds[0], bounds[1]),
            f"bounds that hold the best modulus: it lies at {math.exp(u) / 1e3:.4g} kPa, "
            "a bound of the search; widen modulus_bounds (--modulus-min, --modulus-max on the "
            "command line), or check that the coupons are "
            "curved and their readings cover the sanded region",
        )  # fmt: skip
    return math.exp(u)


def _modulus_interval(
    sse: Callable[[float], float], best: float, threshold: float, bounds: tuple[float, float]
) -> tuple[float, float]:
    """Where the profiled sum of squares crosses ``threshold`` either side of ``best``;
    0 or inf on a side where it stays under up to the bound."""

    def excess(u: float) -> float:
        return sse(math.exp(u)) - threshold

    u0 = math.log(best)
    ends = []
    for edge, open_value in ((math.log(bounds[0]), 0.0), (math.log(bounds[1]), math.inf)):
        steps = np.linspace(u0, edge, 9)[1:]
        found = None
        prev = u0
        for u in steps:
            if excess(float(u)) > 0.0:
                found = float(u)
                break
            prev = float(u)
        if found is None:
            ends.append(open_value)
            continue
        a, b = sorted((prev, found))
        ends.append(math.exp(optimize.brentq(excess, a, b, xtol=_LOG_TOL)))
    return ends[0], ends[1]


def _extreme(
    f: Callable[[float], float], lo: float, hi: float, best: float, *, minimum: bool
) -> float:
    """The least (or greatest) of ``f`` over moduli ``[lo, hi]``: its ends, its value at
    ``best`` and a bounded Brent search over log E."""
    sign = 1.0 if minimum else -1.0
    ul, uh = math.log(lo), math.log(hi)
    candidates = [f(lo), f(hi), f(best)]
    res = optimize.minimize_scalar(
        lambda u: sign * f(math.exp(u)), bounds=(ul, uh), method="bounded",
        options={"xatol": _LOG_TOL},
    )  # fmt: skip
    candidates.append(sign * float(res.fun))
    return min(candidates) if minimum else max(candidates)


# --- synthetic coupons ------------------------------------------------------------------


def synthetic_coupons(
    scenarios: Sequence[Scenario],
    *,
    preston: float,
    modulus: float | None = None,
    spacing: float = 5e-3,
    position_error: float = 0.5e-3,
    noise: float = 1e-6,
    resolution: float = 2e-6,
    rng: np.random.Generator,
) -> list[Coupon]:
    """Coupons made by the simulator with a known coefficient, measured like a drop indicator.

    Each scenario is sanded with its force history (its strategy evaluated with its own
    preset, as on the robot) by a pad of the true ``preston`` (and ``modulus``); the depth is
    read at ruler marks every ``spacing`` along the centreline, the indicator standing at the
    mark plus a normal position error, with additive normal noise, the reading rounded to
    ``resolution``. The profile records the marks, as an engineer writes them down.

    Parameters
    ----------
    scenarios : sequence of Scenario
        One coupon each.
    preston : float
        The true Preston coefficient, m s^2/kg.
    modulus : float, optional
        The true pad modulus, Pa; the scenario's tool's if None.
    spacing : float
        Distance between ruler marks, m (5 mm); marks at multiples of it, 0 included, as far
        as the part allows.
    position_error : float
        Standard deviation of where the indicator stands about its mark, m (0.5 mm).
    noise : float
        Standard deviation of the indicator's noise, m (1 um).
    resolution : float
        The indicator's resolution, m: 0.002 mm (thesis App. A.4); 0.0001 in is 2.54e-6.
    rng : numpy.random.Generator
        The source of the errors (seed it for a reproducible set).

    Returns
    -------
    list of Coupon
        Their profiles' source is ``"synthetic"``.

    Examples
    --------
    >>> from teleosand.files.scenario import load_builtin
    >>> [c] = synthetic_coupons([load_builtin("table41-flat-force")], preston=1.362e-9,
    ...                         rng=np.random.default_rng(0))
    >>> c.profile.size, c.profile.resolution
    (59, 2e-06)
    """
    kp = Preston(preston).coefficient
    for name, value in (("spacing", spacing), ("resolution", resolution)):
        if not (math.isfinite(value) and value > 0.0):
            raise InvalidParameterError(name, value, "> 0 m")
    for name, value in (("position_error", position_error), ("noise", noise)):
        if not (math.isfinite(value) and value >= 0.0):
            raise InvalidParameterError(name, value, ">= 0 m")
    if not isinstance(rng, np.random.Generator):
        raise InvalidParameterError("rng", repr(rng), "a numpy.random.Generator")
    coupons = []
    for s in scenarios:
        truth = _Replay([s], [np.zeros(1)], 0.0)
        true_modulus = s.preset.tool.pad_modulus if modulus is None else modulus
        [(x_grid, unit)] = truth.curves(true_modulus)
        half = 0.5 * s.part.length
        last = math.floor((half - 3.0 * position_error) / spacing + 1e-9)
        marks = np.arange(-last, last + 1) * spacing
        stand = np.clip(marks + rng.normal(0.0, position_error, marks.size), -half, half)
        depth = kp * np.interp(stand, x_grid, unit) + rng.normal(0.0, noise, marks.size)
        reading = np.round(depth / resolution) * resolution
        coupons.append(
            Coupon(s, MeasuredProfile(marks, reading, resolution=resolution, source="synthetic"))
        )
    return coupons


# --- coupon files -----------------------------------------------------------------------


@dataclass(frozen=True)
class CouponFile:
    """The coupons of a coupon file and how their readings were taken.

    Attributes
    ----------
    coupons : tuple of Coupon
    position_error : float
        The file's ``position_error``, m (0 if absent).
    source : str
        The file's path.
    """

    coupons: tuple[Coupon, ...]
    position_error: float
    source: str


def load_coupons(path: str | Path) -> CouponFile:
    """Read a coupon file: the coupons to calibrate on, each a scenario and a measurement.

    The file is TOML; paths in it are relative to its folder::

        position_error = "0.5mm"            # the ruler's, optional (0 by default)

        [[coupon]]
        name = "flat, 40 N"                 # optional: the scenario's name by default
        scenario = "table41-flat-force"     # a scenario file, or a built-in scenario's name
        set = ["strategy.force=40N"]        # overrides of the scenario's fields, optional
        measurement = "flat-40N.csv"        # a centreline file (teleosand.files.measurement)

    Raises
    ------
    FieldError
        Naming the field (``coupon[1].measurement``) and the file: a missing, unknown or
        ill-formed key, a scenario that is neither a file nor a built-in name, a bad
        measurement or scenario file (whose own error is kept), no coupons.
    """
    p = Path(path)
    top = Fields(read_toml(p, "coupon file"), source=str(p))
    position_error = top.quantity("position_error", "m", 0.0, low=0.0)
    tables = top.tables("coupon")
    top.finish()
    if not tables:
        raise top.error("coupon", None, "at least one [[coupon]] table (a scenario and a "
                        "measurement)")  # fmt: skip
    coupons = []
    for t in tables:
        name = t.text("name", "")
        scenario_name = t.text("scenario")
        overrides = t.raw("set", [])
        if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
            raise t.error("set", overrides, 'a list of "KEY=VALUE" strings, e.g. '
                          '["strategy.force=40N"]')  # fmt: skip
        measurement = p.parent / t.text("measurement")
        t.finish()
        file = p.parent / scenario_name
        if file.is_file():
            scenario = load_scenario(file, overrides)
        elif scenario_name in builtin_names():
            scenario = load_builtin(scenario_name, overrides)
        else:
            raise t.error(
                "scenario", scenario_name,
                f"a scenario file (relative to {p.name}'s folder) or a built-in scenario: "
                f"{', '.join(builtin_names())}",
            )  # fmt: skip
        if not measurement.is_file():
            raise t.error("measurement", str(measurement), "a readable centreline file")
        profile = read_profile(measurement)
        try:
            coupons.append(Coupon(scenario, profile, name))
        except InvalidParameterError as err:
            raise t.error("measurement", str(measurement), err.allowed) from None
    return CouponFile(tuple(coupons), position_error, str(p))


def write_demo(folder: str | Path, *, seed: int = 0) -> Path:
    """Write a coupon file and its measurements for trying ``teleosand calibrate``: four
    synthetic coupons on the curved parts of thesis Table 4.1 (57 mm pad, constant force,
    one at a force of its own), sanded with k_p = 1.5e-9 m s^2/kg and a pad of 500 kPa and
    read like a drop indicator (:func:`synthetic_coupons`: 5 mm ruler marks with a 0.5 mm
    position error, 1 um noise, 0.002 mm steps; ``seed`` seeds the errors).

    Returns
    -------
    Path
        The coupon file, ``coupons.toml`` in ``folder``.

    Examples
    --------
    >>> import tempfile
    >>> path = write_demo(tempfile.mkdtemp())
    >>> file = load_coupons(path)
    >>> len(file.coupons), file.position_error, file.coupons[3].scenario.strategy.label
    (4, 0.0005, 'constant force 25 N')
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    plan = [
        ("table41-unconstrained-force", []),
        ("table41-partial-force", []),
        ("table41-full-force", []),
        ("table41-unconstrained-force", ["strategy.force=25N"]),
    ]
    scenarios = [load_builtin(name, overrides) for name, overrides in plan]
    coupons = synthetic_coupons(
        scenarios, preston=1.5e-9, modulus=500e3, rng=np.random.default_rng(seed)
    )
    lines = [
        "# Synthetic coupons written by teleosand calibrate --demo: k_p = 1.5e-9 m s^2/kg and a",
        "# 500 kPa pad (the scenarios' preset says 672 kPa); try",
        "#     teleosand calibrate coupons.toml --fit-modulus",
        'position_error = "0.5mm"',
    ]
    for i, ((name, overrides), c) in enumerate(zip(plan, coupons, strict=True)):
        csv = f"coupon-{i + 1}.csv"
        profile = MeasuredProfile(
            c.profile.x, c.profile.depth, resolution=c.profile.resolution,
            source=f"synthetic coupon {i + 1}",
        )  # fmt: skip
        write_profile(out / csv, profile)
        lines += ["", "[[coupon]]", f'name = "coupon {i + 1}"', f'scenario = "{name}"']
        if overrides:
            lines.append("set = [" + ", ".join(f'"{o}"' for o in overrides) + "]")
        lines.append(f'measurement = "{csv}"')
    path = out / "coupons.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


# --- figures ----------------------------------------------------------------------------


def _figure(height: float) -> Any:
    with optional_imports("plots"):
        from matplotlib.figure import Figure
    return Figure(figsize=(7.0, height), layout="constrained")


def _save(fig: Any, path: str | Path) -> Path:
    with optional_imports("plots"):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(p, dpi=120)
    return p


def plot_residuals(cal: Calibration, path: str | Path, title: str = "") -> Path:
    """Two panels: the readings and the fitted centrelines against x, and the residuals
    (measured - fitted) against x, per coupon, with the band of +-2 sigma.

    Raises
    ------
    MissingExtraError
        Without matplotlib (``teleosand[plots]``).
    """
    fig = _figure(6.0)
    top, bottom = fig.subplots(2, 1, sharex=True)
    colours = [f"C{i % 10}" for i in range(len(cal.coupons))]
    for name, x, m, (cx, cd), c in zip(
        cal.coupons, cal.positions, cal.measured, cal.curves, colours, strict=True
    ):
        top.plot(cx * 1e3, cd * 1e6, color=c, linewidth=1.0)
        top.plot(x * 1e3, m * 1e6, "o", color=c, markersize=3, label=name)
    for x, r, c in zip(cal.positions, cal.residuals, colours, strict=True):
        bottom.plot(x * 1e3, r * 1e6, "o-", color=c, markersize=3, linewidth=0.6)
    band = 2e6 * cal.sigma
    bottom.axhspan(-band, band, color="0.9", label="+-2 sigma", zorder=0)
    bottom.axhline(0.0, color="k", linewidth=0.6)
    top.set_ylabel("depth (um)")
    top.set_ylim(bottom=min(0.0, min(float(m.min()) for m in cal.measured) * 1e6))
    top.legend(fontsize=7, loc="upper center", ncol=min(len(cal.coupons), 2))
    top.set_title(
        title or f"k_p = {cal.preston:.4g} m s^2/kg (lines: fitted; points: measured)",
        fontsize=10,
    )
    bottom.set_xlabel("x (mm)")
    bottom.set_ylabel("measured - fitted (um)")
    bottom.legend(fontsize=7, loc="lower right")
    return _save(fig, path)


def plot_modulus_profile(cal: Calibration, path: str | Path, title: str = "") -> Path:
    """The profiled sum of squares over the pad modulus, scaled to the interval's threshold
    (1 at the interval's ends), with the fitted modulus and the interval marked.

    Raises
    ------
    InvalidParameterError
        If the modulus was not fitted.
    MissingExtraError
        Without matplotlib (``teleosand[plots]``).
    """
    if cal.modulus_profile is None or cal.modulus_interval is None:
        raise InvalidParameterError(
            "cal", "a calibration of k_p alone", "one with fit_modulus=True"
        )
    moduli, sums = cal.modulus_profile
    scaled = (sums - cal.sse) / (cal.threshold - cal.sse)
    fig = _figure(3.6)
    ax = fig.subplots()
    ax.plot(moduli / 1e3, scaled, "o-", markersize=3, linewidth=1.0, label="profile")
    ax.axhline(1.0, color="k", linestyle=":", label=f"{cal.level:.0%} threshold")
    lo, hi = cal.modulus_interval
    assert cal.modulus_bounds is not None
    shown_lo = max(lo, cal.modulus_bounds[0])
    shown_hi = min(hi, cal.modulus_bounds[1])
    ax.axvspan(shown_lo / 1e3, shown_hi / 1e3, color="0.9", label="interval", zorder=0)
    ax.axvline(cal.modulus / 1e3, color="tab:red", linewidth=1.0, label="fitted")
    # the neighbourhood of the interval, where the profile rises through the threshold
    span = shown_hi - shown_lo
    near = (moduli >= shown_lo - 1.5 * span) & (moduli <= shown_hi + 1.5 * span)
    ax.set_xlim(float(moduli[near].min()) / 1e3, float(moduli[near].max()) / 1e3)
    ax.set_ylim(-0.05, 4.0)
    ax.set_xlabel("pad modulus (kPa)")
    ax.set_ylabel("(SSE - SSE min) / (threshold - SSE min)")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(
        title
        or f"pad modulus {cal.modulus / 1e3:.4g} kPa, "
        f"interval [{lo / 1e3:.4g}, {hi / 1e3:.4g}] kPa",
        fontsize=10,
    )
    return _save(fig, path)
