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
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParameterError, NonFiniteParameterError, ParameterOutOfRangeError
from ..extras import optional_imports

__all__ = [
    "DETECTOR_FORMAT",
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
