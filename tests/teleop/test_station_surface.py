"""The virtual station sanding a filled part to the surface: the controller's estimate of what
remains against the station's own removal, and the part's filler shown in every mode."""

from __future__ import annotations

import numpy as np
import pytest

from teleosand.control import PROFILES, CommandReason, Mode, TriggerScale
from teleosand.errors import FieldError
from teleosand.parts import ConstantCurvaturePart, FlatPart, Part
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


def _station(mode: Mode, part: Part = PART, **kw: object) -> SandingStation:
    return SandingStation(
        part, sander=PAD, preston=KP, mode=mode, targets=TriggerScale(7e-6, 18.5),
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


@pytest.mark.parametrize(
    "part", [PART, ConstantCurvaturePart(0.3, 0.06, kx=2.0, ky=1.33)], ids=["flat", "curved"]
)
def test_the_station_sands_the_filler_and_stops_at_the_surface(part: Part) -> None:
    excess = filled_excess(PART.length, PART.width, PATCHES, GRID)
    st = _station(Mode.SURFACE, part, excess=excess, tolerance=TOL)
    reasons = _strokes(st, 40.0)
    assert CommandReason.TO_SURFACE.value in reasons
    assert CommandReason.SURFACE_REACHED.value in reasons
    remaining = st.remaining
    assert remaining is not None
    # The part as the station sanded it (each frame's path sampled at the grid spacing, the
    # force between two commands linear) and as the controller tracked it from its commands
    # at its 60 Hz ticks, 3 mm apart at 0.18 m/s, split into cell-long steps: the same ...
    estimate = st.controller.remaining()
    assert np.abs(estimate - remaining).max() <= 1e-9 * st.depth.max()
    # ... so the filler came down and the part itself never went below the tolerance
    centre = np.abs(st.y) <= 5e-3  # a curved part's contact is narrower than the pad
    assert remaining[centre].max() < 0.5 * excess.thickness.max()
    assert remaining.min() >= -TOL - 1e-12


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
