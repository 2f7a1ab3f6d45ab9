"""Non-idealities between the force command and the force on the part.

The thesis's experiments departed from its simulations where the hardware could not follow
the command: the force unit lags and cannot hold a small force (sec. 4.2.2), and the robot
follows the operator with a delay. :class:`Actuation` models the three, in this order:
command delay, first-order lag, minimum force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..checks import at_least, positive

__all__ = ["Actuation"]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Actuation:
    """How the force on the part departs from the command.

    Parameters
    ----------
    force_bandwidth : float or None
        -3 dB bandwidth of the force unit as a first-order lag, Hz (about 6 Hz on the
        thesis's unit); None for an ideal unit.
    command_delay : float
        Delay of the robot's motion behind the commands, s (about 250 ms). The force for
        the commanded state is applied at once, so the pad, which reaches that state
        ``command_delay`` later, carries the force meant for ``command_delay`` ahead of it.
    min_force : float
        Smallest force the unit holds while in contact, N; smaller forces are raised to it.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 1001)
    >>> f = Actuation(force_bandwidth=6.0).apply(t, np.where(t < 0.5, 0.0, 10.0))
    >>> round(float(f[527]), 2)  # 27 ms after the step, about one time constant: 63 %
    6.39
    """

    force_bandwidth: float | None = None
    command_delay: float = 0.0
    min_force: float = 0.0

    def __post_init__(self) -> None:
        if self.force_bandwidth is not None:
            object.__setattr__(
                self,
                "force_bandwidth",
                positive("actuation.force_bandwidth", self.force_bandwidth, "Hz"),
            )
        object.__setattr__(
            self, "command_delay", at_least("actuation.command_delay", self.command_delay, "s")
        )
        object.__setattr__(self, "min_force", at_least("actuation.min_force", self.min_force, "N"))

    @property
    def ideal(self) -> bool:
        """Whether the force equals the command."""
        return self.force_bandwidth is None and self.command_delay == 0.0 and self.min_force == 0.0

    @property
    def label(self) -> str:
        parts = []
        if self.force_bandwidth is not None:
            parts.append(f"{self.force_bandwidth:g} Hz lag")
        if self.command_delay:
            parts.append(f"{self.command_delay * 1e3:g} ms delay")
        if self.min_force:
            parts.append(f"min {self.min_force:g} N")
        return ", ".join(parts) or "ideal"

    def apply(self, t: Array, command: Array) -> Array:
        """Force on the part (N) at sample times ``t`` (s) for force ``command`` (N).

        Past the last sample the delayed command holds its last value. The lag is the exact
        response of ``tau f' + f = u`` to ``u`` held between samples, started at rest on the
        first value.
        """
        f = np.asarray(command, dtype=np.float64)
        if self.command_delay:
            f = np.interp(t + self.command_delay, t, f)
        if self.force_bandwidth is not None:
            tau = 1.0 / (2.0 * math.pi * self.force_bandwidth)
            gain = -np.expm1(-np.diff(t) / tau)
            out = np.empty_like(f)
            out[0] = f[0]
            for k in range(1, f.size):  # a short recursion; the grid work dominates
                out[k] = out[k - 1] + gain[k - 1] * (f[k - 1] - out[k - 1])
            f = out
        if self.min_force:
            f = np.maximum(f, self.min_force)
        return np.asarray(f)
