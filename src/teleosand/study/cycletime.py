"""Cycle time: the fastest settings that remove a depth to a quality, and the Pareto front.

Thesis sec. 8.2.6 argues that depth control, with about half the RMS variation of constant
force on parts of non-constant curvature, "could cut cycle times in half while maintaining
the original quality". This module makes that a computation. For a part, a round orbital
sander, a target mean depth and a tolerance on the variation it searches

- the **strategy's setting**: the force of constant force, or the depth per pass of depth
  control, solved (not assumed linear) so that the mean depth reaches the target;
- the **speed profile**: a sinusoid of the scenario's amplitude (its period) or trapezoidal
  strokes over the same span (cruise speed and acceleration);
- the **number of passes**;

under the limits of :class:`Limits` (the force unit's largest and smallest force, the
robot's speed and acceleration) and the pad model's compression bound (the simulator
refuses a force beyond it), and returns the fastest setting of each strategy and the Pareto
front of sanding time against RMS variation.

**The quality.** The depth is the centreline depth (``simulate(..., centreline_only=True)``)
over the scenario's metric region (:func:`teleosand.sim.metrics.region`); the *mean depth*
is its mean and the *RMS variation* its RMS about that mean, in m
(:func:`teleosand.sim.metrics.spread`, the thesis's RMS of the operator experiments, sec.
5.3). The tolerance is on that RMS, in m. The normalised RMS of thesis Table 4.1 (about the
maximum) is reported beside it.

**Depth control and the force limit.** The force unit cannot exceed its maximum force, so
depth control's command is clipped there (:class:`~teleosand.sim.Clipped`): asking for more
depth per pass than the unit can give at the fastest, most curved samples shortens the cycle
and costs evenness. That is the trade-off of depth control; constant force trades only through
the force itself (the contact grows with it) and the motion.

Removal is accumulated on a coarse grid at a modest sample rate (0.5 mm, 100 Hz by default)
so that a whole front takes seconds; :func:`resolution_check` re-runs a setting at the
thesis's 0.25 mm and 1 kHz to say what the coarsening changed. Keep the region's ends on grid
points (the thesis's strokes, ``A - R`` = 56.5 mm and 59.5 mm, need 0.5 mm): the metric
takes the points inside the region, and where the depth is steep at its ends a region cut
short by half a cell moves the RMS by several per cent (6 % for constant force on the
variable-curvature part at 1 mm).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..checks import at_least, positive
from ..errors import FieldError, InvalidParameterError, ModelValidityError
from ..extras import optional_imports
from ..parts import Part
from ..removal import Preston, Sander, SpeedModel
from ..sim import (
    Actuation,
    Clipped,
    ConstantForce,
    DepthControl,
    SimulationResult,
    Sinusoid,
    Strategy,
    Trajectory,
    TrapezoidalMotion,
    simulate,
)
from ..sim import metrics as m

if TYPE_CHECKING:
    from ..files.scenario import Scenario

__all__ = [
    "PROFILES",
    "STRATEGIES",
    "CycleProblem",
    "CycleTimeResult",
    "Evaluation",
    "Limits",
    "Motion",
    "ProfileName",
    "RatioRow",
    "ResolutionCheck",
    "StrategyName",
    "cycle_time",
    "evaluate",
    "pareto_front",
    "plot_front",
    "ratio_rows",
    "resolution_check",
    "table_text",
]

Array = NDArray[np.float64]
StrategyName = Literal["depth-control", "constant-force"]
ProfileName = Literal["sinusoid", "trapezoidal"]
STRATEGIES: tuple[StrategyName, ...] = ("depth-control", "constant-force")
PROFILES: tuple[ProfileName, ...] = ("sinusoid", "trapezoidal")
ProgressCallback = Callable[[int, int], None]

_DEPTH_RTOL = 1e-4  # the mean depth reaches the target to this share
_MAX_SAMPLES = 1e6  # per trajectory: 2.8 h of sanding at 100 Hz, some GB of simulation


@dataclass(frozen=True, slots=True)
class Limits:
    """What the force unit and the robot can do.

    Parameters
    ----------
    max_force : float
        Largest force the force unit applies, N (60 N, the controller's default
        ``max_force``). Depth control's commands are clipped to it; a constant force above it
        is not allowed.
    min_force : float
        Smallest force the unit holds in contact, N; smaller commands are raised to it
        (:class:`~teleosand.sim.Actuation`'s ``min_force``).
    max_speed : float
        Largest travel speed of the robot, m/s.
    max_acceleration : float
        Largest acceleration of the robot along the path, m/s^2.

    Examples
    --------
    >>> Limits(max_force=40.0).label
    'force 0-40 N, speed <= 0.3 m/s, acceleration <= 1 m/s^2'
    """

    max_force: float = 60.0
    min_force: float = 0.0
    max_speed: float = 0.3
    max_acceleration: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_force", positive("limits.max_force", self.max_force, "N"))
        object.__setattr__(
            self,
            "min_force",
            at_least("limits.min_force", self.min_force, "N", 0.0, strict=False),
        )
        if self.min_force >= self.max_force:
            raise InvalidParameterError(
                "limits.min_force", self.min_force, f"< max_force = {self.max_force:g} N"
            )
        object.__setattr__(self, "max_speed", positive("limits.max_speed", self.max_speed, "m/s"))
        object.__setattr__(
            self,
            "max_acceleration",
            positive("limits.max_acceleration", self.max_acceleration, "m/s^2"),
        )

    @property
    def label(self) -> str:
        return (
            f"force {self.min_force:g}-{self.max_force:g} N, speed <= {self.max_speed:g} m/s, "
            f"acceleration <= {self.max_acceleration:g} m/s^2"
        )


@dataclass(frozen=True, slots=True)
class CycleProblem:
    """What to remove, where, with what, to which quality.

    Parameters
    ----------
    part : Part
    sander : Sander
        The round random-orbital sander.
    preston : float
        Preston coefficient, m s^2/kg.
    speed_model : SpeedModel
        Mean abrasive speed model of the sander.
    amplitude : float
        Half the stroke, m: the pad centre travels ``centre +- amplitude`` along
        ``direction``.
    depth : float
        Target mean depth over the region, m.
    tolerance : float
        Largest RMS variation about the mean depth over the region, m.
    limits : Limits
    region : {"span", "span-less-radius", "span-less-diameter"}
        Where the depth is judged (:func:`teleosand.sim.metrics.region`).
    grid : float
        Grid spacing of the centreline, m, at most a quarter of the pad radius; one that puts
        the region's ends on grid points.
    sample_rate : float
        Samples per second of every trajectory, Hz; at least ``4 max_speed / R``, so that the
        pad centre moves at most a quarter of the pad radius ``R`` between samples.
    centre_x, centre_y : float
        Centre of the stroke, m.
    direction : float
        Angle of the stroke from the part's x axis, rad.
    name : str
        What the problem is (a scenario's name), for tables and figures.
    """

    part: Part
    sander: Sander
    preston: float
    speed_model: SpeedModel
    amplitude: float
    depth: float
    tolerance: float
    limits: Limits = field(default_factory=Limits)
    region: m.RegionName = "span-less-radius"
    grid: float = 0.5e-3
    sample_rate: float = 100.0
    centre_x: float = 0.0
    centre_y: float = 0.0
    direction: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.sander, Sander):
            raise FieldError("sander", repr(self.sander), "a teleosand.removal.Sander")
        object.__setattr__(self, "preston", Preston(self.preston).coefficient)
        object.__setattr__(self, "amplitude", positive("amplitude", self.amplitude, "m"))
        object.__setattr__(self, "depth", positive("depth", self.depth, "m"))
        object.__setattr__(self, "tolerance", positive("tolerance", self.tolerance, "m"))
        if self.region not in m.REGION_NAMES:
            raise FieldError("region", self.region, f"one of {', '.join(m.REGION_NAMES)}")
        object.__setattr__(self, "grid", positive("grid", self.grid, "m"))
        if self.grid > 0.25 * self.sander.pad_radius:
            raise InvalidParameterError(
                "grid",
                f"{self.grid * 1e3:g} mm",
                f"<= {0.25 * self.sander.pad_radius * 1e3:.3g} mm, a quarter of the pad radius: "
                "coarser, the region holds a few grid points and its RMS means nothing",
            )
        object.__setattr__(self, "sample_rate", positive("sample_rate", self.sample_rate, "Hz"))
        # coarser, the removal falls on a few dots of the stroke and its RMS means nothing
        lowest = 4.0 * self.limits.max_speed / self.sander.pad_radius
        if self.sample_rate < lowest:
            raise InvalidParameterError(
                "sample_rate",
                f"{self.sample_rate:g} Hz",
                f">= {lowest:.3g} Hz: at the top speed {self.limits.max_speed:g} m/s the pad "
                f"centre moves at most a quarter of the pad radius "
                f"({self.sander.pad_radius * 1e3:g} mm) between samples",
            )

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        *,
        depth: float,
        tolerance: float,
        limits: Limits | None = None,
        grid: float = 0.5e-3,
        sample_rate: float = 100.0,
    ) -> CycleProblem:
        """The problem of a scenario's part, sander, stroke and metric region.

        The scenario's trajectory gives the stroke: a sinusoid's amplitude, centre and
        direction, or a trapezoidal profile's end points. Its strategy is not used (the
        search chooses one). Round orbital sanders only.
        """
        tool = scenario.preset.tool
        if not tool.is_round_orbital:
            raise FieldError("scenario.tool", scenario.tool_label, "a round random-orbital sander")
        traj = scenario.trajectory
        if isinstance(traj, Sinusoid):
            amp, cx, cy, angle = traj.amplitude, traj.centre_x, traj.centre_y, traj.direction
        elif isinstance(traj, TrapezoidalMotion):
            (x0, y0), (x1, y1) = traj.start, traj.end
            amp = 0.5 * math.hypot(x1 - x0, y1 - y0)
            cx, cy, angle = 0.5 * (x0 + x1), 0.5 * (y0 + y1), math.atan2(y1 - y0, x1 - x0)
        else:
            raise FieldError(
                "scenario.trajectory", traj.label, "a sinusoid or a trapezoidal profile"
            )
        return cls(
            part=scenario.part,
            sander=scenario.preset.sander,
            preston=scenario.preset.preston.coefficient,
            speed_model=scenario.speed_model,
            amplitude=amp,
            depth=depth,
            tolerance=tolerance,
            limits=Limits() if limits is None else limits,
            region=_region_name(scenario.region),
            grid=grid,
            sample_rate=sample_rate,
            centre_x=cx,
            centre_y=cy,
            direction=angle,
            name=scenario.name,
        )


def _region_name(name: str) -> m.RegionName:
    for known in m.REGION_NAMES:
        if name == known:
            return known
    raise FieldError("metrics.region", name, f"one of {', '.join(m.REGION_NAMES)}")


@dataclass(frozen=True, slots=True)
class Motion:
    """How the pad travels: the speed profile and the number of passes.

    Parameters
    ----------
    profile : {"sinusoid", "trapezoidal"}
    passes : int
        Times the pad crosses the middle of the stroke: two per period of a sinusoid, one
        per stroke of a trapezoidal profile.
    speed : float
        Peak speed, m/s: ``2 pi A / T`` for a sinusoid of period ``T``; the cruise speed of
        a trapezoidal profile (a triangle's peak when the stroke is too short for it).
    acceleration : float
        Peak acceleration, m/s^2: ``4 pi^2 A / T^2`` for a sinusoid (set by its speed); the
        ramps' acceleration and deceleration of a trapezoidal profile.

    Examples
    --------
    >>> mo = Motion.sinusoid(0.085, 4.0, 1)
    >>> mo.passes, round(mo.speed, 4), round(mo.acceleration, 4), mo.duration(0.085)
    (2, 0.1335, 0.2097, 4.0)
    >>> round(Motion("trapezoidal", 3, 0.1, 0.5).duration(0.085), 9)  # 3 (0.17/0.1 + 0.1/0.5) s
    5.7
    """

    profile: ProfileName
    passes: int
    speed: float
    acceleration: float

    def __post_init__(self) -> None:
        if self.profile not in PROFILES:
            raise FieldError("motion.profile", self.profile, f"one of {', '.join(PROFILES)}")
        if isinstance(self.passes, bool) or not isinstance(self.passes, int) or self.passes < 1:
            raise FieldError("motion.passes", self.passes, "a whole number >= 1")
        if self.profile == "sinusoid" and self.passes % 2:
            raise FieldError("motion.passes", self.passes, "an even number for a sinusoid")
        object.__setattr__(self, "speed", positive("motion.speed", self.speed, "m/s"))
        object.__setattr__(
            self, "acceleration", positive("motion.acceleration", self.acceleration, "m/s^2")
        )

    @classmethod
    def sinusoid(cls, amplitude: float, period: float, periods: int) -> Motion:
        """A sinusoid of ``amplitude`` (m), ``period`` (s) and ``periods`` periods."""
        w = 2.0 * math.pi / positive("motion.period", period, "s")
        return cls("sinusoid", 2 * periods, amplitude * w, amplitude * w * w)

    def period(self, amplitude: float) -> float:
        """A sinusoid's period, s, for ``amplitude`` (m); for a trapezoidal profile, the time
        of one stroke there and back."""
        if self.profile == "sinusoid":
            return 2.0 * math.pi * amplitude / self.speed
        return 2.0 * self._stroke_time(amplitude)

    def _stroke_time(self, amplitude: float) -> float:
        distance, v, a = 2.0 * amplitude, self.speed, self.acceleration
        if v * v / a <= distance:
            return distance / v + v / a
        return 2.0 * math.sqrt(distance / a)  # a triangle: the cruise speed is never reached

    def duration(self, amplitude: float) -> float:
        """Sanding time, s, over a stroke of half-length ``amplitude`` (m)."""
        if self.profile == "sinusoid":
            return 0.5 * self.passes * self.period(amplitude)
        return self.passes * self._stroke_time(amplitude)

    def trajectory(self, problem: CycleProblem) -> Trajectory:
        """The trajectory of this motion over the problem's stroke."""
        A = problem.amplitude
        if self.profile == "sinusoid":
            return Sinusoid(
                A, self.period(A), self.passes // 2, problem.sample_rate,
                problem.centre_x, problem.centre_y, problem.direction,
            )  # fmt: skip
        c, s = math.cos(problem.direction), math.sin(problem.direction)
        start = (problem.centre_x - A * c, problem.centre_y - A * s)
        end = (problem.centre_x + A * c, problem.centre_y + A * s)
        return TrapezoidalMotion(
            start, end, self.speed, self.acceleration, None, self.passes, 0.0,
            problem.sample_rate,
        )  # fmt: skip

    @property
    def label(self) -> str:
        if self.profile == "sinusoid":
            return f"sinusoid, {self.passes} passes, peak {self.speed:.3g} m/s"
        return (
            f"trapezoidal, {self.passes} passes, {self.speed:.3g} m/s, "
            f"{self.acceleration:.3g} m/s^2"
        )


@dataclass(frozen=True, slots=True)
class Evaluation:
    """One setting, its parameter solved for the target mean depth, and what it gives.

    Attributes
    ----------
    strategy : {"depth-control", "constant-force"}
    motion : Motion
    parameter : float
        The constant force, N, or depth control's depth per pass (average over the removal
        width, eq. 3.5), m, that gives the target mean depth; NaN if none does.
    time : float
        Sanding time, s.
    rms : float
        RMS variation of the centreline depth about its mean over the region, m.
    rms_normalised : float
        The RMS of thesis Table 4.1: of the depth normalised to its maximum, about 1.
    mean_depth : float
        Mean centreline depth over the region, m.
    force_min, force_max, force_mean : float
        Force on the part over the run, N.
    feasible : bool
        Whether the setting keeps every limit and reaches the target mean depth.
    reason : str
        Why not, in words; empty when feasible.
    """

    strategy: StrategyName
    motion: Motion
    parameter: float
    time: float
    rms: float
    rms_normalised: float
    mean_depth: float
    force_min: float
    force_max: float
    force_mean: float
    feasible: bool
    reason: str = ""

    @property
    def label(self) -> str:
        if self.strategy == "constant-force":
            what = f"constant force {self.parameter:.4g} N"
        else:
            what = f"depth control {self.parameter * 1e6:.4g} um per pass"
        return f"{what}, {self.motion.label}"

    def within(self, tolerance: float) -> bool:
        """Whether the setting is feasible with an RMS variation within ``tolerance`` (m)."""
        return self.feasible and self.rms <= tolerance


def _strategy(problem: CycleProblem, name: StrategyName, parameter: float) -> Strategy:
    if name == "constant-force":
        return ConstantForce(parameter)
    return Clipped(DepthControl(parameter), problem.limits.max_force)


def _run(
    problem: CycleProblem,
    name: StrategyName,
    parameter: float,
    motion: Motion,
    *,
    grid: float | None = None,
    sample_rate: float | None = None,
) -> SimulationResult:
    p = problem
    if sample_rate is not None:
        p = replace(problem, sample_rate=sample_rate)
    actuation = Actuation(min_force=p.limits.min_force) if p.limits.min_force else None
    return simulate(
        p.part,
        motion.trajectory(p),
        _strategy(p, name, parameter),
        sander=p.sander,
        preston=p.preston,
        speed_model=p.speed_model,
        grid=p.grid if grid is None else grid,
        actuation=actuation,
        centreline_only=True,
    )


def _quality(result: SimulationResult, problem: CycleProblem) -> tuple[float, float, float]:
    """(mean depth m, RMS about the mean m, normalised RMS) of the centreline over the region."""
    where = m.region(result, problem.region)
    cols = m.columns_within(result.x, where.x_min, where.x_max, result.spacing)
    s = m.spread(result.centreline[cols], m.trapezoid_weights(result.x[cols]))
    return s.mean, s.rms, m.centreline_variation(result, where).rms


def _motion_reason(problem: CycleProblem, motion: Motion) -> str:
    lim = problem.limits
    if motion.speed > lim.max_speed * (1.0 + 1e-9):
        return f"speed {motion.speed:.4g} m/s > {lim.max_speed:g} m/s"
    if motion.acceleration > lim.max_acceleration * (1.0 + 1e-9):
        return f"acceleration {motion.acceleration:.4g} m/s^2 > {lim.max_acceleration:g} m/s^2"
    return ""


def evaluate(
    problem: CycleProblem,
    strategy: StrategyName,
    motion: Motion,
    *,
    guess: float | None = None,
) -> Evaluation:
    """Solve the strategy's parameter for the target mean depth on ``motion`` and judge it.

    Parameters
    ----------
    problem : CycleProblem
    strategy : {"depth-control", "constant-force"}
    motion : Motion
    guess : float, optional
        A first force (N) or depth per pass (m) to start the solution from.

    Returns
    -------
    Evaluation
        Infeasible, with its reason, where the motion breaks a limit, the force for the depth
        is beyond the force unit's range or the pad model's compression bound, or depth
        control clipped at the maximum force cannot reach the depth.

    Notes
    -----
    The mean depth is close to, but not exactly, proportional to the parameter on a curved
    part (the contact grows with the force, and depth control's commands are clipped), so
    the parameter is solved: fixed-point steps ``p <- p * target / mean(p)``, then the secant
    method, until the mean depth is within 0.01 % of the target.

    Examples
    --------
    >>> from teleosand.files.scenario import load_builtin
    >>> pb = CycleProblem.from_scenario(load_builtin("table41-flat-force"),
    ...                                 depth=20e-6, tolerance=5e-6)
    >>> e = evaluate(pb, "constant-force", Motion.sinusoid(pb.amplitude, 4.0, 1))
    >>> round(e.parameter, 2), round(e.mean_depth * 1e6, 3), e.feasible  # N, um
    (40.08, 20.0, True)
    """
    if strategy not in STRATEGIES:
        raise FieldError("strategy", strategy, f"one of {', '.join(STRATEGIES)}")
    time = motion.duration(problem.amplitude)
    reason = _motion_reason(problem, motion)
    if reason:
        return _infeasible(strategy, motion, time, reason)
    lim = problem.limits
    if guess is None:
        guess = 20.0 if strategy == "constant-force" else problem.depth / motion.passes
    try:
        parameter, result, mean = _solve(problem, strategy, motion, guess)
    except ModelValidityError as err:
        return _infeasible(strategy, motion, time, f"beyond the pad model: {err.allowed}")
    except _UnreachableError as err:
        return _infeasible(strategy, motion, time, str(err))
    _, rms, normalised = _quality(result, problem)
    force = result.force
    reason = ""
    if strategy == "constant-force" and parameter > lim.max_force * (1.0 + 1e-9):
        reason = f"force {parameter:.4g} N > {lim.max_force:g} N"
    elif strategy == "constant-force" and parameter < lim.min_force:
        reason = f"force {parameter:.4g} N < {lim.min_force:g} N"
    return Evaluation(
        strategy, motion, parameter, time, rms, normalised, mean,
        float(force.min()), float(force.max()), float(force.mean()), not reason, reason,
    )  # fmt: skip


def _infeasible(strategy: StrategyName, motion: Motion, time: float, reason: str) -> Evaluation:
    nan = math.nan
    return Evaluation(strategy, motion, nan, time, nan, nan, nan, nan, nan, nan, False, reason)


class _UnreachableError(Exception):
    """No parameter gives the target mean depth (said in words)."""


def _solve(
    problem: CycleProblem, strategy: StrategyName, motion: Motion, guess: float
) -> tuple[float, SimulationResult, float]:
    target = problem.depth
    lim = problem.limits
    cap = 4.0 * lim.max_force if strategy == "constant-force" else 50.0 * target / motion.passes
    p = guess
    history: list[tuple[float, float]] = []
    for _ in range(30):
        result = _run(problem, strategy, p, motion)
        mean = _quality(result, problem)[0]
        if abs(mean / target - 1.0) <= _DEPTH_RTOL:
            return p, result, mean
        history.append((p, mean))
        if len(history) >= 3 and history[-1][1] != history[-2][1]:
            (p0, h0), (p1, h1) = history[-2], history[-1]
            nxt = p1 + (target - h1) * (p1 - p0) / (h1 - h0)  # secant
        else:
            nxt = p * target / mean if mean > 0.0 else 2.0 * p
        if strategy == "constant-force" and nxt > cap:
            raise _UnreachableError(f"force over {cap:g} N needed for the depth")
        if strategy == "depth-control" and nxt > cap:
            raise _UnreachableError(
                f"the depth is not reached with the force clipped at {lim.max_force:g} N"
            )
        if strategy == "constant-force" and lim.min_force and nxt < lim.min_force:
            raise _UnreachableError(f"a force below the minimum {lim.min_force:g} N needed")
        p = max(nxt, 1e-3 * p)
    raise _UnreachableError("the mean depth did not settle on the target in 30 simulations")


def pareto_front(evaluations: Sequence[Evaluation]) -> tuple[Evaluation, ...]:
    """The feasible evaluations that no other beats in both time and RMS, fastest first.

    Examples
    --------
    >>> mo = Motion.sinusoid(0.1, 4.0, 1)
    >>> e = [Evaluation("constant-force", mo, 1.0, t, r, r, 1.0, 1.0, 1.0, 1.0, True)
    ...      for t, r in ((1.0, 3.0), (2.0, 2.0), (3.0, 2.5), (4.0, 1.0))]
    >>> [x.time for x in pareto_front(e)]
    [1.0, 2.0, 4.0]
    """
    ok = sorted((e for e in evaluations if e.feasible), key=lambda e: (e.time, e.rms))
    front: list[Evaluation] = []
    for e in ok:
        if not front or e.rms < front[-1].rms:
            front.append(e)
    return tuple(front)


@dataclass(frozen=True, slots=True)
class CycleTimeResult:
    """The search's answer.

    Attributes
    ----------
    problem : CycleProblem
    evaluations : tuple of Evaluation
        Every setting evaluated, the refinements included.
    fronts : dict
        Strategy name -> its Pareto front of time against RMS (:func:`pareto_front`).
    best : dict
        Strategy name -> its fastest setting within the tolerance, or None if it reaches none.
    """

    problem: CycleProblem
    evaluations: tuple[Evaluation, ...]
    fronts: dict[StrategyName, tuple[Evaluation, ...]]
    best: dict[StrategyName, Evaluation | None]

    def front(
        self, strategy: StrategyName, profile: ProfileName | None = None
    ) -> tuple[Evaluation, ...]:
        """The Pareto front of ``strategy``, over the settings of ``profile`` only if given."""
        if profile is None:
            return self.fronts.get(strategy, ())
        return pareto_front(
            [e for e in self.evaluations if e.strategy == strategy and e.motion.profile == profile]
        )

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready summary, SI units: the problem, each strategy's fastest setting and
        its front, and the time ratios at equal RMS."""
        p = self.problem
        return {
            "problem": {
                "name": p.name, "part": p.part.label, "depth_m": p.depth,
                "tolerance_m": p.tolerance, "region": p.region, "grid_m": p.grid,
                "sample_rate_Hz": p.sample_rate, "amplitude_m": p.amplitude,
                "max_force_N": p.limits.max_force, "min_force_N": p.limits.min_force,
                "max_speed_m_s": p.limits.max_speed,
                "max_acceleration_m_s2": p.limits.max_acceleration,
            },
            "evaluated": len(self.evaluations),
            "best": {s: None if b is None else _record(b) for s, b in self.best.items()},
            "fronts": {s: [_record(e) for e in f] for s, f in self.fronts.items()},
            "ratios": [
                {"rms_m": r.rms, "depth_control_s": _finite_or_none(r.depth_control),
                 "constant_force_s": _finite_or_none(r.constant_force),
                 "ratio": _finite_or_none(r.ratio)}
                for r in ratio_rows(self)
            ],
        }  # fmt: skip

    def fastest(self, strategy: StrategyName) -> Evaluation:
        """The fastest setting of ``strategy`` within the tolerance.

        Raises
        ------
        InvalidParameterError
            If the strategy reaches the tolerance with none of the settings searched; the
            message says the lowest RMS variation it reached.
        """
        best = self.best.get(strategy)
        if best is None:
            raise _tolerance_error(self.problem, self.fronts.get(strategy, ()), strategy)
        return best


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _record(e: Evaluation) -> dict[str, Any]:
    return {
        "strategy": e.strategy, "label": e.label, "profile": e.motion.profile,
        "passes": e.motion.passes, "speed_m_s": e.motion.speed,
        "acceleration_m_s2": e.motion.acceleration,
        "force_N" if e.strategy == "constant-force" else "depth_per_pass_m": e.parameter,
        "time_s": e.time, "rms_m": e.rms, "rms_normalised": e.rms_normalised,
        "mean_depth_m": e.mean_depth, "force_min_N": e.force_min, "force_max_N": e.force_max,
        "force_mean_N": e.force_mean,
    }  # fmt: skip


def _tolerance_error(
    problem: CycleProblem, front: Sequence[Evaluation], who: str
) -> InvalidParameterError:
    if not front:
        return InvalidParameterError(
            "tolerance", f"{problem.tolerance * 1e6:.4g} um",
            f"a problem {who} can meet at all: no setting kept the limits "
            f"({problem.limits.label}) and reached {problem.depth * 1e6:.4g} um",
        )  # fmt: skip
    low = min(front, key=lambda e: e.rms)
    return InvalidParameterError(
        "tolerance", f"{problem.tolerance * 1e6:.4g} um",
        f">= {low.rms * 1e6:.4g} um, the lowest RMS variation {who} reached at "
        f"{problem.depth * 1e6:.4g} um mean depth within the limits ({low.label}, "
        f"{low.time:.4g} s)",
    )  # fmt: skip


def _grid_motions(
    problem: CycleProblem, profile: ProfileName, times: Array, max_passes: int
) -> list[Motion]:
    """Motions whose sanding times are ``times`` (s), for every pass count and ramp."""
    A, lim = problem.amplitude, problem.limits
    out: list[Motion] = []
    for passes in range(1, max_passes + 1):
        if profile == "sinusoid":
            if passes % 2:
                continue
            # the fastest sinusoid the robot follows, then the grid's slower ones
            w = min(lim.max_speed / A, math.sqrt(lim.max_acceleration / A))
            out.append(Motion("sinusoid", passes, A * w, A * w * w))
            for t in times:
                mo = Motion.sinusoid(A, 2.0 * float(t) / passes, passes // 2)
                if not _motion_reason(problem, mo) and mo.speed < out[-1].speed:
                    out.append(mo)
            continue
        for share in (1.0, 0.25):  # the robot's whole acceleration, and a gentler ramp
            a = lim.max_acceleration * share
            fastest = Motion("trapezoidal", passes, lim.max_speed, a)
            out.append(fastest)
            for t in times:
                v = _cruise_for(2.0 * A, float(t) / passes, a)
                if v is not None and v < fastest.speed:
                    out.append(Motion("trapezoidal", passes, v, a))
    return out


def _cruise_for(distance: float, stroke_time: float, a: float) -> float | None:
    """Cruise speed (m/s) of a trapezoidal stroke of ``distance`` (m) taking ``stroke_time``
    (s) with ramps of ``a`` (m/s^2); None if even a triangle is slower."""
    # distance / v + v / a = T, the root with v^2 / a <= distance (the slower one)
    disc = stroke_time * stroke_time - 4.0 * distance / a
    if disc < 0.0:
        return None
    return 0.5 * a * (stroke_time - math.sqrt(disc))


def cycle_time(
    problem: CycleProblem,
    *,
    strategies: Sequence[StrategyName] = STRATEGIES,
    profiles: Sequence[ProfileName] = PROFILES,
    max_passes: int = 8,
    times: int = 12,
    span: float = 8.0,
    refine: int = 6,
    progress: ProgressCallback | None = None,
) -> CycleTimeResult:
    """The fastest settings of each strategy to the problem's depth and tolerance.

    Parameters
    ----------
    problem : CycleProblem
    strategies : sequence of {"depth-control", "constant-force"}
    profiles : sequence of {"sinusoid", "trapezoidal"}
    max_passes : int
        Most passes searched.
    times : int
        Sanding times of the grid, log-spaced from half the time constant force at the
        maximum force needs on a sinusoid to ``span`` times that; each pass count and ramp
        also runs at the robot's fastest.
    span : float
        Ratio of the longest to the shortest sanding time of the grid.
    refine : int
        Bisections of the sanding time between the fastest grid setting within the
        tolerance and the next faster one of the same pass count and ramp (0: none).
    progress : callable, optional
        Called as ``progress(done, total)`` after each setting evaluated.

    Returns
    -------
    CycleTimeResult

    Raises
    ------
    InvalidParameterError
        If no strategy reaches the tolerance; the message says the lowest RMS variation
        reached within the limits. If the depth needs trajectories of more than a million
        samples (2.8 h of sanding at 100 Hz), before any is simulated.

    Notes
    -----
    Every setting is one motion, its strategy's parameter solved for the target mean depth
    (:func:`evaluate`). The sanding time is varied on a log-spaced grid; for each motion of
    the grid the fastest setting within the tolerance is refined by bisecting the time
    towards the next faster grid point, the other variables held. The front is taken over
    the grid and the refinements together.

    Examples
    --------
    >>> from teleosand.files.scenario import load_builtin
    >>> pb = CycleProblem.from_scenario(load_builtin("table41-flat-force"), depth=30e-6,
    ...                                 tolerance=6e-6, grid=2e-3, sample_rate=50.0)
    >>> r = cycle_time(pb, strategies=("constant-force",), profiles=("sinusoid",),
    ...                max_passes=2, times=4, refine=0)
    >>> best = r.fastest("constant-force")
    >>> best.feasible, best.rms <= 6e-6, best.force_max <= 60.0
    (True, True, True)
    """
    if isinstance(max_passes, bool) or not isinstance(max_passes, int) or max_passes < 1:
        raise FieldError("max_passes", max_passes, "a whole number >= 1")
    if isinstance(times, bool) or not isinstance(times, int) or times < 2:
        raise FieldError("times", times, "a whole number >= 2")
    span = at_least("span", span, "", 1.0, strict=True)
    for s in strategies:
        if s not in STRATEGIES:
            raise FieldError("strategies", s, f"one of {', '.join(STRATEGIES)}")
    for pr in profiles:
        if pr not in PROFILES:
            raise FieldError("profiles", pr, f"one of {', '.join(PROFILES)}")
    if tuple(profiles) == ("sinusoid",) and max_passes < 2:
        raise FieldError("max_passes", max_passes, ">= 2 for a sinusoid (two passes a period)")

    # a trapezoidal profile spends less time beyond the region than a sinusoid: start lower
    shortest = 0.5 * _shortest_time(problem)
    grid_times = shortest * np.geomspace(1.0, span, times)
    if grid_times[-1] * problem.sample_rate > _MAX_SAMPLES:
        raise InvalidParameterError(
            "depth",
            f"{problem.depth * 1e6:.4g} um",
            f"a depth the search reaches in at most {_MAX_SAMPLES:.0e} samples a trajectory "
            f"({_MAX_SAMPLES / problem.sample_rate / 3600.0:.3g} h of sanding at "
            f"{problem.sample_rate:g} Hz): {problem.limits.max_force:g} N of constant force "
            f"takes {2.0 * shortest / 3600.0:.3g} h to it, and the search runs {span:g} times "
            "that",
        )
    plan = [
        (s, mo)
        for pr in profiles
        for mo in _grid_motions(problem, pr, grid_times, max_passes)
        for s in strategies
    ]
    total = len(plan) + max(refine, 0) * len(strategies) * len(profiles)
    done = 0
    evaluations: list[Evaluation] = []
    for s, mo in plan:
        evaluations.append(evaluate(problem, s, mo))
        done += 1
        if progress is not None:
            progress(done, total)
    for s in strategies:
        for pr in profiles:
            for e in _refined(problem, evaluations, s, pr, refine):
                evaluations.append(e)
                done += 1
                if progress is not None:
                    progress(min(done, total), total)
    if progress is not None:
        progress(total, total)
    fronts = {s: pareto_front([e for e in evaluations if e.strategy == s]) for s in strategies}
    best: dict[StrategyName, Evaluation | None] = {}
    for s in strategies:
        ok = [e for e in evaluations if e.strategy == s and e.within(problem.tolerance)]
        best[s] = min(ok, key=lambda e: (e.time, e.rms)) if ok else None
    if all(b is None for b in best.values()):
        every = pareto_front(evaluations)
        raise _tolerance_error(problem, every, " or ".join(strategies))
    return CycleTimeResult(problem, tuple(evaluations), fronts, best)


def _shortest_time(problem: CycleProblem) -> float:
    """Sanding time (s) at which constant force at the maximum force gives the depth:
    depth grows in proportion to the time at a force, so one run of a sinusoid says it.

    Where the maximum force compresses the pad beyond its model, the largest force of the
    halvings of it that does not stands for it (the pad, not the unit, then limits)."""
    A, lim = problem.amplitude, problem.limits
    period = max(
        2.0 * math.pi * A / lim.max_speed, 2.0 * math.pi * math.sqrt(A / lim.max_acceleration)
    )
    motion = Motion.sinusoid(A, period, 1)
    force = lim.max_force
    for _ in range(30):
        try:
            result = _run(problem, "constant-force", force, motion)
        except ModelValidityError:
            force *= 0.5
            continue
        mean = _quality(result, problem)[0]
        return max(period * problem.depth / mean, 0.5 * period)
    raise InvalidParameterError(
        "limits.max_force", lim.max_force, "a force whose contact the pad model holds"
    )


def _refined(
    problem: CycleProblem,
    evaluations: Sequence[Evaluation],
    strategy: StrategyName,
    profile: ProfileName,
    steps: int,
) -> list[Evaluation]:
    """Bisections of the time towards the tolerance from the fastest grid setting within it."""
    if steps <= 0:
        return []
    mine = [e for e in evaluations if e.strategy == strategy and e.motion.profile == profile]
    ok = [e for e in mine if e.within(problem.tolerance)]
    if not ok:
        return []
    best = min(ok, key=lambda e: e.time)
    key = (best.motion.passes, best.motion.acceleration if profile == "trapezoidal" else 0.0)
    faster = [
        e
        for e in mine
        if e.time < best.time
        and (e.motion.passes, e.motion.acceleration if profile == "trapezoidal" else 0.0) == key
    ]
    out: list[Evaluation] = []
    if not faster:
        return out
    hi = best
    lo_time = max(e.time for e in faster)
    hi_time = best.time
    for _ in range(steps):
        t = 0.5 * (lo_time + hi_time)
        mo = _motion_for_time(problem, best.motion, t)
        if mo is None:
            lo_time = t
            continue
        e = evaluate(problem, strategy, mo, guess=hi.parameter)
        out.append(e)
        if e.within(problem.tolerance):
            hi, hi_time = e, t
        else:
            lo_time = t
    return out


def _motion_for_time(problem: CycleProblem, like: Motion, time: float) -> Motion | None:
    """``like`` with its speed changed so that the sanding time is ``time`` (s)."""
    A = problem.amplitude
    if like.profile == "sinusoid":
        mo = Motion.sinusoid(A, 2.0 * time / like.passes, like.passes // 2)
    else:
        v = _cruise_for(2.0 * A, time / like.passes, like.acceleration)
        if v is None:
            return None
        mo = Motion("trapezoidal", like.passes, v, like.acceleration)
    return None if _motion_reason(problem, mo) else mo


@dataclass(frozen=True, slots=True)
class RatioRow:
    """At one RMS variation: each strategy's fastest time to it and their ratio.

    Attributes
    ----------
    rms : float
        The RMS variation, m.
    depth_control, constant_force : float
        Fastest time within ``rms`` on each strategy's front, s; NaN where it reaches none.
    ratio : float
        ``depth_control / constant_force``; NaN unless both reach it.
    """

    rms: float
    depth_control: float
    constant_force: float

    @property
    def ratio(self) -> float:
        return self.depth_control / self.constant_force


def _fastest_within(front: Sequence[Evaluation], rms: float) -> float:
    ok = [e.time for e in front if e.rms <= rms]
    return min(ok) if ok else math.nan


def ratio_rows(
    result: CycleTimeResult,
    levels: Sequence[float] | None = None,
    *,
    profile: ProfileName | None = None,
) -> list[RatioRow]:
    """The ratio of the strategies' times at equal RMS variation, at ``levels`` (m).

    By default the levels are the tolerance and the RMS of up to eight points of the
    constant-force front, its fastest and its evenest included: at each, the fastest depth
    control as even or better against it. ``profile``
    keeps the settings of one speed profile only (both by default).
    """
    if profile is None:
        dc = result.fronts.get("depth-control", ())
        cf = result.fronts.get("constant-force", ())
    else:
        dc, cf = (result.front(s, profile) for s in STRATEGIES)
    if levels is None:
        # the constant-force front at most 8 times, evenly, its ends kept
        picks = np.unique(np.linspace(0, len(cf) - 1, min(len(cf), 8)).round().astype(int))
        rms = {cf[int(i)].rms for i in picks} if cf else set()
        levels = sorted({result.problem.tolerance} | rms, reverse=True)
    rows: list[RatioRow] = []
    for r in levels:
        row = RatioRow(float(r), _fastest_within(dc, r), _fastest_within(cf, r))
        if rows and all(
            a == b or math.isclose(a, b, rel_tol=1e-3)
            for a, b in (
                (rows[-1].depth_control, row.depth_control),
                (rows[-1].constant_force, row.constant_force),
            )
        ):
            continue  # the same two times as the row before
        rows.append(row)
    return rows


def table_text(result: CycleTimeResult) -> str:
    """The fastest setting of each strategy and the time ratio at equal RMS, as text: over
    every speed profile searched, then for each profile alone."""
    p = result.problem
    lines = [
        f"{p.name or 'problem'}: mean depth {p.depth * 1e6:.4g} um over {p.region}, "
        f"RMS variation (about the mean) <= {p.tolerance * 1e6:.4g} um",
        f"limits: {p.limits.label}; grid {p.grid * 1e3:g} mm, {p.sample_rate:g} Hz, "
        f"{len(result.evaluations)} settings evaluated",
        "",
    ]
    for s, best in result.best.items():
        if best is None:
            front = result.fronts.get(s, ())
            low = min((e.rms for e in front), default=math.nan)
            lines.append(f"{s:<15} none within the tolerance (lowest RMS {low * 1e6:.3g} um)")
            continue
        lines.append(
            f"{s:<15} {best.time:7.3f} s  RMS {best.rms * 1e6:6.3f} um "
            f"({100 * best.rms_normalised:.2f} % of max)  mean {best.mean_depth * 1e6:.3f} um  "
            f"force {best.force_min:.1f}-{best.force_max:.1f} N"
        )
        lines.append(f"{'':<15} {best.label}")
    if "depth-control" in result.fronts and "constant-force" in result.fronts:
        searched = sorted({e.motion.profile for e in result.evaluations})
        groups: list[ProfileName | None] = [None] if len(searched) < 2 else [None, *searched]
        for group in groups:
            lines += [
                "",
                f"time at equal RMS variation, {group or 'every profile'}: depth control / "
                "constant force",
                f"{'RMS <= (um)':>12}{'depth ctl (s)':>15}{'const F (s)':>13}{'ratio':>8}",
            ]
            for row in ratio_rows(result, profile=group):
                lines.append(
                    f"{row.rms * 1e6:12.3f}{_fmt(row.depth_control, 15)}"
                    f"{_fmt(row.constant_force, 13)}{_fmt(row.ratio, 8)}"
                )
    return "\n".join(lines)


def _fmt(x: float, width: int) -> str:
    return f"{'-':>{width}}" if not math.isfinite(x) else f"{x:{width}.3f}"


@dataclass(frozen=True, slots=True)
class ResolutionCheck:
    """One setting at the study's resolution and at a fine one.

    Attributes
    ----------
    evaluation : Evaluation
        The setting, as the study evaluated it.
    grid, sample_rate : float
        The fine resolution, m and Hz.
    rms, mean_depth : float
        The setting's RMS variation and mean depth at the fine resolution, m (the same
        parameter, not solved again).
    """

    evaluation: Evaluation
    grid: float
    sample_rate: float
    rms: float
    mean_depth: float

    @property
    def rms_change(self) -> float:
        """Relative change of the RMS variation from the study's resolution to the fine one."""
        return self.rms / self.evaluation.rms - 1.0

    @property
    def depth_change(self) -> float:
        """Relative change of the mean depth from the study's resolution to the fine one."""
        return self.mean_depth / self.evaluation.mean_depth - 1.0


def resolution_check(
    problem: CycleProblem,
    evaluation: Evaluation,
    *,
    grid: float = 0.25e-3,
    sample_rate: float = 1000.0,
) -> ResolutionCheck:
    """Re-run a feasible setting at ``grid`` (m) and ``sample_rate`` (Hz): the coarse
    study's error on it.

    Examples
    --------
    >>> from teleosand.files.scenario import load_builtin
    >>> pb = CycleProblem.from_scenario(load_builtin("table41-flat-force"),
    ...                                 depth=20e-6, tolerance=5e-6)
    >>> e = evaluate(pb, "constant-force", Motion.sinusoid(pb.amplitude, 4.0, 1))
    >>> c = resolution_check(pb, e, grid=0.5e-3, sample_rate=400.0)
    >>> abs(c.rms_change) < 0.02, abs(c.depth_change) < 1e-3
    (True, True)
    """
    if not evaluation.feasible:
        raise FieldError("evaluation", evaluation.reason, "a feasible setting")
    r = _run(
        problem, evaluation.strategy, evaluation.parameter, evaluation.motion,
        grid=positive("grid", grid, "m"), sample_rate=positive("sample_rate", sample_rate, "Hz"),
    )  # fmt: skip
    mean, rms, _ = _quality(r, problem)
    return ResolutionCheck(evaluation, grid, sample_rate, rms, mean)


def plot_front(result: CycleTimeResult, path: str | Path) -> Path:
    """Write the figure of time against RMS variation, both strategies, to ``path`` (PNG).

    Every feasible setting is a faint dot, each front a line; the tolerance is a dashed
    line and each strategy's fastest setting within it a large marker. Needs the
    ``[plots]`` extra (matplotlib).
    """
    with optional_imports("plots"):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

    colours = {"depth-control": "tab:blue", "constant-force": "tab:orange"}
    names = {"depth-control": "depth control", "constant-force": "constant force"}
    styles = {"sinusoid": "-", "trapezoidal": "--"}
    markers, sizes = (
        {"depth-control": "*", "constant-force": "D"},
        {"depth-control": 16, "constant-force": 8},
    )
    p = result.problem
    fig = Figure(figsize=(10.0, 5.0))
    ax = fig.add_subplot()
    profiles = sorted({e.motion.profile for e in result.evaluations})
    for s in result.fronts:
        c = colours[s]
        pts = [e for e in result.evaluations if e.strategy == s and e.feasible]
        ax.scatter(
            [e.rms * 1e6 for e in pts], [e.time for e in pts], s=9, color=c, alpha=0.25,
            linewidths=0,
        )  # fmt: skip
        for pr in profiles:
            front = result.front(s, pr)
            if not front:
                continue
            # each front as the fastest time to every RMS: a staircase down to the right
            xs = [e.rms * 1e6 for e in front]
            ys = [e.time for e in front]
            ax.step(
                xs, ys, where="pre", color=c, linestyle=styles[pr],
                label=f"{names[s]}, {pr}",
            )  # fmt: skip
        best = result.best.get(s)
        if best is not None:
            ax.plot(
                best.rms * 1e6, best.time, marker=markers[s], markersize=sizes[s], color=c,
                markeredgecolor="black", linestyle="none",
                label=f"{names[s]}: fastest within tolerance, {best.time:.2f} s",
            )  # fmt: skip
    ax.axvline(p.tolerance * 1e6, color="0.3", linestyle="--", linewidth=1.0,
               label=f"tolerance {p.tolerance * 1e6:.3g} um")  # fmt: skip
    ax.set_xlabel("RMS variation about the mean depth over the region (um)")
    ax.set_ylabel("sanding time (s)")
    ax.set_title(f"{p.name or 'cycle time'}: {p.depth * 1e6:.3g} um mean depth", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(out, dpi=120)
    return out
