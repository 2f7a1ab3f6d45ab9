"""A filled part's trial through the real server's websocket: what remains reaches the page."""

from __future__ import annotations

import base64
from pathlib import Path

import numpy as np
import pytest

from teleosand.experiments.storage import Storage
from teleosand.parts.filler import Dome

from ..experiments.helpers import quick_protocol
from . import test_server
from .filled import fill_every_part
from .live import live_server
from .test_server import _run_trial, _to_practice, _ws

three = test_server.three  # the stand-in three.js of the server tests (they do not render)
TOLERANCE = 2e-6
PATCHES = [Dome(0.02, 0.0, radius=0.02, height=12e-6)]


def test_the_remaining_excess_reaches_the_page_with_every_map(
    tmp_path: Path, three: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fill_every_part(monkeypatch, PATCHES, TOLERANCE)
    db = tmp_path / "x.sqlite"
    with live_server(db, quick_protocol(time_scale=4.0), three) as url, _ws(url) as ws:
        _to_practice(ws, url)
        setup, frames, trial_id = _run_trial(ws, stick=0.5)
    surface = setup["surface"]
    assert surface["tolerance"] == TOLERANCE
    maps = [f for f in frames if "remaining_excess" in f]
    every_other = {k for k in range(len(frames)) if k % 2 == 0}
    assert [f["k"] for f in maps] == sorted(every_other | {len(frames) - 1})  # and the last
    assert not any("depth" in f for f in frames)  # no swarf: the depth is not needed
    w = setup["window"]
    counts = np.frombuffer(base64.b64decode(maps[-1]["remaining_excess"]), "<u2")
    shown = surface["remaining_low"] + counts.reshape(w["ny"], w["nx"]) * surface["remaining_scale"]
    x = w["x0"] + w["spacing"] * np.arange(w["nx"])
    y = w["y0"] + w["spacing"] * np.arange(w["ny"])
    with Storage(db) as store:
        m = store.depth_map(trial_id)
    # what remains by the stored depth and the dome itself, at the same points
    cols = [int(np.argmin(np.abs(m.x - v))) for v in x]
    rows = [int(np.argmin(np.abs(m.y - v))) for v in y]
    expected = PATCHES[0].thickness(x[None, :], y[:, None]) - m.depth[np.ix_(rows, cols)]
    assert m.depth.max() > 1e-6  # it sanded
    expected = np.clip(expected, surface["remaining_low"], None)
    assert np.abs(shown - expected).max() <= 0.5 * surface["remaining_scale"] + 1e-15
