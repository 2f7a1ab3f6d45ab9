"""Whole trials through the real server's websocket, checked against the thesis's numbers.

The participant is made directly in the database (as the experimenter's page makes them),
then driven through its websocket as a page would.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from websockets.sync.client import ClientConnection, connect

from teleosand.experiments.analysis import trial_metrics
from teleosand.experiments.protocol import Protocol, load_builtin_protocol
from teleosand.experiments.storage import Storage

from .live import live_server


def _recv(ws: ClientConnection) -> dict[str, Any]:
    return dict(json.loads(ws.recv(timeout=30)))


def _first_trial(url: str, db: Path, protocol: Protocol, stick: Any) -> int:
    """Run the participant's first trial with ``stick(frame)`` and the trigger held."""
    with Storage(db) as store:
        token = store.create_participant(protocol).token
    with connect(url.replace("http", "ws") + "/ws", max_size=2**23) as ws:
        ws.send(json.dumps({"type": "hello", "token": token}))
        _recv(ws)
        _recv(ws)
        ws.send(json.dumps({"type": "consent", "agree": True}))
        view = _recv(ws)
        while view.get("step") != "trial-intro":
            ws.send(json.dumps({"type": "next"}))
            view = _recv(ws)
        ws.send(json.dumps({"type": "next"}))
        frame: dict[str, Any] = {"x": 0.0, "v": 0.0}
        seq = 0
        while True:
            msg = _recv(ws)
            if msg["type"] == "frame":
                frame = msg
            elif msg["type"] == "saved":
                return int(msg["trial_id"])
            elif msg["type"] not in ("trial", "view"):
                raise AssertionError(msg)
            seq += 1
            ws.send(
                json.dumps(
                    {"type": "input", "seq": seq, "stick": stick(frame), "trigger": 1.0,
                     "source": "gamepad"}
                )
            )  # fmt: skip


def test_the_centre_section_leaves_out_the_dwell_at_the_end_of_travel(tmp_path: Path) -> None:
    # ch. 7 on its former 250 mm part, no overhang: the visible window's edge (125 - 57 mm)
    # is the edge of the pad parked at the end of travel (96.5 - 28.5 mm).
    base = load_builtin_protocol("ch7-virtual")
    flat = base.parts["flat"]
    parts = {
        "flat": dataclasses.replace(
            flat, part=dataclasses.replace(flat.part, length=0.25), max_overhang=0.0
        )
    }
    flat_depth = [c for c in base.conditions if c.part == "flat" and c.method == "depth"]
    protocol = dataclasses.replace(
        base, parts=parts, practice=None, trial_duration=6.0, time_scale=4.0,
        conditions=tuple(flat_depth), slides=base.slides[:1],
    )  # fmt: skip
    db = tmp_path / "x.sqlite"
    with live_server(db, protocol) as url:
        trial_id = _first_trial(url, db, protocol, lambda f: 1.0)  # to the end, and stay
    with Storage(db) as store:
        (m,) = trial_metrics(store)
        t = store.trials()[0]
        dm = store.depth_map(trial_id)
    w = t.settings["window"]
    assert w["x_max"] == pytest.approx(0.068)
    assert t.settings["travel"][1] - 0.0285 == pytest.approx(0.068)
    line, x = dm.centreline, dm.x
    inside = np.abs(x) < 0.068 - 1e-9
    with_edge = np.abs(x) <= 0.068 + 1e-9
    spread = {k: float(np.ptp(line[c])) for k, c in (("inside", inside), ("edge", with_edge))}
    print(
        f"min-max: centre section {m.minmax_centre * 1e6:.2f} um; open interval "
        f"{spread['inside'] * 1e6:.2f} um, with the edge column {spread['edge'] * 1e6:.2f} um"
    )
    assert spread["edge"] > spread["inside"]  # the dwell shows in the edge column
    assert m.minmax_centre == pytest.approx(spread["inside"], rel=1e-9)


def test_ch7_reaches_its_top_speed_as_thesis_fig_7_1_shows(tmp_path: Path) -> None:
    protocol = dataclasses.replace(
        load_builtin_protocol("ch7-virtual"), practice=None, trial_duration=9.0, time_scale=4.0
    )
    state = {"turned": False}

    def stick(frame: dict[str, Any]) -> float:
        # To the left end first, then along the whole travel to the right.
        if not state["turned"] and frame["x"] < -0.05 and abs(frame["v"]) < 1e-6:
            state["turned"] = True
        return 1.0 if state["turned"] else -1.0

    db = tmp_path / "x.sqlite"
    with live_server(db, protocol) as url:
        trial_id = _first_trial(url, db, protocol, stick)
    with Storage(db) as store:
        s = store.samples(trial_id)
        t = store.trials()[0]
    lo, hi = t.settings["travel"]
    top = float(np.abs(s["vx"]).max())
    at_top = float(np.mean(np.abs(s["vx"]) >= 0.18 - 1e-9)) * t.duration
    print(
        f"{t.part}: travel {(hi - lo) * 1e3:.1f} mm, top speed {top:.4f} m/s, {at_top:.3f} s at it"
    )
    assert state["turned"]
    assert top == pytest.approx(0.18, abs=1e-9)
    assert 0.0 < at_top < 0.2  # "only a small period of time at its constant maximum velocity"
