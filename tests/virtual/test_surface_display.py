"""What the page is sent of a part filled with fairing compound: the remaining excess."""

from __future__ import annotations

import base64
import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from teleosand.control import Mode
from teleosand.errors import SessionError
from teleosand.experiments.protocol import load_builtin_protocol
from teleosand.experiments.session import ParticipantSession
from teleosand.parts.filler import Dome
from teleosand.virtual.views import (
    DEPTH_EVERY,
    REMAINING_UNKNOWN,
    TrialDisplay,
    _comparison_title,
    encode_remaining,
    remaining_range,
    step_view,
)

from ..experiments.helpers import consented, quick_protocol
from .filled import a_hole, fill_every_part

TOLERANCE = 2e-6
# one dome where the sander starts (x = 0), one it never reaches in these tests
PATCHES = [Dome(0.0, 0.0, radius=0.02, height=12e-6), Dome(0.07, 0.0, radius=0.015, height=9e-6)]


def _trial(tmp_path: Path, view: str = "window") -> ParticipantSession:
    _, s = consented(tmp_path / "x.sqlite", quick_protocol(practice=None, trial=3.0, view=view))
    s.advance()
    return s


def _points(setup: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    w = setup["window"]
    return (
        w["x0"] + w["spacing"] * np.arange(w["nx"]),
        w["y0"] + w["spacing"] * np.arange(w["ny"]),
    )


def _counts(setup: dict[str, Any], text: str) -> np.ndarray:
    w = setup["window"]
    return np.frombuffer(base64.b64decode(text), "<u2").reshape(w["ny"], w["nx"])


def _remaining(setup: dict[str, Any], text: str) -> np.ndarray:
    """The page's reading of a streamed map: low + count * scale, NaN where unknown."""
    s = setup["surface"]
    counts = _counts(setup, text)
    out = s["remaining_low"] + counts * s["remaining_scale"]
    return np.where(counts == s["unknown"], np.nan, out)


def _on_grid(st: Any, grid_map: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A map of the station's grid at the points, by nearest grid index."""
    cols = np.rint((x - st.x[0]) / st.grid).astype(int)
    rows = np.rint((y - st.y[0]) / st.grid).astype(int)
    return np.asarray(grid_map[np.ix_(rows, cols)])


@pytest.mark.parametrize("view", ["window", "whole-part"])
def test_a_filled_part_streams_what_remains_of_the_filler(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, view: str
) -> None:
    fill_every_part(monkeypatch, PATCHES, TOLERANCE)
    s = _trial(tmp_path, view)
    st = s.station
    assert st is not None
    assert st.excess is not None
    display = TrialDisplay(s)
    setup = display.setup()
    json.dumps(setup, allow_nan=False)
    surface = setup["surface"]
    assert surface["tolerance"] == TOLERANCE
    assert surface["thickest"] == pytest.approx(12e-6, rel=1e-12)  # the dome's top, a grid point
    assert not surface["holes"]
    x, y = _points(setup)
    scale = surface["remaining_scale"]
    # before any sanding, what remains is the map: the domes, and the bare part at 0
    before = _remaining(setup, surface["remaining_excess"])
    assert np.abs(before - _on_grid(st, st.excess.thickness, x, y)).max() <= 0.5 * scale + 1e-18
    dome = [float(d.thickness(x[:, None], y[None, :]).max()) for d in PATCHES]
    assert before.max() == pytest.approx(max(dome), abs=scale)
    sent = 0
    for k in range(120):  # 2 s on the spot over the first dome, trigger pulled
        s.set_input(0.0, None, 1.0)
        s.tick()
        frame = display.frame(k)
        assert ("remaining_excess" in frame) == (k % DEPTH_EVERY == 0)
        assert "depth" not in frame  # drawn by what remains; no swarf to raise
        if "remaining_excess" in frame:
            sent += 1
            json.dumps(frame, allow_nan=False)
    assert sent == 60
    shown = _remaining(setup, display.remaining_excess())
    # the true remaining excess: the map less the station's depth, at the same points
    expected = _on_grid(st, st.excess.thickness - st.depth, x, y)
    low = surface["remaining_low"]
    assert np.abs(shown - np.clip(expected, low, None)).max() <= 0.5 * scale + 1e-18
    under_pad = np.hypot(x[None, :], y[:, None]) < 0.01  # the dome's top, under the pad
    far = np.hypot(x[None, :] - 0.07, y[:, None]) < 0.005
    assert before[under_pad].min() > 5e-6  # filler was there ...
    assert shown[under_pad].max() < before[under_pad].min() - 5e-6  # ... and came off
    assert shown[far] == pytest.approx(before[far], abs=scale)  # the other dome is untouched
    assert (expected < -TOLERANCE).any()  # sanded below the surface: resolved, not clipped away
    assert low < -TOLERANCE


def test_holes_in_the_map_are_sent_as_unknown(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fill_every_part(monkeypatch, PATCHES, TOLERANCE, holes=a_hole(0.03, 0.04))
    s = _trial(tmp_path)
    display = TrialDisplay(s)
    setup = display.setup()
    assert setup["surface"]["holes"]
    x, _ = _points(setup)
    counts = _counts(setup, setup["surface"]["remaining_excess"])
    hole = (x >= 0.03 - 1e-9) & (x <= 0.04 + 1e-9)
    assert hole.any()
    assert (counts[:, hole] == REMAINING_UNKNOWN).all()
    assert (counts[:, ~hole] != REMAINING_UNKNOWN).all()
    json.dumps(setup, allow_nan=False)


def test_a_part_without_filler_is_sent_as_before(tmp_path: Path) -> None:
    s = _trial(tmp_path)
    display = TrialDisplay(s)
    setup = display.setup()
    assert setup["surface"] is None
    assert display.tolerance is None
    assert set(setup) == {
        "title", "kind", "view", "noise", "swarf", "part", "pad_radius", "orbital_speed",
        "max_force", "travel", "window", "colours", "goal_depth", "oversanded_depth",
        "show_oversanded", "duration", "frame_rate", "time_scale", "input_rate",
        "allow_finish", "depth_scale", "surface",
    }  # fmt: skip
    for k in range(4):
        s.set_input(0.0, None, 1.0)
        s.tick()
        frame = display.frame(k)
        assert "remaining_excess" not in frame
    with pytest.raises(SessionError, match="part with filler"):
        display.remaining_excess()


@pytest.mark.parametrize(("thickest", "tolerance"), [(300e-6, 5e-6), (12e-6, 2e-6), (0.0, 0.0)])
def test_the_remaining_counts_resolve_every_class_the_page_draws(
    thickest: float, tolerance: float
) -> None:
    low, scale = remaining_range(thickest, tolerance)
    top = low + (REMAINING_UNKNOWN - 1) * scale
    assert low < -tolerance  # sanded below the tolerance has counts of its own, tolerance 0 too
    assert low <= -2 * tolerance
    assert top >= thickest
    rng = np.random.default_rng(3)
    r = rng.uniform(low, top, size=(7, 11))
    r[2, 3] = np.nan
    counts = np.frombuffer(base64.b64decode(encode_remaining(r, low, scale)), "<u2")
    back = low + counts.astype(float) * scale
    known = ~np.isnan(r.ravel())
    assert np.abs(back[known] - r.ravel()[known]).max() <= 0.5 * scale * (1 + 1e-9)
    assert counts[2 * 11 + 3] == REMAINING_UNKNOWN
    ends = np.array([[low - 1.0, top + 1.0]])
    saturated = np.frombuffer(base64.b64decode(encode_remaining(ends, low, scale)), "<u2")
    assert saturated.tolist() == [0, REMAINING_UNKNOWN - 1]  # never mistaken for unknown


def test_the_to_surface_mode_is_shown_against_its_controllers_tolerance(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fill_every_part(monkeypatch, PATCHES, 3e-6, mode=Mode.SURFACE)
    s = _trial(tmp_path)
    st = s.station
    assert st is not None
    target = st.controller.surface
    assert target is not None
    display = TrialDisplay(s)
    setup = display.setup()
    assert setup["surface"]["tolerance"] == display.tolerance == target.tolerance == 3e-6
    for k in range(30):
        s.set_input(0.0, None, 1.0)
        s.tick()
        display.frame(k)
    assert st.frames[-1].reason in {"to-surface", "surface-reached"}
    x, y = _points(setup)
    shown = _remaining(setup, display.remaining_excess())
    expected = _on_grid(st, st.excess.thickness - st.depth, x, y)
    assert st.depth.max() > 0.0
    assert np.abs(shown - expected).max() <= 0.5 * setup["surface"]["remaining_scale"] + 1e-18


def test_with_swarf_a_filled_part_is_sent_its_depth_too(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fill_every_part(monkeypatch, PATCHES, TOLERANCE)
    protocol = quick_protocol(practice=None, trial=3.0, swarf=True)
    _, s = consented(tmp_path / "x.sqlite", protocol)
    s.advance()
    display = TrialDisplay(s)
    setup = display.setup()
    for k in range(5):
        s.set_input(0.0, None, 1.0)
        s.tick()
        frame = display.frame(k)
        assert ("depth" in frame) == ("remaining_excess" in frame) == (k % DEPTH_EVERY == 0)
    assert _counts(setup, frame["depth"]).max() > 0  # the removal the swarf is raised from


def test_the_built_in_filler_protocol_is_drawn_by_what_remains(tmp_path: Path) -> None:
    protocol = dataclasses.replace(load_builtin_protocol("surface-virtual"), practice=None)
    _, s = consented(tmp_path / "x.sqlite", protocol)
    s.advance()
    spec = s.part_spec
    assert spec.has_filler
    display = TrialDisplay(s)
    setup = display.setup()
    assert setup["surface"]["tolerance"] == spec.tolerance == 3e-6
    x, y = _points(setup)
    map_of_spec = spec.excess(protocol.grid)
    assert map_of_spec is not None
    st = s.station
    assert st is not None
    shown = _remaining(setup, setup["surface"]["remaining_excess"])
    expected = _on_grid(st, map_of_spec.thickness, x, y)
    assert np.abs(shown - expected).max() <= 0.5 * setup["surface"]["remaining_scale"] + 1e-18
    assert setup["surface"]["thickest"] == pytest.approx(float(np.nanmax(expected)))


def test_over_sanding_is_shown_on_a_filled_part_whatever_the_condition_says(
    tmp_path: Path,
) -> None:
    base = load_builtin_protocol("surface-virtual")
    hidden = tuple(dataclasses.replace(c, show_oversanded=False) for c in base.conditions)
    plain = dataclasses.replace(base.parts["flat"], filler=(), tolerance=0.0)
    for parts, shown in ((base.parts, True), ({**base.parts, "flat": plain}, False)):
        conditions = tuple(c for c in hidden if c.part == "flat" and c.method != "surface")
        protocol = dataclasses.replace(base, parts=parts, conditions=conditions, practice=None)
        _, s = consented(tmp_path / f"{shown}.sqlite", protocol)
        intro = step_view(s)
        assert intro["show_oversanded"] is shown
        s.advance()
        setup = TrialDisplay(s).setup()
        assert setup["show_oversanded"] is shown
        assert (setup["surface"] is not None) is shown
        titles = {_comparison_title(protocol, c.comparison) for c in protocol.conditions}
        assert titles == {"Flat part" if shown else "Flat part, over-sanding not shown"}
