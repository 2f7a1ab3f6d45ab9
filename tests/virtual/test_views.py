"""The page's JSON: every step's view, a trial's drawing and frames, shaped in one place."""

from __future__ import annotations

import ast
import base64
import json
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from teleosand.experiments.session import ParticipantSession
from teleosand.experiments.storage import Storage
from teleosand.virtual.views import (
    DEPTH_COUNTS,
    DISPLAY_SPACING,
    TrialDisplay,
    display_stride,
    encode_depth,
    step_view,
)

from ..experiments.helpers import consented, quick_protocol, run_trial


def _answers(s: ParticipantSession) -> dict[tuple[str, str], int]:
    return {(c, st.id): 5 for c in s.comparisons() for st in s.protocol.questionnaire.statements}


def test_every_step_as_the_page_sees_it(tmp_path: Path) -> None:
    protocol = quick_protocol()
    db = Storage(tmp_path / "x.sqlite")
    s = ParticipantSession.start(db, protocol, clock=lambda: 100.0)
    assert (step_view(s)["step"], step_view(s)["kind"]) == ("slide", "consent")
    s.consent(True)
    v = step_view(s)
    assert v == {
        "step": "slide",
        "kind": "instructions",
        "title": "Your task",
        "paragraphs": v["paragraphs"],
        "index": 1,
        "count": 2,
    }
    assert v["paragraphs"]
    assert all(p == p.strip() and p for p in v["paragraphs"])
    s.advance()
    intro = step_view(s)
    assert (intro["step"], intro["kind"], intro["method"]) == (
        "trial-intro",
        "practice",
        "constant force",
    )
    assert intro["duration"] == protocol.practice_duration
    s.advance()
    assert step_view(s)["step"] == "trial"  # the running trial
    while not s.trial_over:
        s.set_input(0.8, None, 0.9)
        s.tick()
    s.commit_trial()
    for position in range(4):
        v = step_view(s)
        assert (v["step"], v["kind"], v["number"], v["count"], v["method"]) == (
            "trial-intro",
            "trial",
            position + 1,
            4,
            None,
        )
        assert v["duration"] == protocol.trial_duration
        assert v["title"] == f"Test {position + 1} of 4"
        assert v["part_title"] in {"Flat part", "Part of varying curvature"}
        run_trial(s)
    q = step_view(s)
    assert q["step"] == "questionnaire"
    assert [c["id"] for c in q["comparisons"]] == list(s.comparisons())
    assert [(c["test_a"], c["test_b"]) for c in q["comparisons"]] == [
        (a + 1, b + 1) for a, b in s.comparisons().values()
    ]
    assert [c["title"] for c in q["comparisons"]] == ["Flat part", "Part of varying curvature"]
    assert [st["id"] for st in q["statements"]] == [
        st.id for st in protocol.questionnaire.statements
    ]
    s.submit_questionnaire(_answers(s), "thanks")
    assert step_view(s) == {"step": "done", "declined": False}
    json.dumps(q, allow_nan=False)


def test_a_declined_session_and_a_resumed_one(tmp_path: Path) -> None:
    db = Storage(tmp_path / "x.sqlite")
    s = ParticipantSession.start(db, quick_protocol())
    s.consent(False)
    assert step_view(s) == {"step": "done", "declined": True}
    assert step_view(ParticipantSession.resume(db, quick_protocol(), s.token)) == {
        "step": "done",
        "declined": True,
    }
    _, t = consented(tmp_path / "y.sqlite", quick_protocol())
    run_trial(t)
    again = ParticipantSession.resume(t.storage, quick_protocol(), t.token)
    assert step_view(again) == step_view(t)


@pytest.mark.parametrize("grid", [0.25e-3, 0.5e-3, 1e-3])
def test_the_display_stride_is_computed_once_for_the_setup_and_every_frame(
    tmp_path: Path, grid: float
) -> None:
    protocol = quick_protocol(practice=None, grid=grid)
    _, s = consented(tmp_path / "x.sqlite", protocol)
    s.advance()
    display = TrialDisplay(s)
    assert display.stride == display_stride(grid) == max(1, round(DISPLAY_SPACING / grid))
    setup = display.setup()
    w = setup["window"]
    assert (w["stride"], w["spacing"]) == (display.stride, display.stride * grid)
    assert setup["depth_scale"] == display.depth_scale
    assert display.depth_scale * DEPTH_COUNTS == pytest.approx(2.0 * s.part_spec.oversanded_depth)
    json.dumps(setup, allow_nan=False)
    for k in range(6):
        s.set_input(1.0, None, 1.0)
        s.tick()
        frame = display.frame(k)
        assert frame["type"] == "frame"
        assert ("depth" in frame) == (k % 2 == 0)
        if "depth" in frame:
            assert len(base64.b64decode(frame["depth"])) == 2 * w["nx"] * w["ny"]
        json.dumps(frame, allow_nan=False)


def _depth_of(setup: dict[str, object], frame: dict[str, object], scale: float) -> np.ndarray:
    w = setup["window"]
    assert isinstance(w, dict)
    counts = np.frombuffer(base64.b64decode(str(frame["depth"])), "<u2")
    return counts.reshape(w["ny"], w["nx"]) * scale


@pytest.mark.parametrize("view", ["window", "whole-part"])
def test_the_page_is_sent_the_window_or_the_whole_part(tmp_path: Path, view: str) -> None:
    """ch. 7 streams the window's depth only; ch. 5 (``view = "whole-part"``) the whole part's,
    so what the pad removes beyond the window - across the band and near the ends - shows."""
    protocol = quick_protocol(practice=None, trial=3.0, view=view)
    _, s = consented(tmp_path / "x.sqlite", protocol)
    s.advance()
    display = TrialDisplay(s)
    setup = display.setup()
    assert setup["view"] == view
    st = s.station
    assert st is not None
    for _ in range(150):  # full stick and trigger: to the right-hand end of travel
        s.set_input(1.0, None, 1.0)
        s.tick()
    frame = display.frame(0)
    shown = _depth_of(setup, frame, display.depth_scale)
    w = setup["window"]
    x = w["x0"] + w["spacing"] * np.arange(w["nx"])
    y = w["y0"] + w["spacing"] * np.arange(w["ny"])
    # the station's own depth map at the same points, by nearest grid index
    cols = np.rint((x - st.x[0]) / st.grid).astype(int)
    rows = np.rint((y - st.y[0]) / st.grid).astype(int)
    expected = st.depth[np.ix_(rows, cols)]
    assert np.abs(shown - expected).max() <= display.depth_scale  # one count
    band, end = st.window.y_max, st.window.x_max
    if view == "window":
        assert (w["x_min"], w["x_max"], w["y_max"]) == (st.window.x_min, end, band)
        assert np.abs(y).max() <= band + 1e-9
        assert x.max() <= end + 1e-9
    else:
        half_l, half_w = 0.5 * s.part_spec.length, 0.5 * s.part_spec.width
        assert (x.min(), x.max()) == pytest.approx((-half_l, half_l))
        assert (y.min(), y.max()) == pytest.approx((-half_w, half_w))
        outside = (np.abs(y)[:, None] > band) | (x[None, :] > end)
        assert shown[outside].max() > 1e-6  # removal where the window would hide it
    json.dumps(setup, allow_nan=False)


def test_frames_before_any_input_are_valid_json(tmp_path: Path) -> None:
    """The log holds NaN for a trigger nobody has sent; the page gets a number."""
    _, s = consented(tmp_path / "x.sqlite", quick_protocol(practice=None))
    s.advance()
    display = TrialDisplay(s)
    s.tick()
    assert s.station is not None
    assert math.isnan(s.station.frames[-1].trigger)
    frame = display.frame(0)
    assert (frame["trigger"], frame["reason"], frame["contact"]) == (0.0, "no-input", False)
    json.dumps(frame, allow_nan=False)


def test_encode_depth_counts_saturate() -> None:
    text = encode_depth(np.array([[-1.0, 0.0], [3e-6, 1.0]]), 1e-6)
    assert np.frombuffer(base64.b64decode(text), "<u2").tolist() == [0, 0, 3, 65535]


def test_the_page_view_is_built_in_virtual_only() -> None:
    """Experiments know nothing of the page: no view, no trial drawing, no display grid."""
    for name in ("view", "trial_setup", "DISPLAY_SPACING"):
        assert not hasattr(ParticipantSession, name)
    import teleosand.experiments.session as session_module

    assert not hasattr(session_module, "DISPLAY_SPACING")
    experiments = resources.files("teleosand.experiments")
    for entry in experiments.iterdir():
        if not entry.name.endswith(".py"):
            continue
        tree = ast.parse(entry.read_text(encoding="utf-8"))
        names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
        defined = {
            n.name
            for n in ast.walk(tree)
            if isinstance(n, ast.FunctionDef | ast.ClassDef | ast.AsyncFunctionDef)
        }
        assert not {"DISPLAY_SPACING", "surface_heights", "encode_depth"} & (names | defined), (
            entry.name
        )
        assert not {"view", "trial_setup", "step_view"} & defined, entry.name
