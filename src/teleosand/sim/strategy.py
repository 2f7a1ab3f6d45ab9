"""Strategies that choose the contact force at every sample of a trajectory.

A strategy sees what a controller on the robot would see at each sample - travel speed, the
principal curvatures under the pad and the heading of travel against them - and returns the
force command (N). None of them looks at the removal so far, so the simulator evaluates a
whole trajectory at once.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ..checks import at_least, positive
from ..errors import FieldError
from ..removal import (
    Edge,
    Preston,
    RectangularPad,
    Sander,
    SpeedModel,
    Tool,
    ToolLaw,
    WidthModel,
    contact_for_offset,
    force_for_depth,
    force_for_depth_at_edge,
)
from ..removal.tool_contact import force_for_mean_rate, pad_geometry

__all__ = [
    "Clipped",
    "ConstantForce",
    "ConstantRemovalRate",
    "DepthControl",
    "GivenForces",
    "Strategy",
    "ToolState",
    "angle_groups",
]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ToolState:
    """What the controller knows at each sample.

    Attributes
    ----------
    speed : ndarray
        Travel speed of the pad over the part, m/s.
    k1, k2 : ndarray
        Principal curvatures under the pad centre, 1/m.
    heading : ndarray
        Angle between the direction of travel and the ``k2`` principal direction, rad: for
        the round orbital sander in [0, pi/2] (its removal is the same travelling either way
        along a line); for any other tool the true angle from the k2 direction to the
        travel, in [-pi, pi).
    edge_distance : ndarray or None
        Signed distance from the pad centre to the nearer end of the part, m (positive on the
        part); None where no sample's pad reaches over an end.
    edge_angle : ndarray or None
        Angle from the ``k2`` principal direction to that end's outward normal, rad, in the
        frame in which ``heading`` is folded into [0, pi/2].
    pad_angle : ndarray or None
        For a tool other than the round orbital sander: the angle from the travel to the
        pad's length axis, rad (the law's ``angle``, from the pad's orientation on the part);
        None for the sander.
    """

    speed: Array
    k1: Array
    k2: Array
    heading: Array
    edge_distance: Array | None = None
    edge_angle: Array | None = None
    pad_angle: Array | None = None


class Strategy(ABC):
    """Chooses the force command (N) at every sample."""

    @abstractmethod
    def forces(
        self,
        state: ToolState,
        *,
        sander: Sander | None,
        preston: Preston,
        speed_model: SpeedModel | None,
        tool: Tool | None = None,
    ) -> Array:
        """Force commands, N, one per sample of ``state``.

        The simulator passes either the round orbital ``sander`` and its ``speed_model``
        (``tool`` None) or any other ``tool`` (``sander`` and ``speed_model`` None; the law
        is then :class:`~teleosand.removal.ToolLaw`, asked with each sample's
        ``state.pad_angle``).
        """

    @property
    @abstractmethod
    def label(self) -> str:
        """A short description for tables and figure titles."""


@dataclass(frozen=True, slots=True)
class ConstantForce(Strategy):
    """The same force throughout, N (the thesis's "force control").

    Examples
    --------
    >>> ConstantForce(18.5).label
    'constant force 18.5 N'
    """

    force: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", at_least("strategy.force", self.force, "N"))

    @property
    def label(self) -> str:
        return f"constant force {self.force:g} N"

    def forces(
        self,
        state: ToolState,
        *,
        sander: Sander | None,
        preston: Preston,
        speed_model: SpeedModel | None,
        tool: Tool | None = None,
    ) -> Array:
        return np.full(state.speed.shape, self.force)


@dataclass(frozen=True, slots=True)
class GivenForces(Strategy):
    """Forces known beforehand, one per sample: a teleoperation run's, a controller's.

    The simulator then maps the removal of forces that something else chose - the force on
    the part that a run recorded, the commands of a controller over one frame.

    Parameters
    ----------
    force : ndarray
        Force on the part at every sample of the trajectory, N.
    name : str
        Where the forces came from, for labels.

    Examples
    --------
    >>> s = ToolState(*(np.zeros(3) for _ in range(4)))
    >>> GivenForces(np.array([0.0, 10.0, 20.0])).forces(s, sander=None, preston=None,
    ...                                                 speed_model=None).tolist()
    [0.0, 10.0, 20.0]
    """

    force: Array
    name: str = "given forces"

    @property
    def label(self) -> str:
        return self.name

    def forces(
        self,
        state: ToolState,
        *,
        sander: Sander | None,
        preston: Preston,
        speed_model: SpeedModel | None,
        tool: Tool | None = None,
    ) -> Array:
        if state.speed.shape != np.shape(self.force):
            raise FieldError(
                "strategy.force",
                f"{np.size(self.force)} forces",
                f"one force for each of the {state.speed.size} samples",
            )
        return self.force


@dataclass(frozen=True, slots=True)
class Clipped(Strategy):
    """Another strategy's commands, clipped to the force unit's maximum force.

    Parameters
    ----------
    inner : Strategy
        The strategy whose commands are clipped.
    max_force : float
        Largest force the unit applies, N.

    Examples
    --------
    >>> Clipped(DepthControl(20e-6), 60.0).label
    'depth control 20 um, at most 60 N'
    """

    inner: Strategy
    max_force: float

    def __post_init__(self) -> None:
        if not isinstance(self.inner, Strategy):
            raise FieldError("strategy", repr(self.inner), "a teleosand.sim.Strategy")
        object.__setattr__(self, "max_force", positive("max_force", self.max_force, "N"))

    @property
    def label(self) -> str:
        return f"{self.inner.label}, at most {self.max_force:g} N"

    def forces(
        self,
        state: ToolState,
        *,
        sander: Sander | None,
        preston: Preston,
        speed_model: SpeedModel | None,
        tool: Tool | None = None,
    ) -> Array:
        f = self.inner.forces(
            state, sander=sander, preston=preston, speed_model=speed_model, tool=tool
        )
        return np.minimum(np.asarray(f, dtype=np.float64), self.max_force)


@dataclass(frozen=True, slots=True)
class DepthControl(Strategy):
    """The force that removes ``depth`` on average in one pass: the law at every sample.

    Parameters
    ----------
    depth : float
        Target average depth h-bar, m.
    width : {"exact", "thesis"}
        Removal-width model of :func:`~teleosand.removal.force_for_depth`.

    Notes
    -----
    The law's speed model is the simulator's, so the depth promised and the depth
    simulated use the same abrasive speed. At zero travel speed the law asks for zero force
    (the turning points of a sinusoid). Where the pad hangs over an end of the part the
    force is that of the law for the cut contact
    (:func:`~teleosand.removal.force_for_depth_at_edge`, exact width only).
    """

    depth: float
    width: WidthModel = "exact"

    def __post_init__(self) -> None:
        object.__setattr__(self, "depth", at_least("strategy.depth", self.depth, "m"))
        if self.width not in ("exact", "thesis"):
            raise FieldError("strategy.width", self.width, "'exact' or 'thesis'")

    @property
    def label(self) -> str:
        suffix = ", thesis width" if self.width == "thesis" else ""
        return f"depth control {self.depth * 1e6:g} um{suffix}"

    def forces(
        self,
        state: ToolState,
        *,
        sander: Sander | None,
        preston: Preston,
        speed_model: SpeedModel | None,
        tool: Tool | None = None,
    ) -> Array:
        if tool is not None:
            return _tool_forces(state, tool, preston, self.depth, self.width)
        assert sander is not None
        assert speed_model is not None
        r = force_for_depth(
            self.depth,
            state.speed,
            state.k1,
            state.k2,
            state.heading,
            sander=sander,
            preston=preston,
            speed_model=speed_model,
            width=self.width,
            beyond_model="flag",  # the simulator refuses it, naming the sample
        )
        force = np.array(r.force, dtype=np.float64)
        if state.edge_distance is None or state.edge_angle is None:
            return force
        over = state.edge_distance < sander.pad_radius
        if over.any() and self.width != "exact":
            raise FieldError(
                "strategy.width", self.width, "'exact' where the pad hangs over an end"
            )
        for i in zip(*np.nonzero(over), strict=True):
            force[i] = force_for_depth_at_edge(
                self.depth,
                float(state.speed[i]),
                float(state.k1[i]),
                float(state.k2[i]),
                float(state.heading[i]),
                Edge(float(state.edge_distance[i]), float(state.edge_angle[i])),
                sander=sander,
                preston=preston,
                speed_model=speed_model,
                beyond_model="flag",
            ).force
        return force


@dataclass(frozen=True, slots=True)
class ConstantRemovalRate(Strategy):
    """Constant volumetric removal rate per unit contact area (thesis sec. 8.2.7).

    The force is chosen so that ``k_p * v * force / area = rate``: the mean contact pressure
    is held at ``rate / (k_p v)``, whatever the curvature does to the contact area. On a
    flat part (or any part of constant curvature) this is a constant force; unlike depth
    control it ignores the travel speed. With any other tool the removal rate is that of the
    abrasive's own speed over the contact, ``k_p * integral(p v) / area = rate``
    (:func:`~teleosand.removal.tool_contact.force_for_mean_rate`): for a belt the speed
    ``|v_b b + v_l t|`` depends on the travel, so the force does too.

    Parameters
    ----------
    rate : float
        Removal rate per unit area, m/s (depth per second under the contact, on average).

    Examples
    --------
    >>> from teleosand.removal import OrbitSpeed, Preston, Sander
    >>> pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    >>> s = ToolState(*(np.array([v]) for v in (0.1, 2.0, 1.33, 1.5708)))
    >>> f = ConstantRemovalRate(30e-6).forces(
    ...     s, sander=pad, preston=Preston(1.362e-9), speed_model=OrbitSpeed())
    >>> round(float(f[0]), 3)  # unconstrained: mean pressure s d / 2
    18.501
    """

    rate: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "rate", positive("strategy.rate", self.rate, "m/s"))

    @property
    def label(self) -> str:
        return f"removal rate {self.rate * 1e6:g} um/s per area"

    def forces(
        self,
        state: ToolState,
        *,
        sander: Sander | None,
        preston: Preston,
        speed_model: SpeedModel | None,
        tool: Tool | None = None,
    ) -> Array:
        if tool is not None:
            return _tool_rate_forces(state, tool, preston, self.rate)
        assert sander is not None
        assert speed_model is not None
        v = np.broadcast_to(
            np.asarray(speed_model.mean_speed(sander, state.speed), dtype=np.float64),
            state.speed.shape,
        )
        pressure = self.rate / (preston.coefficient * v)
        out = np.empty(state.speed.shape)
        cache: dict[tuple[float, float, float], float] = {}
        for i in np.ndindex(out.shape):
            key = (float(pressure[i]), float(state.k1[i]), float(state.k2[i]))
            if key not in cache:
                cache[key] = _force_for_mean_pressure(*key, sander=sander)
            out[i] = cache[key]
        return out


def _force_for_mean_pressure(pressure: float, k1: float, k2: float, *, sander: Sander) -> float:
    """Force (N) whose contact has mean pressure ``pressure`` (Pa): force / area."""

    def excess(d: float) -> float:
        c = contact_for_offset(d, k1, k2, sander=sander)
        return c.force / c.area - pressure if c.area > 0.0 else -pressure

    R, s = sander.pad_radius, sander.stiffness
    lo = min(0.0, k2) * R * R / 2.0  # contact begins; the mean pressure grows from 0
    step = max(2.0 * pressure / s, 1e-9)  # the unconstrained case: mean pressure s d / 2
    hi = lo + step
    while excess(hi) < 0.0:
        hi += step
        step *= 2.0
    d = brentq(excess, lo, hi, xtol=1e-15, rtol=1e-13)
    return contact_for_offset(d, k1, k2, sander=sander).force


def _tool_forces(
    state: ToolState, tool: Tool, preston: Preston, depth: float, width: WidthModel
) -> Array:
    """Depth control with any tool: :class:`~teleosand.removal.ToolLaw` at every sample,
    asked with the sample's own angle between travel and pad (samples grouped by it)."""
    if state.pad_angle is None:
        raise FieldError("state.pad_angle", None, "each sample's angle to the pad, rad")
    force = np.empty(state.speed.shape)
    for law_tool, group in angle_groups(state.pad_angle, tool):
        law = ToolLaw(law_tool, preston, width=width, beyond_model="flag")
        r = law.force_for_depth(
            depth, state.speed[group], state.k1[group], state.k2[group], state.heading[group]
        )
        force[group] = r.force
    return force


def angle_groups(alpha: Array, tool: Tool) -> list[tuple[Tool, NDArray[np.bool_]]]:
    """The samples grouped by their angle to the travel, each with the law's tool for it
    (the rectangular pad at that angle); a round pad's law does not depend on it."""
    if not isinstance(tool.shape, RectangularPad):
        return [(tool, np.ones(alpha.shape, dtype=bool))]
    return [
        (replace(tool, shape=replace(tool.shape, angle=float(a))), alpha == a)
        for a in np.unique(alpha)
    ]


def _tool_rate_forces(state: ToolState, tool: Tool, preston: Preston, rate: float) -> Array:
    """A constant removal rate per unit contact area with any tool, sample by sample."""
    if state.pad_angle is None:
        raise FieldError("state.pad_angle", None, "each sample's angle to the pad, rad")
    pad = pad_geometry(tool)
    factor = np.empty(state.speed.shape)
    for law_tool, group in angle_groups(state.pad_angle, tool):
        factor[group] = ToolLaw(law_tool, preston).speed_factor(state.speed[group])
    target = rate / (preston.coefficient * factor)
    beta = state.heading + state.pad_angle
    out = np.empty(state.speed.shape)
    cache: dict[tuple[float, float, float, float], float] = {}
    for i in np.ndindex(out.shape):
        key = (float(target[i]), float(state.k1[i]), float(state.k2[i]), float(beta[i]))
        if key not in cache:
            cache[key] = force_for_mean_rate(*key, pad)
        out[i] = cache[key]
    return out
