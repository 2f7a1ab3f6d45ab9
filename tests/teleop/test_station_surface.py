"""The virtual station sanding a filled part to the surface: the controller's estimate of what
remains against the station's own removal, and the part's filler shown in every mode."""

from __future__ import annotations

import numpy as np
import pytest

from teleosand.control import PROFILES, CommandReason, Mode, TriggerScale
from teleosand.errors import FieldError
from teleosand.parts import FlatPart
from teleosand.parts.filler import Dome, Strip, filled_excess
from teleosand.removal import Preston, Sander
from teleosand.teleop.operators import DeviceInput
from teleosand.teleop.station import SandingStation

PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
KP = Preston(1.362e-9)
PART = FlatPart(0.3, 0.06)
GRID = 0.5e-3
TOL = 4e-6
PATCHES = [Dome(-0.05, 0.0, radius=0.06, height=20e-6), Strip(0.06, 0.0, length=0.1,
           width=0.06, height=10e-6)]  # fmt: skip


def _station(mode: Mode, **kw: object) -> SandingStation:
    return SandingStation(
        PART, sander=PAD, preston=KP, mode=mode, targets=TriggerScale(7e-6, 18.5),
        profile=PROFILES["ch7"], grid=GRID, **kw,  # type: ignore[arg-type]
    )  # fmt: skip


def _strokes(st: SandingStation, seconds: float) -> list[str]:
    reasons = []
    lo, hi = st.travel
    target = hi
    while st.t < seconds:
        if abs(st.position - target) < 2e-3:
            target = lo if target == hi else hi
        reasons.append(st.step(DeviceInput(None, target, 1.0, st.t)).reason)
    return reasons


def test_the_station_sands_the_filler_and_stops_at_the_surface() -> None:
    excess = filled_excess(PART.length, PART.width, PATCHES, GRID)
    st = _station(Mode.SURFACE, excess=excess, tolerance=TOL)
    reasons = _strokes(st, 40.0)
    assert CommandReason.TO_SURFACE.value in reasons
    assert CommandReason.SURFACE_REACHED.value in reasons
    remaining = st.remaining
    assert remaining is not None
    swept = st.depth > 0.0
    # The part as the station sanded it (the path sampled at the grid spacing) and as the
    # controller tracked it from its commands at its 60 Hz ticks (3 mm apart at 0.18 m/s)
    # agree to the ripple of those ticks, a few % of the filler ...
    estimate = st.controller.remaining()
    ripple = np.abs(estimate - remaining)[swept].max()
    assert 0.0 < ripple < 0.05 * excess.thickness.max()
    # ... the filler came down, and the part stayed above the tolerance, within that ripple
    assert remaining[swept].max() < 0.6 * excess.thickness.max()
    assert remaining.min() >= -TOL - ripple


def test_depth_control_on_a_filled_part_shows_what_remains() -> None:
    excess = filled_excess(PART.length, PART.width, PATCHES, GRID)
    st = _station(Mode.DEPTH, excess=excess, tolerance=TOL)
    _strokes(st, 3.0)
    assert st.remaining is not None
    np.testing.assert_array_equal(st.remaining, excess.thickness - st.depth)
    assert _station(Mode.DEPTH).remaining is None


def test_the_surface_mode_needs_a_map_on_the_stations_grid() -> None:
    with pytest.raises(FieldError, match=r"Mode\.SURFACE"):
        _station(Mode.SURFACE)
    coarse = filled_excess(PART.length, PART.width, PATCHES, 1e-3)
    with pytest.raises(FieldError, match="station's grid"):
        _station(Mode.SURFACE, excess=coarse)
