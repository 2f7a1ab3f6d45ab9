"""The simulated hardware's non-idealities, and the devices built from them."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Plant:
    """The simulated hardware's non-idealities.

    Parameters
    ----------
    force_bandwidth : float or None
        Force unit bandwidth, Hz; None for an ideal unit.
    delay : float
        Robot command delay, s.
    min_force : float
        Force unit's minimum force, N.
    force_noise : float
        Force ripple, N (standard deviation).
    velocity_noise : float
        Robot velocity measurement noise per axis, m/s (standard deviation).
    seed : int
    name : str
    """

    force_bandwidth: float | None = 6.0
    delay: float = 0.25
    min_force: float = 0.0
    force_noise: float = 0.0
    velocity_noise: float = 0.0
    seed: int = 0
    name: str = ""


#: Plants of the closed-loop study: each non-ideality alone, then all of them.
PLANTS: dict[str, Plant] = {
    "ideal": Plant(None, 0.0, name="ideal"),
    "lag": Plant(6.0, 0.0, name="6 Hz lag"),
    "delay": Plant(None, 0.25, name="250 ms delay"),
    "lag+delay": Plant(6.0, 0.25, name="6 Hz lag + 250 ms delay"),
    "full": Plant(6.0, 0.25, 2.0, 0.2, 5e-4, name="lag + delay + 2 N min + noise"),
}
