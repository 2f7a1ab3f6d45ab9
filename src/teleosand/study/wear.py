"""Sandpaper wear: fitted from coupons sanded on one sheet, and compensated in a long session.

The thesis leaves the dulling of the abrasive to future work (sec. 8.2.5): a sheet removes
less as it is used, so depth control on a worn sheet removes less than it promises. The wear
models and their exact integration are those of :mod:`teleosand.removal.wear`; this module

- fits a :class:`~teleosand.removal.VolumeWear` and the fresh sheet's Preston coefficient to
  coupons sanded one after another on one sheet (:func:`fit_wear`): each coupon's removed
  volume (weighed, say) and the force and abrasive speed it was sanded with, by nonlinear
  least squares, with confidence intervals;
- makes such coupons with the simulator (:func:`synthetic_coupons`), with measurement noise;
- runs a long session of depth-control passes on one sheet (:func:`wear_session`), the forces
  of each pass chosen tick by tick by the controller
  (:class:`~teleosand.control.TeleopController`) with and without its wear compensation, and
  the removal of each pass simulated on the wearing sheet, its state chained pass to pass.

Examples
--------
>>> from teleosand.removal import Preston, VolumeWear
>>> truth = VolumeWear(0.4, 2e-6)
>>> coupons = synthetic_coupons(truth, Preston(1.362e-9), count=8, minutes=0.25, seed=1)
>>> fit = fit_wear(coupons)
>>> fit.wear.floor > 0.3, 1.5e-6 < fit.wear.volume_scale < 2.5e-6
(True, True)
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares
from scipy.stats import t as student_t

from ..checks import finite_array
from ..control import ControlInputs, ControllerConfig, Mode, TeleopController, TriggerScale
from ..errors import InvalidParameterError, SolverError
from ..extras import optional_imports
from ..parts import ConstantCurvaturePart, FlatPart, Part
from ..removal import OrbitSpeed, Preston, Sander, VolumeWear, paper_history
from ..sim import ConstantForce, GivenForces, Sinusoid, simulate

__all__ = [
    "Coupon",
    "SessionCase",
    "WearFit",
    "WearSession",
    "fit_wear",
    "plot_wear_session",
    "synthetic_coupons",
    "wear_session",
]

Array = NDArray[np.float64]

#: The 57 mm pad of the thesis's curved parts (sec. 4.2), used by the examples here.
CURVED_PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
#: The Preston coefficient of the thesis's simulations (ch. 4), m s^2/kg.
THESIS_PRESTON = Preston(1.362e-9)
#: The session's sheet by default: to 40 % over 10 cm^3 removed.
SESSION_WEAR = VolumeWear(0.4, 10e-6)


@dataclass(frozen=True, eq=False, init=False)
class Coupon:
    """One coupon sanded on the sheet: what it lost and how it was sanded.

    Parameters
    ----------
    removed : float
        The volume the coupon lost, m^3 (its mass loss over its density, or its depth
        profile integrated).
    force : array_like
        The force on the coupon at each step, N (>= 0).
    abrasive_speed : array_like
        The mean abrasive speed at each step, m/s (>= 0): ``E omega_m`` for the thesis's
        orbital sander (eq. 3.9).
    duration : array_like
        Each step's duration, s (>= 0).
    """

    removed: float
    force: Array
    abrasive_speed: Array
    duration: Array

    def __init__(
        self, removed: float, force: ArrayLike, abrasive_speed: ArrayLike, duration: ArrayLike
    ) -> None:
        volume = float(removed)
        if not (math.isfinite(volume) and volume > 0.0):
            raise InvalidParameterError("removed", removed, "finite and > 0 m^3")
        arrays = []
        for name, x, unit in (
            ("force", force, "N"),
            ("abrasive_speed", abrasive_speed, "m/s"),
            ("duration", duration, "s"),
        ):
            a = finite_array(name, x, unit).ravel()
            if a.size and a.min() < 0.0:
                raise InvalidParameterError(name, float(a.min()), f"finite and >= 0 {unit}")
            arrays.append(a)
        if not arrays[0].size == arrays[1].size == arrays[2].size > 0:
            raise InvalidParameterError(
                "duration",
                f"{arrays[2].size} steps",
                f"as many steps as force ({arrays[0].size}) and abrasive_speed "
                f"({arrays[1].size}), at least one",
            )
        object.__setattr__(self, "removed", volume)
        for name, a in zip(("force", "abrasive_speed", "duration"), arrays, strict=True):
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def work(self) -> Array:
        """``F v dt`` of each step, N m: a fresh sheet removes ``k_p`` times it."""
        return np.asarray(self.force * self.abrasive_speed * self.duration)


@dataclass(frozen=True, eq=False)
class WearFit:
    """A wear model and the fresh sheet's Preston coefficient fitted to coupons.

    Attributes
    ----------
    wear : VolumeWear
        The fitted floor and volume scale.
    preston : Preston
        The fresh sheet's coefficient.
    floor_interval, volume_scale_interval, preston_interval : (float, float)
        Confidence intervals of the three (at ``confidence``), in their units (-, m^3,
        m s^2/kg), from the linearised covariance of the fit.
    confidence : float
        The intervals' level, 0 to 1.
    residual_rms : float
        RMS of the relative residuals of the coupons' volumes.
    predicted : ndarray
        The fitted model's volume of each coupon, m^3.
    """

    wear: VolumeWear
    preston: Preston
    floor_interval: tuple[float, float]
    volume_scale_interval: tuple[float, float]
    preston_interval: tuple[float, float]
    confidence: float
    residual_rms: float
    predicted: Array


def _predicted(coupons: Sequence[Coupon], kp: float, wear: VolumeWear, used: float) -> Array:
    """Each coupon's volume on one sheet of ``wear`` sanded in order from state ``used``."""
    work = np.concatenate([c.work for c in coupons])
    dt = np.concatenate([c.duration for c in coupons])
    history = paper_history(wear, kp * work, dt, used)
    removed = history.efficiency * kp * work
    edges = np.cumsum([0] + [c.work.size for c in coupons])
    return np.array([removed[a:b].sum() for a, b in itertools.pairwise(edges)])


def fit_wear(coupons: Sequence[Coupon], *, used: float = 0.0, confidence: float = 0.95) -> WearFit:
    """Fit ``eta(V) = floor + (1 - floor) exp(-V / V0)`` and ``k_p`` to coupons on one sheet.

    Parameters
    ----------
    coupons : sequence of Coupon
        In the order they were sanded, all on one sheet; at least four.
    used : float
        The volume the sheet had removed before the first coupon, m^3 (0: a fresh sheet).
    confidence : float
        Level of the intervals, 0 to 1.

    Returns
    -------
    WearFit

    Notes
    -----
    Each coupon's predicted volume is the sheet's state integrated exactly over its steps
    (:func:`~teleosand.removal.paper_history`); the residuals are relative, so that each
    coupon counts alike. The intervals are Student-t intervals on ``n - 3`` degrees of freedom
    from the Jacobian at the solution, each clipped to its parameter's range; a direction the
    coupons do not determine (the decay of a sheet that did not wear) gets the variance its
    small singular value gives, not the zero of a pseudo-inverse: ``V0``'s interval then
    reaches far beyond the volume removed.

    Raises
    ------
    InvalidParameterError
        Fewer than four coupons, or a confidence outside (0, 1).
    SolverError
        If the least-squares solver fails.
    """
    if len(coupons) < 4:
        raise InvalidParameterError(
            "coupons", f"{len(coupons)} coupons", "at least 4 (three parameters and a residual)"
        )
    if not 0.0 < confidence < 1.0:
        raise InvalidParameterError("confidence", confidence, "between 0 and 1")
    measured = np.array([c.removed for c in coupons])
    work = np.array([c.work.sum() for c in coupons])
    kp0 = float(measured[0] / work[0])  # the first coupon, on the freshest sheet
    v0 = float(measured.sum()) / 3.0

    def model(p: Array) -> tuple[float, VolumeWear]:
        return p[0] * kp0, VolumeWear(float(np.clip(p[1], 0.0, 1.0)), p[2] * v0)

    def residuals(p: Array) -> Array:
        kp, wear = model(p)
        return np.asarray(_predicted(coupons, kp, wear, used) / measured - 1.0)

    start = np.array([1.0, 0.5, 1.0])
    sol = least_squares(
        residuals, start, bounds=([1e-6, 0.0, 1e-6], [1e6, 1.0, 1e6]), x_scale=1.0,
        xtol=1e-12, ftol=1e-12, gtol=1e-12,
    )  # fmt: skip
    if not sol.success:
        raise SolverError(f"the wear fit did not converge: {sol.message}")
    dof = len(coupons) - 3
    rss = float(np.sum(sol.fun**2))
    jac = np.asarray(sol.jac)
    # The parameters' variances from the Jacobian's singular values; one below the rank
    # tolerance of numpy.linalg.matrix_rank is a direction the coupons do not determine (V0
    # of a sheet that did not wear), whose variance is infinite, where a pseudo-inverse drops
    # it and gives that parameter an interval of zero width.
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    tol = sv.max(initial=0.0) * max(jac.shape) * np.finfo(float).eps
    determined = sv > tol
    inverse = np.full(sv.shape, math.inf)
    inverse[determined] = 1.0 / sv[determined] ** 2
    share = vt.T**2  # each parameter's share in each direction
    with np.errstate(invalid="ignore"):  # 0 * inf: no share in an undetermined direction
        var = np.where(share > 0.0, share * inverse, 0.0).sum(axis=1)
    var = var * (rss / dof if dof > 0 else math.inf)
    half = student_t.ppf(0.5 + 0.5 * confidence, dof) * np.sqrt(var)
    scale = np.array([kp0, 1.0, v0])
    low, high = np.array([0.0, 0.0, 0.0]), np.array([math.inf, 1.0, math.inf])  # the ranges
    lo = np.clip((sol.x - half) * scale, low, high)
    hi = np.clip((sol.x + half) * scale, low, high)
    kp, wear = model(sol.x)
    return WearFit(
        wear=wear,
        preston=Preston(kp),
        floor_interval=(float(lo[1]), float(hi[1])),
        volume_scale_interval=(float(lo[2]), float(hi[2])),
        preston_interval=(float(lo[0]), float(hi[0])),
        confidence=confidence,
        residual_rms=math.sqrt(rss / len(coupons)),
        predicted=_predicted(coupons, kp, wear, used),
    )


def synthetic_coupons(
    wear: VolumeWear,
    preston: Preston,
    *,
    count: int = 10,
    minutes: float = 1.0,
    force: float = 30.0,
    noise: float = 0.01,
    sander: Sander = CURVED_PAD,
    grid: float = 2e-3,
    sample_rate: float = 50.0,
    seed: int = 0,
) -> list[Coupon]:
    """Coupons sanded one after another on one sheet, simulated, their volumes with noise.

    Each coupon is a flat 250 x 60 mm plate sanded at a constant ``force`` (N) for
    ``minutes`` along a sinusoid of 85 mm amplitude and 4 s period; its removed volume is
    the simulated depth over the grid (``grid`` m) times the cell area, times ``1 + noise``
    times a standard normal deviate (a balance's and density's relative error).

    Returns
    -------
    list of Coupon
        In the order they were sanded.
    """
    rng = np.random.default_rng(seed)
    periods = max(1, round(minutes * 60.0 / 4.0))
    part = FlatPart(0.25, 0.06)
    trajectory = Sinusoid(0.085, 4.0, periods, sample_rate)
    weights = trajectory.samples().weights()
    used = 0.0
    coupons = []
    for _ in range(count):
        r = simulate(part, trajectory, ConstantForce(force), sander=sander, preston=preston,
                     grid=grid, wear=wear, paper_used=used)  # fmt: skip
        assert r.paper_used is not None
        used = r.paper_used
        volume = float(r.depth.sum()) * r.spacing**2 * (1.0 + noise * rng.standard_normal())
        speed = np.asarray(OrbitSpeed().mean_speed(sander, r.speed), dtype=np.float64)
        coupons.append(Coupon(volume, r.force, speed, weights))
    return coupons


@dataclass(frozen=True, eq=False)
class SessionCase:
    """One way of running the session: its passes' depths and the sheet.

    Attributes
    ----------
    name : str
        ``"uncompensated"``, ``"compensated"`` (the sheet's own model) or
        ``"compensated, fitted"`` (a model fitted from coupons).
    depth : ndarray
        Each pass's mean depth over the interior of the stroke, m: two strokes (there and
        back), so twice the depth asked of a stroke where the law is exact.
    error : ndarray
        Each pass's relative depth error, ``depth / (2 target) - 1``.
    efficiency : ndarray
        The sheet's efficiency at the end of each pass.
    estimated : ndarray
        The controller's estimate of it (1 without compensation).
    """

    name: str
    depth: Array
    error: Array
    efficiency: Array
    estimated: Array

    @property
    def mean_abs_error(self) -> float:
        """The mean of ``|error|`` over the session's passes."""
        return float(np.mean(np.abs(self.error)))


@dataclass(frozen=True, eq=False)
class WearSession:
    """A long session of depth-control passes on one wearing sheet, run several ways.

    Attributes
    ----------
    t : ndarray
        The end time of each pass, s.
    target : float
        The depth asked of each stroke, m (a pass is two strokes).
    cases : dict
        :class:`SessionCase` by name.
    wear : VolumeWear
        The sheet's true wear.
    fit : WearFit or None
        The fit from coupons that fed the ``"compensated, fitted"`` case.
    """

    t: Array
    target: float
    cases: Mapping[str, SessionCase]
    wear: VolumeWear
    fit: WearFit | None = None
    info: Mapping[str, str] = field(default_factory=dict)


def _interior(x: Array, amplitude: float, pad_radius: float) -> NDArray[np.bool_]:
    return np.asarray(np.abs(x) <= amplitude - pad_radius)


def _pass_forces(ctl: TeleopController, part: Part, trajectory: Sinusoid, t0: float) -> Array:
    """The controller's force at each sample of one pass, ticking at the sample times.

    A pass after the first starts where the last ended: its first sample is the last one's
    tick, whose command it holds (ticking it again could read as a clock stepping back by a
    rounding error of ``t0``, the safe state).
    """
    s = trajectory.samples()
    curv = part.curvature(s.x, s.y)
    forces = np.empty(s.t.size)
    first = 0 if t0 == 0.0 else 1
    forces[0] = ctl.force
    for k in range(first, s.t.size):
        t = t0 + float(s.t[k])
        u = ControlInputs(
            (float(s.vx[k]), float(s.vy[k])),
            float(curv.k1[k]),
            float(curv.k2[k]),
            (float(curv.k2_direction[k, 0]), float(curv.k2_direction[k, 1])),
            1.0,
            Mode.DEPTH,
            stamp=t,
        )
        forces[k] = ctl.step(t, u).force
    return forces


def wear_session(
    wear: VolumeWear = SESSION_WEAR,
    *,
    preston: Preston = THESIS_PRESTON,
    minutes: float = 30.0,
    depth: float = 5e-6,
    sander: Sander = CURVED_PAD,
    part: Part | None = None,
    sample_rate: float = 50.0,
    grid: float = 1e-3,
    fit: WearFit | None = None,
) -> WearSession:
    """Sand one part pass after pass on one sheet, with depth control, three ways.

    Parameters
    ----------
    wear : VolumeWear
        The sheet's true wear; the sheet starts fresh.
    preston : Preston
        The fresh sheet's true coefficient.
    minutes : float
        The session's length; each pass is one 4 s period of an 85 mm sinusoid: two
        strokes, there and back.
    depth : float
        The depth asked of each stroke (full trigger), m.
    sander : Sander
    part : Part, optional
        The thesis's unconstrained part by default (250 x 60 mm, k = (2, 1.33) 1/m, travel
        along k1).
    sample_rate : float
        Controller ticks and simulator samples per second, Hz.
    grid : float
        Simulator grid spacing, m.
    fit : WearFit, optional
        A model fitted from coupons: the controller of a third case is fed it (its wear
        model and its Preston coefficient).

    Returns
    -------
    WearSession
        Per case and pass, the mean depth over the interior of the stroke (``|x| <= A - R``)
        of the width-averaged depth profile (the depth that depth control holds), its error
        against the two strokes' ``2 depth``, the true and the estimated efficiency.
    """
    part = ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33) if part is None else part
    amplitude, period = 0.085, 4.0
    trajectory = Sinusoid(amplitude, period, 1, sample_rate)
    passes = max(1, round(minutes * 60.0 / period))
    feeds: dict[str, tuple[Preston, VolumeWear | None]] = {
        "uncompensated": (preston, None),
        "compensated": (preston, wear),
    }
    if fit is not None:
        feeds["compensated, fitted"] = (fit.preston, fit.wear)
    cases = {}
    for name, (kp, model) in feeds.items():
        config = ControllerConfig(
            sander, kp, targets=TriggerScale(depth, 18.5), detector=None, wear=model
        )
        ctl = TeleopController(config)
        used = 0.0
        depths, etas, estimates = [], [], []
        for i in range(passes):
            forces = _pass_forces(ctl, part, trajectory, i * period)
            r = simulate(part, trajectory, GivenForces(forces, "controller"), sander=sander,
                         preston=preston, grid=grid, wear=wear, paper_used=used)  # fmt: skip
            assert r.paper_used is not None
            used = r.paper_used
            profile = r.mean_depth_profile()
            depths.append(float(profile[_interior(r.x, amplitude, sander.pad_radius)].mean()))
            etas.append(float(np.asarray(r.efficiency)[-1]))
            estimates.append(ctl.efficiency)
        d = np.array(depths)
        error = d / (2.0 * depth) - 1.0
        cases[name] = SessionCase(name, d, error, np.array(etas), np.array(estimates))
    return WearSession(
        t=np.arange(1, passes + 1, dtype=np.float64) * period,
        target=depth,
        cases=cases,
        wear=wear,
        fit=fit,
        info={"part": part.label, "wear": wear.label, "sample_rate": f"{sample_rate:g} Hz"},
    )


_COLOURS = {
    "uncompensated": "tab:red",
    "compensated": "tab:blue",
    "compensated, fitted": "tab:green",
}


def plot_wear_session(session: WearSession, path: str | Path) -> Path:
    """Depth error per pass against time, one curve per case, and the sheet's efficiency.

    Needs the ``plots`` extra (matplotlib).
    """
    with optional_imports("plots"):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 5.6))
    ax, low = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2.2, 1.0]})
    minutes = session.t / 60.0
    for name, case in session.cases.items():
        ax.plot(minutes, 100.0 * case.error, color=_COLOURS.get(name), lw=1.2,
                label=f"{name}: mean |error| {100 * case.mean_abs_error:.1f} %")  # fmt: skip
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_ylabel("depth error per pass, %")
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(
        f"depth control, {session.target * 1e6:g} um a stroke, on one sheet ({session.wear.label})",
        fontsize=10,
    )
    for name, case in session.cases.items():
        colour = _COLOURS.get(name)
        low.plot(minutes, case.efficiency, color=colour, lw=1.2, label=f"sheet, {name}")
        if name != "uncompensated":
            low.plot(minutes, case.estimated, color=colour, lw=1.0, ls=(0, (4, 3)))
    low.plot([], [], color="k", lw=1.0, ls=(0, (4, 3)), label="dashed: the controller's estimate")
    low.set_ylabel("efficiency")
    low.set_xlabel("time, min")
    low.set_ylim(0.0, 1.05)
    low.legend(fontsize=7, loc="lower left", ncol=2)
    fig.tight_layout()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(p, dpi=120)
    return p
