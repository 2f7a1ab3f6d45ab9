"""Trials of a part filled with fairing compound: the protocol's stations given an excess map."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pytest

import teleosand.experiments.session as session_module
from teleosand.control import Mode
from teleosand.experiments.protocol import Condition, Protocol
from teleosand.parts import ExcessMap
from teleosand.parts.filler import Patch, filled_excess
from teleosand.teleop.station import SandingStation

Holes = Callable[[ExcessMap], ExcessMap]


def filled_station(
    protocol: Protocol,
    condition: Condition,
    patches: Sequence[Patch],
    tolerance: float,
    *,
    mode: Mode | None = None,
    holes: Holes | None = None,
) -> SandingStation:
    """The station :func:`~teleosand.experiments.session.station_for` makes, with the excess
    map of ``patches`` on its grid (and ``holes`` made in it), in ``mode`` if given."""
    p = protocol
    spec = p.parts[condition.part]
    excess = filled_excess(spec.length, spec.width, patches, p.grid)
    if holes is not None:
        excess = holes(excess)
    return SandingStation(
        spec.build(),
        sander=p.sander,
        preston=p.preston,
        mode=condition.mode if mode is None else mode,
        targets=spec.targets,
        profile=p.operator,
        frame_rate=p.frame_rate,
        grid=p.grid,
        input_timeout=p.input_timeout,
        band=p.window_band,
        max_overhang=spec.max_overhang,
        excess=excess,
        tolerance=tolerance,
    )


def filled_stations(
    patches: Sequence[Patch],
    tolerance: float,
    *,
    mode: Mode | None = None,
    holes: Holes | None = None,
) -> Callable[[Protocol, Condition], SandingStation]:
    """A ``station_for`` whose stations are over parts filled with ``patches``."""

    def station_for(protocol: Protocol, condition: Condition) -> SandingStation:
        return filled_station(protocol, condition, patches, tolerance, mode=mode, holes=holes)

    return station_for


def fill_every_part(
    monkeypatch: pytest.MonkeyPatch,
    patches: Sequence[Patch],
    tolerance: float,
    *,
    mode: Mode | None = None,
    holes: Holes | None = None,
) -> None:
    """Every trial's station, in this process, over a part filled with ``patches``."""
    stations = filled_stations(patches, tolerance, mode=mode, holes=holes)
    monkeypatch.setattr(session_module, "station_for", stations)


def a_hole(x0: float, x1: float) -> Holes:
    """Make the excess unknown for ``x0 <= x <= x1`` (m), as a scan's hole."""

    def make(excess: ExcessMap) -> ExcessMap:
        h = excess.thickness.copy()
        h[:, (excess.x >= x0) & (excess.x <= x1)] = np.nan
        return ExcessMap(excess.x, excess.y, h, source=excess.source)

    return make
