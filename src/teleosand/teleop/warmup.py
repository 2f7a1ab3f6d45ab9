"""Compile what a closed loop runs before it runs: the removal law's and simulator's kernels.

The removal law and the simulator are numba kernels, compiled (or loaded from their cache) at
their first call. Done inside a running loop, that first call is one tick late by as much as
several seconds (the first contact of an operator's first trial, the first pull of the
trigger on a robot). :func:`warm_up` runs a controller through every contact case and mode on
throwaway inputs; :func:`warm_up_station` runs a virtual sanding station, removal included,
over its part. The ROS nodes and the virtual environment's server call them before they
take inputs.
"""

from __future__ import annotations

import time
from dataclasses import replace

from ..control import ControlInputs, ControllerConfig, Mode, TeleopController
from ..parts import Part
from .operators import DeviceInput
from .run import part_curvature
from .station import SandingStation

__all__ = ["warm_up", "warm_up_station"]


def warm_up(config: ControllerConfig, part: Part) -> float:
    """Run a controller on throwaway inputs once per contact case and mode; the time it
    took, s.

    Parameters
    ----------
    config : ControllerConfig
        The configuration of the controller the loop will run.
    part : Part
        The part, whose curvature at its centre and near its ends gives the contact cases.

    Returns
    -------
    float
        Wall-clock time of the warm-up, s.
    """
    t0 = time.perf_counter()
    ctl = TeleopController(config)
    points = [(0.0, 0.0), (-0.4 * part.length, 0.0), (0.4 * part.length, 0.0)]
    curvatures = [part_curvature(part)(x, y) for x, y in points]
    cases = [(0.0, 0.0, (0.0, 1.0))] + [(c.k1, c.k2, c.k2_direction) for c in curvatures]
    t = 0.0
    for k1, k2, direction in cases:
        for velocity in ((0.1, 0.0), (0.07, 0.07), (0.0, 0.1)):
            for mode in (Mode.DEPTH, Mode.FORCE):
                t += 1e-3
                # moments and a tilt, read where the configuration asks for the tilted law
                u = ControlInputs(velocity, k1, k2, direction, 1.0, mode, t)
                ctl.step(t, replace(u, moments=(0.01, 0.0), tilt=(0.001, 0.0)))
    return time.perf_counter() - t0


def warm_up_station(station: SandingStation, frames: int = 30) -> float:
    """Step a throwaway station with the trigger pulled: to one end of its travel, standing,
    to the other end, at half trigger, then lifted; the time it took, s.

    Every frame that presses runs the controller and accumulates removal, so the kernels of
    the station's contact cases and of the simulator are compiled (or loaded) here. The
    station's controller also meets each contact case of its part first through
    :func:`warm_up`.

    Parameters
    ----------
    station : SandingStation
        A station built as the trials' are; it is used up.
    frames : int
        Frames of standing, of half trigger and of lifting; the moves last until the
        travel's end.

    Returns
    -------
    float
        Wall-clock time of the warm-up, s.
    """
    t0 = time.perf_counter()
    warm_up(station.controller.config, station.part)
    lo, hi = station.travel
    for stick, trigger, end in ((1.0, 1.0, hi), (0.0, 1.0, None), (-1.0, 1.0, lo)):
        n = 0
        while n < frames if end is None else abs(station.position - end) > 1e-9:
            station.step(DeviceInput(stick, None, trigger, station.t))
            n += 1
            if n > 100_000:  # a station that cannot reach its end is not warmed further
                break
    for stick, trigger in ((0.5, 0.5), (0.0, 0.0)):
        for _ in range(frames):
            station.step(DeviceInput(stick, None, trigger, station.t))
    return time.perf_counter() - t0
