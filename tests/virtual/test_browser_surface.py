"""A part filled with fairing compound in Debian's Chromium: the page draws what remains.

Marked ``browser`` as the other page tests (``make test-browser``); the server runs in this
process, so its stations are given the filler here (:mod:`.filled`).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from teleosand.experiments.storage import Storage
from teleosand.parts.filler import Dome
from teleosand.virtual.views import FILLER_COLOURS

from . import test_browser
from .filled import a_hole, fill_every_part
from .live import live_server
from .test_browser import GOAL, OVER, Page, _pixels, _protocol

pytestmark = pytest.mark.browser
# the page tests' fixtures: Playwright with Debian's Chromium, a fresh profile per test
playwright, context = test_browser.playwright, test_browser.context

TOLERANCE = 2e-6
# the first dome where the sander starts (x = 0), the second one it never sands; between
# them the map has a hole, as a scan may
PATCHES = [Dome(0.0, 0.0, radius=0.02, height=12e-6), Dome(0.07, 0.0, radius=0.015, height=9e-6)]
HOLE = (0.036, 0.046)
POINTS = [(float(x), float(y)) for x in np.linspace(-0.03, 0.085, 24) for y in (-0.008, 0.0, 0.008)]


def _hex(colour: str) -> np.ndarray:
    return np.array([int(colour[k : k + 2], 16) for k in (1, 3, 5)])


def _classes(seen: np.ndarray) -> list[str]:
    """What the page drew at each point: goal, over-sanded, filler (lilac), unknown or other."""
    out = []
    for c in seen:
        if np.abs(c - np.array(GOAL)).max() <= 14:
            out.append("surface")
        elif np.abs(c - np.array(OVER)).max() <= 14:
            out.append("over")
        elif np.abs(c - _hex(FILLER_COLOURS["unknown"])).max() <= 14:
            out.append("unknown")
        elif c[2] > c[0] > c[1] + 10 and c[2] > c[1] + 40:  # filler: thin to thick
            out.append("filler")
        else:
            out.append("other")
    return out


def test_the_page_draws_the_filler_left_the_surface_and_below_it(
    context: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fill_every_part(monkeypatch, PATCHES, TOLERANCE, holes=a_hole(*HOLE))
    with live_server(tmp_path / "x.sqlite", _protocol(practice=30.0)) as url:
        p = Page(context.new_page())
        p.begin(url)
        p.pad(0.0, 0.0)  # lifted over the first dome
        p.start_trial()
        surface = p.js("window.teleosand.setup.surface")
        legend = p.js(
            "[...document.querySelectorAll('#legend li')].filter((li) => !li.hidden)"
            ".map((li) => [li.dataset.colour, li.textContent])"
        )
        time.sleep(0.6)
        before = tmp_path / "before.png"
        p.page.screenshot(path=str(before))
        seen_before = _pixels(p, before, POINTS)
        p.pad(0.0, 1.0)  # sanding on the spot
        p.wait("window.teleosand.lastFrame.contact")
        time.sleep(2.5)
        p.pad(-1.0, 0.0)  # lifted, off to the left: the pad's veil off the points
        p.wait("window.teleosand.lastFrame.x < -0.065 && !window.teleosand.lastFrame.contact")
        time.sleep(0.6)  # the newest maps drawn
        after = tmp_path / "after.png"
        p.page.screenshot(path=str(after))
        seen_after = _pixels(p, after, POINTS)
        p.js("window.__pad.buttons[9].pressed = true")  # Start: finish, A: confirm
        p.wait("window.teleosand.confirming === true")
        p.js("window.__pad.buttons[9].pressed = false; window.__pad.buttons[0].pressed = true")
        p.until_saved(1)
        assert not p.errors
    assert surface["tolerance"] == TOLERANCE
    assert [k for k, _ in legend] == ["filler", "goal", "oversanded", "unknown", "outside"]
    assert dict(legend)["goal"] == "Down to the surface"
    with Storage(tmp_path / "x.sqlite") as db:
        (trial,) = db.trials()
        m = db.depth_map(trial.id)

    # what remains at each point, from the stored depth and the patches themselves
    def remaining_at(dx: float, dy: float) -> np.ndarray:
        at = [(x + dx, y + dy) for x, y in POINTS]
        excess = np.array([sum(float(d.thickness(x, y)) for d in PATCHES) for x, y in at])
        i = [(int(np.argmin(np.abs(m.y - y))), int(np.argmin(np.abs(m.x - x)))) for x, y in at]
        return excess - np.array([m.depth[k] for k in i])

    def classes(r: np.ndarray) -> np.ndarray:
        return np.where(r > TOLERANCE, "filler", np.where(r < -TOLERANCE, "over", "surface"))

    excess = np.array([sum(float(d.thickness(x, y)) for d in PATCHES) for x, y in POINTS])
    remaining = remaining_at(0.0, 0.0)
    expected = classes(remaining)
    # points near a class's edge are left out: the page's colours blend over a quarter of the
    # tolerance, and the texture between display points (1 mm), so the neighbours must agree
    band = 1.5e-6
    clear = np.abs(np.abs(remaining) - TOLERANCE) > band
    for dx, dy in ((-1e-3, 0.0), (1e-3, 0.0), (0.0, -1e-3), (0.0, 1e-3)):
        clear &= classes(remaining_at(dx, dy)) == expected
    # the hole: unknown, its edges left out (the texture blends over a 1 mm display step)
    xs = np.array([x for x, _ in POINTS])
    inside = (xs > HOLE[0] + 0.0015) & (xs < HOLE[1] - 0.0015)
    expected[inside] = "unknown"
    clear &= inside | (xs < HOLE[0] - 0.0015) | (xs > HOLE[1] + 0.0015)
    assert inside.sum() >= 3
    drawn_before, drawn_after = _classes(seen_before), _classes(seen_after)
    print({c: int((expected[clear] == c).sum()) for c in ("filler", "surface", "over")})
    # before sanding: filler on the domes (under the lifted pad's light veil on the first,
    # clear of its rim and grip), the bare part at the surface (clear of the pad)
    r = np.array([np.hypot(x, y) for x, y in POINTS])
    first = (r > 0.005) & (r < 0.012)
    second = np.array([np.hypot(x - 0.07, y) < 0.008 for x, y in POINTS])
    bare = (excess == 0.0) & (r > 0.0285 + 0.006) & clear & ~inside
    assert {drawn_before[i] for i in np.flatnonzero(first | second)} == {"filler"}
    assert {drawn_before[i] for i in np.flatnonzero(bare)} == {"surface"}
    assert {drawn_before[i] for i in np.flatnonzero(inside)} == {"unknown"}
    # darker where thicker: the second dome's top (9 um) against its flank 8 mm off (4.6 um)
    top, flank = (
        int(np.argmin([np.hypot(x - 0.07, y - dy) for x, y in POINTS])) for dy in (0.0, 0.008)
    )
    assert excess[top] > excess[flank] + 3e-6
    assert seen_before[top].sum() < seen_before[flank].sum() - 60
    thin, thick = (_hex(FILLER_COLOURS[k]) for k in ("filler_thin", "filler_thick"))
    assert np.abs(seen_before[flank] - thin).sum() < np.abs(seen_before[flank] - thick).sum()
    # after: the page draws each point as what remains there
    assert (expected[clear] == "filler").sum() >= 5  # the second dome
    assert (expected[clear] == "over").sum() >= 5  # sanded through under the pad
    assert (expected[clear] == "surface").sum() >= 5
    wrong = [
        (POINTS[i], expected[i], drawn_after[i], remaining[i])
        for i in np.flatnonzero(clear)
        if drawn_after[i] != expected[i]
    ]
    assert not wrong
    # where the filler came off, the colour changed; where it was not sanded, it did not
    changed = np.abs(seen_after - seen_before).max(axis=1) > 14
    assert changed[first].all()
    assert not changed[second].any()
