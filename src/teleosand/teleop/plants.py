"""The simulated hardware's non-idealities, and the devices built from them."""

from __future__ import annotations

from dataclasses import dataclass

from ..devices.simulated import SimClock, SimForceUnit, SimRobot

__all__ = ["PLANTS", "Plant", "PlantDevices"]


@dataclass(frozen=True, slots=True)
class PlantDevices:
    """The simulated robot and force unit of a :class:`Plant`, on one clock."""

    robot: SimRobot
    force_unit: SimForceUnit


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

    def devices(
        self,
        clock: SimClock,
        *,
        start: tuple[float, float] = (0.0, 0.0),
        max_speed: float = SimRobot.MAX_SPEED,
        max_acceleration: float = SimRobot.MAX_ACCELERATION,
    ) -> PlantDevices:
        """The simulated robot and force unit with these non-idealities, on ``clock``.

        Parameters
        ----------
        clock : SimClock
            The simulated time both devices integrate up to.
        start : tuple of float
            The tool's initial position, m.
        max_speed, max_acceleration : float
            The robot's limits, m/s and m/s^2.

        Notes
        -----
        The robot's noise is drawn with ``seed`` and the force unit's with ``seed + 1``, so
        that the two are independent and every run with the same plant is the same.

        Examples
        --------
        >>> d = PLANTS["full"].devices(SimClock())
        >>> d.robot.delay, d.force_unit.min_force
        (0.25, 2.0)
        """
        robot = SimRobot(
            clock,
            delay=self.delay,
            max_speed=max_speed,
            max_acceleration=max_acceleration,
            start=start,
            velocity_noise=self.velocity_noise,
            seed=self.seed,
        )
        unit = SimForceUnit(
            clock,
            bandwidth=self.force_bandwidth,
            min_force=self.min_force,
            noise=self.force_noise,
            seed=self.seed + 1,
        )
        return PlantDevices(robot, unit)


#: Plants of the closed-loop study: each non-ideality alone, then all of them.
PLANTS: dict[str, Plant] = {
    "ideal": Plant(None, 0.0, name="ideal"),
    "lag": Plant(6.0, 0.0, name="6 Hz lag"),
    "delay": Plant(None, 0.25, name="250 ms delay"),
    "lag+delay": Plant(6.0, 0.25, name="6 Hz lag + 250 ms delay"),
    "full": Plant(6.0, 0.25, 2.0, 0.2, 5e-4, name="lag + delay + 2 N min + noise"),
}
