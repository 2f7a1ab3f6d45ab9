"""The page in Debian's Chromium, driven by Playwright against the real server.

Chromium runs headless with SwiftShader's WebGL; it has no gamepads, so the tests replace
``navigator.getGamepads`` with a pad whose stick and trigger they set, and drive the
mouse through Playwright. Marked ``browser``: ``make test-browser`` runs them (CI does).
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from teleosand.experiments.protocol import Protocol, load_builtin_protocol
from teleosand.experiments.storage import Storage
from teleosand.virtual.server import find_three

from ..experiments.helpers import quick_protocol
from .live import KEY, add_participant, live_server

pytestmark = pytest.mark.browser

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-component-update",
    "--disable-sync",
]
# A gamepad for headless Chromium: the tests set its stick (axes[0]) and trigger (buttons[7]).
FAKE_PAD = """
window.__pad = {axes: [0, 0, 0, 0], connected: false, id: "test pad", index: 0,
  mapping: "standard", timestamp: 0,
  buttons: Array.from({length: 17}, () => ({pressed: false, touched: false, value: 0}))};
navigator.getGamepads = () => [window.__pad];
"""
START, GOAL, OVER = (0x34, 0x65, 0xA4), (0xF0, 0xC4, 0x19), (0xCC, 0x22, 0x22)


def _protocol(
    trial: float = 1.5, practice: float = 1.5, goal: float = 30e-6, over: float = 45e-6
) -> Protocol:
    p = quick_protocol(trial=trial, practice=practice)
    parts = {
        k: dataclasses.replace(v, goal_depth=goal, oversanded_depth=over)
        for k, v in p.parts.items()
    }
    return dataclasses.replace(p, parts=parts)


@pytest.fixture(scope="module")
def playwright() -> Iterator[Any]:
    sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package")
    if not CHROMIUM.exists():
        pytest.skip("Debian's chromium is not installed (apt-get install chromium)")
    if find_three() is None:
        pytest.skip("three.js is not installed (npm ci)")
    with sync_api.sync_playwright() as p:
        yield p


@pytest.fixture
def context(playwright: Any, tmp_path: Path) -> Iterator[Any]:
    ctx = playwright.chromium.launch_persistent_context(
        str(tmp_path / "profile"),  # a fresh user-data-dir
        executable_path=str(CHROMIUM),
        args=ARGS,
        headless=True,
        viewport={"width": 1000, "height": 650},
    )
    ctx.add_init_script(FAKE_PAD)
    ctx.set_default_timeout(20_000)
    try:
        yield ctx
    finally:
        ctx.close()


class Page:
    """The page with the steps a participant takes."""

    def __init__(self, page: Any) -> None:
        self.page = page
        self.errors: list[str] = []
        page.on("pageerror", lambda e: self.errors.append(str(e)))

    def js(self, code: str) -> Any:
        return self.page.evaluate(code)

    def wait(self, condition: str) -> None:
        self.page.wait_for_function(condition)

    def step(self) -> dict[str, Any]:
        return dict(self.js("window.teleosand.view"))

    def pad(self, stick: float | None = None, trigger: float | None = None) -> None:
        code = "window.__pad.connected = true;"
        if stick is not None:
            code += f"window.__pad.axes[0] = {stick};"
        if trigger is not None:
            code += f"window.__pad.buttons[7].value = {trigger};"
        self.js(code)

    def begin(self, url: str) -> None:
        self.page.goto(f"{url}/?resume={add_participant(url)}")  # the experimenter's link
        self.wait("window.teleosand.view && window.teleosand.view.kind === 'consent'")
        self.page.click("#slide-agree")
        self.wait("window.teleosand.view.kind === 'instructions'")
        self.page.click("#slide-next")
        self.wait("window.teleosand.view.step === 'trial-intro'")

    def start_trial(self) -> None:
        self.page.click("#intro-start")
        self.wait("window.teleosand.view.step === 'trial' && window.teleosand.frames > 0")

    def until_saved(self, count: int) -> None:
        self.wait(
            f"window.teleosand.saved.length >= {count} && window.teleosand.view.step !== 'trial'"
        )


def _near(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 14) -> float:
    d = np.abs(img[..., :3].astype(int) - np.array(rgb)).max(axis=-1)
    return float(np.mean(d <= tol))


def test_the_scene_renders_the_part_the_sander_and_the_layers(context: Any, tmp_path: Path) -> None:
    from PIL import Image

    with live_server(tmp_path / "x.sqlite", _protocol(practice=5.0, goal=3e-6, over=20e-6)) as url:
        p = Page(context.new_page())
        p.begin(url)
        p.pad(0.0, 1.0)  # the trigger pulled, the stick centred: sanding on the spot
        p.start_trial()
        time.sleep(1.6)
        p.pad(1.0, 1.0)  # then along the part, accelerating
        time.sleep(1.2)
        shot = tmp_path / "scene.png"
        p.page.screenshot(path=str(shot))
        renderer = p.js(
            "(() => { const g = document.querySelector('#view3d canvas').getContext('webgl2');"
            " const i = g.getExtension('WEBGL_debug_renderer_info');"
            " return i ? g.getParameter(i.UNMASKED_RENDERER_WEBGL)"
            " : g.getParameter(g.RENDERER); })()"
        )
        p.until_saved(1)
        assert not p.errors
    img = np.asarray(Image.open(shot).convert("RGB"))
    r, g, b = (img[..., k].astype(int) for k in range(3))
    fractions = {
        "start": _near(img, START),
        "goal": _near(img, GOAL),
        "oversanded": _near(img, OVER),
        "sander": float(np.mean((g > 1.3 * r) & (g > 1.3 * b) & (g > 60))),
    }
    print(f"renderer {renderer!r}; pixel fractions {fractions}")
    assert fractions["start"] > 0.005  # the unsanded top layer in the window
    assert fractions["goal"] > 0.001  # sanded to the goal depth
    assert fractions["oversanded"] > 0.0005  # sanded through, where it stood still
    assert fractions["sander"] > 0.01  # the sander's green body


def test_synthetic_input_moves_the_sander_within_the_limits(context: Any, tmp_path: Path) -> None:
    protocol = _protocol(practice=6.0)
    with live_server(tmp_path / "x.sqlite", protocol) as url:
        p = Page(context.new_page())
        p.begin(url)
        p.pad(1.0, 0.7)
        p.start_trial()
        for stick in (1.0, -1.0, 0.4, -0.6, 1.0):
            p.pad(stick, 0.7)
            time.sleep(1.0)
        p.until_saved(1)
        page_x = float(p.js("window.teleosand.lastFrame.x"))
        assert not p.errors
    with Storage(tmp_path / "x.sqlite") as db:
        (trial,) = db.trials()
        s = db.samples(trial.id)
    prof = protocol.operator
    v = s["vx"]
    accel = np.diff(np.concatenate([[0.0], v])) * protocol.frame_rate
    lo, hi = trial.settings["travel"]
    assert np.abs(s["x"]).max() > 0.03  # it moved, both ways
    assert s["x"].min() < s["x"].max() - 0.03
    assert np.abs(v).max() <= prof.max_speed + 1e-12  # 0.18 m/s
    assert np.abs(accel).max() <= prof.max_acceleration + 1e-9  # 0.12 m/s^2, the ends too
    assert lo <= s["x"].min()
    assert s["x"].max() <= hi
    assert set(np.unique(s["stick"][~np.isnan(s["stick"])])) <= {1.0, -1.0, 0.4, -0.6}
    assert (s["trigger"][s["reason"] != "no-input"] == 0.7).mean() > 0.9
    assert page_x == pytest.approx(s["x"][-1], abs=1e-6)  # what the page drew is what ran


def _answer_all(p: Page, value: int) -> None:
    radios = p.page.locator(f"#q-form input[type=radio][value='{value}']")
    for k in range(radios.count()):
        radios.nth(k).check()
    p.page.fill("#q-comment", "the depth control felt odd at first")
    p.page.click("#q-submit")
    p.wait("window.teleosand.view.step === 'done'")


def test_a_full_participant_run_is_stored_with_its_conditions(context: Any, tmp_path: Path) -> None:
    protocol = _protocol()
    with live_server(tmp_path / "x.sqlite", protocol) as url:
        p = Page(context.new_page())
        p.begin(url)
        assert p.step()["kind"] == "practice"
        # The practice with the mouse: the sander follows the pointer, the button presses.
        p.start_trial()
        box = p.page.locator("#view3d canvas").bounding_box()
        p.page.mouse.move(box["x"] + 0.7 * box["width"], box["y"] + 0.5 * box["height"])
        p.page.mouse.down()
        p.until_saved(1)
        p.page.mouse.up()
        for k in range(4):  # the four trials with the gamepad
            v = p.step()
            assert (v["step"], v["kind"], v["number"], v["method"]) == (
                "trial-intro",
                "trial",
                k + 1,
                None,
            )
            p.pad(1.0 if k % 2 == 0 else -1.0, 0.8)
            p.start_trial()
            p.until_saved(k + 2)
        assert p.step()["step"] == "questionnaire"
        _answer_all(p, 5)
        token = p.js("window.teleosand.token")
        assert not p.errors
    with Storage(tmp_path / "x.sqlite") as db:
        (who,) = db.participants()
        assert who.token == token
        assert who.consented_at
        assert who.completed_at
        assert who.order == protocol.order_for(who.number)
        trials = db.trials()
        practice, tests = trials[0], trials[1:]
        assert (practice.kind, practice.part, practice.method) == ("practice", "flat", "force")
        mouse = db.samples(practice.id)
        assert np.nanmax(mouse["target_x"]) > 0.0
        assert mouse["x"].max() > 0.01
        assert [t.position for t in tests] == [0, 1, 2, 3]
        for t in tests:
            c = protocol.conditions[who.order[t.position]]
            assert (t.condition_index, t.part, t.method) == (
                who.order[t.position],
                c.part,
                c.method,
            )
            assert t.frames == round(protocol.trial_duration * protocol.frame_rate)
            assert len(db.samples(t.id)["t"]) == t.frames
            assert db.depth_map(t.id).depth.max() > 0.0
        assert {(t.part, t.method) for t in tests} == {
            (c.part, c.method) for c in protocol.conditions
        }
        responses = db.responses()
        assert len(responses) == 2 * 4
        assert all(r.value == 5 for _, r in responses)
        assert db.comments() == [(who.id, "the depth control felt odd at first")]


def _digest(db: Storage, trial_id: int) -> str:
    s = db.samples(trial_id)
    h = hashlib.sha256(db.depth_map(trial_id).depth.tobytes())
    for k in ("t", "x", "vx", "force_command", "trigger"):
        h.update(s[k].tobytes())
    return h.hexdigest()


def test_a_page_closed_mid_trial_keeps_earlier_trials_and_resumes(
    context: Any, tmp_path: Path
) -> None:
    protocol = _protocol(trial=3.0)
    path = tmp_path / "x.sqlite"
    with live_server(path, protocol) as url:
        p = Page(context.new_page())
        p.begin(url)
        p.pad(1.0, 1.0)
        p.start_trial()
        p.until_saved(1)  # practice
        p.start_trial()
        p.until_saved(2)  # trial 1
        p.start_trial()  # trial 2 ...
        p.wait("window.teleosand.frames > 100")
        with Storage(path) as db:
            before = {t.id: _digest(db, t.id) for t in db.trials()}
        p.page.close()  # ... and the tab is closed in the middle of it
        time.sleep(0.5)
        with Storage(path) as db:
            assert [(t.kind, t.position) for t in db.trials()] == [("practice", 0), ("trial", 0)]
            assert {t.id: _digest(db, t.id) for t in db.trials()} == before  # intact
        again = Page(context.new_page())  # the same browser: its localStorage has the token
        again.page.goto(url)
        again.wait("window.teleosand.view && window.teleosand.view.step === 'trial-intro'")
        assert (again.step()["kind"], again.step()["number"]) == ("trial", 2)
        again.pad(-1.0, 1.0)
        again.start_trial()
        again.until_saved(1)
        assert again.step()["number"] == 3
    with Storage(path) as db:
        trials = db.trials()
        assert [(t.kind, t.position) for t in trials] == [
            ("practice", 0),
            ("trial", 0),
            ("trial", 1),
        ]
        assert {t.id: _digest(db, t.id) for t in trials[:2]} == before
        assert trials[2].frames == round(3.0 * protocol.frame_rate)


# -- the experimenter, and pages of other sites ------------------------------------------------

# Screenshots go to $TELEOSAND_SHOTS if set (to look at them), else to the test's folder.
SHOTS = os.environ.get("TELEOSAND_SHOTS")


def _shot(page: Any, name: str, folder: Path) -> Path:
    out = Path(SHOTS) if SHOTS else folder
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.png"
    page.screenshot(path=str(path))
    return path


def test_a_page_of_another_site_cannot_drive_a_session(context: Any, tmp_path: Path) -> None:
    with live_server(tmp_path / "x.sqlite", _protocol()) as url:
        token = add_participant(url)
        evil = context.new_page()
        evil.route(
            "http://evil.example/**",
            lambda route: route.fulfill(content_type="text/html", body="<p>a game</p>"),
        )
        evil.goto("http://evil.example/")
        result = evil.evaluate(
            """([url, token]) => new Promise((done) => {
                 const ws = new WebSocket(url);
                 const got = [];
                 ws.onopen = () => ws.send(JSON.stringify({type: "hello", token}));
                 ws.onmessage = (e) => got.push(JSON.parse(e.data).type);
                 ws.onclose = (e) => done({code: e.code, got});
               })""",
            [url.replace("http", "ws") + "/ws", token],
        )
        print("a page of http://evil.example:", result)
        own = Page(context.new_page())  # the server's own page is fine
        own.page.goto(f"{url}/?resume={token}")
        own.wait("window.teleosand.view && window.teleosand.view.kind === 'consent'")
    assert result == {"code": 1006, "got": []}  # refused at the handshake
    with Storage(tmp_path / "x.sqlite") as db:
        (who,) = db.participants()
        assert who.consented_at is None


def test_the_experimenter_creates_a_participant_who_joins_by_the_link(
    playwright: Any, tmp_path: Path
) -> None:
    browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, headless=True)
    try:
        ctx = browser.new_context(viewport={"width": 1280, "height": 800})
        ctx.add_init_script(FAKE_PAD)
        ctx.set_default_timeout(20_000)
        with live_server(tmp_path / "x.sqlite", _protocol()) as url:
            landing = Page(ctx.new_page())  # without a link the page cannot start a session
            landing.page.goto(url)
            landing.wait(
                "document.querySelector('#landing') && !document.querySelector('#landing').hidden"
            )
            assert landing.page.locator("#landing-start").count() == 0
            _shot(landing.page, "landing-without-link", tmp_path)
            ex = ctx.new_page()
            ex.goto(f"{url}/experimenter#key={KEY}")
            for label in ("P-01", "P-02", "P-03"):
                ex.fill("#add-label", label)
                ex.click("#add")
                ex.wait_for_function(
                    f"document.querySelector('#add-number').textContent.includes('{label}')"
                )
            link = ex.input_value("#add-link")
            assert "/?resume=" in link
            ex.fill("#add-label", "P-01")  # taken: the error says so, in the page's words
            ex.click("#add")
            ex.locator("#error").wait_for(state="visible")
            assert "the participant ID 'P-01' is already taken" in ex.inner_text("#error")
            ex.fill("#add-label", "P-04")  # a later success clears it
            ex.click("#add")
            ex.wait_for_function(
                "document.querySelector('#add-number').textContent.includes('P-04')"
            )
            ex.wait_for_function("document.querySelector('#error').hidden")
            p = Page(ctx.new_page())
            p.page.goto(link)
            p.wait("window.teleosand.view && window.teleosand.view.kind === 'consent'")
            p.page.click("#slide-agree")
            p.wait("window.teleosand.view.kind === 'instructions'")
            ex.bring_to_front()
            ex.wait_for_function(
                "document.querySelector('#people tr[data-number=\"3\"]')"
                "?.textContent.includes('in progress')"
            )
            shot = _shot(ex, "experimenter", tmp_path)
            rows = ex.locator("#people tbody tr").count()
            nokey = ctx.new_page()
            nokey.goto(f"{url}/experimenter")
            nokey.wait_for_function("!document.querySelector('#nokey').hidden")
        assert rows == 4
        assert shot.stat().st_size > 10_000
    finally:
        browser.close()
    with Storage(tmp_path / "x.sqlite") as db:
        assert [(w.number, w.label) for w in db.participants()] == [
            (1, "P-01"),
            (2, "P-02"),
            (3, "P-03"),
            (4, "P-04"),
        ]


def test_the_experimenter_pauses_and_aborts_a_running_test(playwright: Any, tmp_path: Path) -> None:
    browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, headless=True)
    try:
        ctx = browser.new_context(viewport={"width": 1280, "height": 800})
        ctx.add_init_script(FAKE_PAD)
        ctx.set_default_timeout(20_000)
        with live_server(tmp_path / "x.sqlite", _protocol(practice=30.0)) as url:
            p = Page(ctx.new_page())
            p.begin(url)
            p.pad(1.0, 1.0)
            p.start_trial()
            ex = ctx.new_page()
            ex.goto(f"{url}/experimenter#key={KEY}")
            ex.click("#people tr[data-number='1'] button:text('Pause')")
            p.wait("window.teleosand.view.step === 'notice'")
            assert p.page.locator("#slide-title").inner_text() == "Paused"
            _shot(p.page, "participant-paused", tmp_path)
            ex.wait_for_function(
                "document.querySelector('#people tr[data-number=\"1\"]').textContent"
                ".includes('paused')"
            )
            _shot(ex, "experimenter-paused", tmp_path)
            frames = p.js("window.teleosand.frames")
            time.sleep(0.5)
            assert p.js("window.teleosand.frames") == frames  # the trial's clock stopped
            ex.click("#people tr[data-number='1'] button:text('Resume')")
            p.wait(f"window.teleosand.view.step === 'trial' && window.teleosand.frames > {frames}")
            ex.wait_for_function(
                "document.querySelector('#people tr[data-number=\"1\"]')"
                "?.textContent.includes('Abort test')"
            )
            ex.click("#people tr[data-number='1'] button:text('Abort test')")
            ex.click("#confirm-ok")
            p.wait("window.teleosand.view.step === 'trial-intro'")
            banner = p.page.locator("#error")
            banner.wait_for(state="visible")
            # A routine event, told in plain words and calmly: no code, no alarm red.
            assert banner.inner_text() == "The experimenter stopped this test; it starts again."
            assert "calm" in (banner.get_attribute("class") or "")
            assert banner.evaluate("e => getComputedStyle(e).backgroundColor") != "rgb(176, 0, 32)"
            assert not p.errors
    finally:
        browser.close()
    with Storage(tmp_path / "x.sqlite") as db:
        assert [a.outcome for a in db.attempts()] == ["aborted"]
        assert db.trials() == []


# -- the input clock -----------------------------------------------------------------------

# The page's animation frames (Date.now(), ms, once per frame however many callbacks it
# runs); the input clock's sends are in window.teleosand.inputTimes.
COUNT_FRAMES = """
window.__frames = [];
const __raf = window.requestAnimationFrame.bind(window);
let __last = null;
window.requestAnimationFrame = (cb) => __raf((t) => {
  if (t !== __last) { __last = t; window.__frames.push(Date.now()); }
  cb(t);
});
"""
# A stalled renderer: an animation frame every 400 ms, each holding the main thread 40 ms.
STALL_RENDERING = """
let __queued = [];
window.requestAnimationFrame = (cb) => {
  if (__queued.push(cb) === 1) setTimeout(() => {
    const until = performance.now() + 40; while (performance.now() < until) {}
    const t = performance.now(), run = __queued; __queued = [];
    for (const f of run) f(t);
  }, 400);
  return 0;
};
"""


def _input_clock(page: Page, t0: float, t1: float) -> dict[str, float]:
    """Inputs sent and animation frames per second in [t0, t1] (Date.now(), ms), and the
    longest gap between inputs (ms)."""
    got = page.js(f"[window.teleosand.inputTimes.filter((t) => t >= {t0} && t <= {t1}),"
                  f" window.__frames.filter((t) => t >= {t0} && t <= {t1})]")  # fmt: skip
    inputs, frames = (np.asarray(v, dtype=float) for v in got)
    span = (t1 - t0) / 1000.0
    return {
        "input_hz": round(len(inputs) / span, 1),
        "max_gap_ms": float(np.diff(inputs).max()) if len(inputs) > 1 else float("inf"),
        "fps": round(len(frames) / span, 1),
    }


def _stale_frames(path: Path) -> list[int]:
    with Storage(path) as db:
        return [int(np.sum(db.samples(t.id)["reason"] == "stale-input")) for t in db.trials()]


def _clocked_trial(playwright: Any, tmp_path: Path, size: tuple[int, int], stall: bool) -> Any:
    """One 4 s practice with the pad held down at ``size``; the page's clock over 1..3.5 s
    and the stored trial's stale-input frames."""
    browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, headless=True)
    try:
        ctx = browser.new_context(viewport={"width": size[0], "height": size[1]})
        ctx.add_init_script(FAKE_PAD + (STALL_RENDERING if stall else "") + COUNT_FRAMES)
        ctx.set_default_timeout(20_000)
        path = tmp_path / f"{size[0]}-{stall}.sqlite"
        with live_server(path, _protocol(practice=4.0)) as url:
            p = Page(ctx.new_page())
            p.begin(url)
            p.pad(0.3, 1.0)
            p.start_trial()
            t0 = float(p.js("Date.now()")) + 1000.0
            p.wait(f"Date.now() > {t0 + 2500.0}")
            clock = _input_clock(p, t0, t0 + 2500.0)
            p.until_saved(1)
            assert not p.errors
    finally:
        browser.close()
    clock["stale_frames"] = sum(_stale_frames(path))
    return clock


def test_inputs_keep_their_clock_when_rendering_stalls(playwright: Any, tmp_path: Path) -> None:
    clock = _clocked_trial(playwright, tmp_path, (1280, 800), stall=True)
    print(f"stalled renderer at 1280x800: {clock}")
    assert clock["fps"] < 3.0  # the renderer did stall (about 17 fps without the stall)
    assert clock["input_hz"] == pytest.approx(60.0, rel=0.15)  # the protocol's input rate
    assert clock["max_gap_ms"] < 200.0  # inside the watchdog's 250 ms
    assert clock["stale_frames"] == 0


@pytest.mark.parametrize("size", [(1280, 800), (1920, 1080)], ids=["1280x800", "1920x1080"])
def test_the_frame_rate_and_the_input_rate_by_window_size(
    playwright: Any, tmp_path: Path, size: tuple[int, int]
) -> None:
    clock = _clocked_trial(playwright, tmp_path, size, stall=False)
    print(f"{size[0]}x{size[1]}: {clock['fps']:.1f} fps, inputs {clock}")
    assert clock["input_hz"] == pytest.approx(60.0, rel=0.15)
    assert clock["stale_frames"] == 0


# -- a lost connection -----------------------------------------------------------------------


def test_a_lost_connection_covers_the_trial_and_reconnects(playwright: Any, tmp_path: Path) -> None:
    from .live import free_port

    browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, headless=True)
    path, port, protocol = tmp_path / "x.sqlite", free_port(), _protocol(practice=30.0)
    try:
        ctx = browser.new_context(viewport={"width": 1280, "height": 800})
        ctx.add_init_script(FAKE_PAD)
        ctx.set_default_timeout(20_000)
        with live_server(path, protocol, port=port) as url:
            p = Page(ctx.new_page())
            p.begin(url)
            p.pad(1.0, 1.0)
            p.start_trial()
        # The server is gone mid-trial.
        p.wait("!window.teleosand.connected && !document.querySelector('#offline').hidden")
        assert p.page.locator("#offline-title").inner_text() == "Connection lost"
        assert p.page.locator("#hud-finish").is_disabled()
        shot = _shot(p.page, "lost-connection", tmp_path)
        p.page.click("#hud-finish", force=True, timeout=2000)  # covered and disabled: nothing
        time.sleep(1.0)  # a few attempts while the server is away
        assert p.js("window.teleosand.reconnects") >= 2
        with live_server(path, protocol, port=port):  # back: the page resumes by itself
            p.wait("window.teleosand.connected && document.querySelector('#offline').hidden")
            # The dropped practice starts again at its introduction, not at the instructions.
            p.wait("window.teleosand.view.step === 'trial-intro'")
            assert p.step()["kind"] == "practice"
            assert not p.page.locator("#hud-finish").is_disabled()
            p.start_trial()
            # Opened in another tab: this page says so and does not fight for the session.
            other = Page(ctx.new_page())
            other.page.goto(f"http://127.0.0.1:{port}/?resume={p.js('window.teleosand.token')}")
            other.wait("window.teleosand.view && window.teleosand.connected")
            p.wait("!document.querySelector('#offline').hidden")
            title = p.page.locator("#offline-title").inner_text()
            _shot(p.page, "taken-over", tmp_path)
            time.sleep(1.0)
            assert other.js("window.teleosand.connected")  # not taken back
            assert not p.errors
    finally:
        browser.close()
    assert title == "This session continues in another window"
    assert shot.stat().st_size > 10_000


# -- what the trial view shows -------------------------------------------------------------

OUTSIDE = (0x5C, 0x6B, 0x7A)


def _ch5(practice: float, view: str | None = None) -> Protocol:
    """ch5-virtual with a short practice and goal and over-sanded depths reached in seconds
    (``view`` replaced if given: ch. 7's window on ch. 5's part, to compare)."""
    p = load_builtin_protocol("ch5-virtual")
    parts = {
        k: dataclasses.replace(v, goal_depth=3e-6, oversanded_depth=40e-6)
        for k, v in p.parts.items()
    }
    p = dataclasses.replace(p, parts=parts, practice_duration=practice, trial_duration=1.0)
    return dataclasses.replace(p, view=view) if view else p


def _pixels(p: Page, shot: Path, points: list[tuple[float, float]]) -> np.ndarray:
    """The screenshot's colours where the part's points (x, y, m) are drawn."""
    from PIL import Image

    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    where = p.page.evaluate(
        "(points) => points.map(([x, y]) => window.teleosand.scene.partToPage(x, y))", points
    )
    return np.array([img[round(v), round(u)] for u, v in where])


@pytest.mark.parametrize("view", ["whole-part", "window"])
def test_ch5_shows_the_removal_over_the_whole_part(context: Any, tmp_path: Path, view: str) -> None:
    """Thesis Fig. 5.1: in ch. 5 the operator saw the whole part. Where the pad sanded
    outside ch. 7's window - across the band, and beyond the window near the ends - the
    page shows the stored depth's colour under ch5-virtual (``view = "whole-part"``), and
    the outside colour under the window view."""
    protocol = _ch5(practice=30.0, view=None if view == "whole-part" else view)
    assert protocol.view == view
    with live_server(tmp_path / "x.sqlite", protocol) as url:
        p = Page(context.new_page())
        p.begin(url)
        p.pad(1.0, 1.0)  # to the right-hand end, sanding
        p.start_trial()
        setup = p.js("window.teleosand.setup")
        p.wait("window.teleosand.lastFrame.x > 0.13")
        p.pad(-1.0, 1.0)  # and back to the left-hand end
        p.wait("window.teleosand.lastFrame.x < -0.13")
        p.pad(-1.0, 0.0)  # lifted there: the depth stays as it is
        p.wait("!window.teleosand.lastFrame.contact && window.teleosand.frames > 0")
        time.sleep(0.5)
        shot = tmp_path / "scene.png"
        p.page.screenshot(path=str(shot))
        win = setup["window"]
        # outside the old window: across the band (0.7 R off the track) and near the ends
        xs = np.linspace(-0.05, 0.12, 18)
        points = [(float(x), y) for x in xs for y in (-0.02, 0.02)]
        points += [(float(x), 0.0) for x in np.linspace(0.1, 0.12, 5)]
        seen = _pixels(p, shot, points)
        p.js("window.__pad.buttons[9].pressed = true")  # Start: finish, A: confirm
        p.wait("window.teleosand.confirming === true")
        p.js("window.__pad.buttons[9].pressed = false; window.__pad.buttons[0].pressed = true")
        p.until_saved(1)
        assert not p.errors
    with Storage(tmp_path / "x.sqlite") as db:
        (trial,) = db.trials()
        m = db.depth_map(trial.id)
    band = 0.5 * load_builtin_protocol().sander.pad_radius
    for x, y in points:
        assert abs(y) > band or x > 0.15 - 2 * 0.0285  # each point is outside the window
    depth = np.array(
        [m.depth[np.argmin(np.abs(m.y - y)), np.argmin(np.abs(m.x - x))] for x, y in points]
    )
    at_goal = (depth > 1.2 * 3e-6) & (depth < 30e-6)
    assert at_goal.mean() > 0.8  # the pad did sand there, to the goal colour
    goal = np.abs(seen - np.array(GOAL)).max(axis=1) <= 14
    outside = np.abs(seen - np.array(OUTSIDE)).max(axis=1) <= 14
    print(f"{view}: window {win['x_min']:.3f}..{win['x_max']:.3f} x {win['y_max']:.4f}; "
          f"goal {goal[at_goal].mean():.2f}, outside {outside[at_goal].mean():.2f}")  # fmt: skip
    if view == "whole-part":
        assert (win["x_max"], win["y_max"]) == pytest.approx((0.15, 0.03))
        assert goal[at_goal].all()
    else:
        assert win["x_max"] == pytest.approx(0.15 - 2 * 0.0285)
        assert outside[at_goal].all()


def _colour_at(p: Page, shot: Path, where: list[float]) -> tuple[int, ...]:
    from PIL import Image

    img = np.asarray(Image.open(shot).convert("RGB"))
    return tuple(int(v) for v in img[round(where[1]), round(where[0])])


def test_the_pad_shows_when_it_is_pressed_and_when_it_is_lifted(
    context: Any, tmp_path: Path
) -> None:
    """The contact cue: the indicator's words, the pad's rim from above, and the 4 mm gap
    under the pad in the side view, which is closed in contact."""
    with live_server(tmp_path / "x.sqlite", _protocol(practice=30.0)) as url:
        p = Page(context.new_page())
        p.begin(url)
        intro = p.page.locator("#intro-text").inner_text()
        assert intro.startswith("Flat part, up to 30 s.")
        assert "Part:" not in intro
        p.pad(0.0, 1.0)
        p.start_trial()
        assert p.page.locator("#hud-title").inner_text() == "Practice"
        assert p.page.locator("#hud-part").inner_text() == "Flat part"
        cues = {}
        for trigger, contact in ((1.0, True), (0.0, False)):
            p.pad(0.0, trigger)
            p.wait(f"window.teleosand.lastFrame.contact === {str(contact).lower()}")
            time.sleep(0.3)
            shot = tmp_path / f"contact-{contact}.png"
            p.page.screenshot(path=str(shot))
            x = float(p.js("window.teleosand.lastFrame.x"))
            z = float(p.js(f"window.teleosand.scene.heightAt({x}, 0)"))
            radius = float(p.js("window.teleosand.setup.pad_radius"))
            scene = "window.teleosand.scene"
            rim = p.js(f"{scene}.partToPage({x}, {radius - 0.0008})")
            # 2 mm above the part's top, under the pad's edge, in the side view; and far off
            gap = p.js(f"{scene}.sideToPage({x + 0.8 * radius}, {z + 0.002})")
            above = p.js(f"{scene}.sideToPage({x + 3 * radius}, {z + 0.002})")
            cues[contact] = {
                "words": p.page.locator("#hud-contact").inner_text(),
                "lift": float(p.js(f"{scene}.padLift()")),
                "rim": _colour_at(p, shot, rim),
                "gap": _colour_at(p, shot, gap),
                "above": _colour_at(p, shot, above),
            }
        assert not p.errors
    print(cues)
    pressed, lifted = cues[True], cues[False]
    assert (pressed["words"], lifted["words"]) == ("On the part", "Lifted")
    assert pressed["lift"] == pytest.approx(0.0, abs=1e-9)
    assert lifted["lift"] == pytest.approx(0.004, abs=1e-9)  # thesis ch. 5: raised slightly
    assert max(pressed["rim"]) < 60  # a dark rim in contact
    assert min(lifted["rim"]) > 200  # a light one when lifted
    assert max(pressed["gap"]) < 80  # the pad fills the place of the gap in contact ...
    assert lifted["gap"] == lifted["above"]  # ... which shows the background when lifted
    assert min(lifted["above"]) > 200


def test_the_keyboard_drives_the_sander_and_enter_finishes_after_confirming(
    context: Any, tmp_path: Path
) -> None:
    protocol = _protocol(practice=20.0)
    with live_server(tmp_path / "x.sqlite", protocol) as url:
        p = Page(context.new_page())  # no gamepad connected: the keyboard and the mouse
        p.begin(url)
        p.start_trial()
        kb = p.page.keyboard
        for _ in range(3):
            kb.press("Minus")  # how hard: 1.0 -> 0.7
        kb.down("ArrowRight")
        kb.down("Space")
        time.sleep(1.5)
        kb.up("ArrowRight")
        right = float(p.js("window.teleosand.lastFrame.x"))
        kb.down("KeyA")
        # Back left until the page shows it: a fixed sleep is too short on a loaded machine,
        # where frames come late and the watchdog holds the sander for a while.
        p.wait(f"window.teleosand.lastFrame.x < {right - 0.02}")
        kb.up("KeyA")
        kb.up("Space")
        assert p.page.locator("#hud-device").inner_text().startswith("Keyboard")
        kb.press("Enter")
        p.wait("window.teleosand.confirming === true")
        assert p.page.locator("#finish-confirm").is_visible()
        kb.press("Escape")  # not finished: it goes on
        p.wait("window.teleosand.confirming === false")
        frames = p.js("window.teleosand.frames")
        p.wait(f"window.teleosand.frames > {frames + 30}")
        assert p.step()["step"] == "trial"
        kb.press("Enter")
        p.wait("window.teleosand.confirming === true")
        kb.press("Enter")
        p.until_saved(1)
        assert not p.errors
    with Storage(tmp_path / "x.sqlite") as db:
        (trial,) = db.trials()
        s = db.samples(trial.id)
    assert trial.frames < 0.5 * 20.0 * protocol.frame_rate  # finished early
    sent = s["reason"] != "no-input"
    assert set(np.unique(s["stick"][sent])) <= {-1.0, 0.0, 1.0}
    assert {1.0, -1.0} <= set(np.unique(s["stick"][sent]))
    assert set(np.unique(s["trigger"][sent])) == {0.0, 0.7}  # the space bar, at 0.7
    assert s["x"].max() > 0.03  # right, then back left
    assert s["x"][-1] < s["x"].max() - 0.01


def test_enter_starts_a_test_from_its_introduction(context: Any, tmp_path: Path) -> None:
    with live_server(tmp_path / "x.sqlite", _protocol(practice=20.0)) as url:
        p = Page(context.new_page())
        p.begin(url)
        assert p.page.locator("#intro").is_visible()
        kb = p.page.keyboard
        kb.press("Enter")  # no Tab, no mouse
        p.wait("window.teleosand.view.step === 'trial' && window.teleosand.frames > 0")
        kb.press("Enter")
        p.wait("window.teleosand.confirming === true")
        kb.press("Enter")  # finishes the practice; the next introduction waits for its own
        p.until_saved(1)
        p.wait("window.teleosand.view.step === 'trial-intro'")
        time.sleep(0.5)
        assert p.step()["step"] == "trial-intro"
        kb.press("Enter")
        p.wait("window.teleosand.view.step === 'trial' && window.teleosand.frames > 0")
        assert not p.errors


def test_a_withdrawn_participants_link_says_it_is_no_longer_valid(
    context: Any, tmp_path: Path
) -> None:
    from .live import experimenter

    with live_server(tmp_path / "x.sqlite", _protocol()) as url:
        token = add_participant(url, "P-09")
        status, _ = experimenter(url, "/api/experimenter/participants/1/withdraw", {})
        assert status == 200
        p = Page(context.new_page())
        p.page.goto(f"{url}/?resume={token}")
        p.wait("!document.querySelector('#landing').hidden")
        text = p.page.locator("#landing").inner_text()
        assert "This link is no longer valid" in text
        assert "Open the link the experimenter gives you" not in text
        assert "P-09" not in text
        assert "withdrawn" not in text.lower()
        assert not p.errors


def test_the_gamepad_start_button_asks_before_it_finishes(context: Any, tmp_path: Path) -> None:
    protocol = _protocol(practice=20.0)
    with live_server(tmp_path / "x.sqlite", protocol) as url:
        p = Page(context.new_page())
        p.begin(url)
        p.pad(0.5, 0.5)
        p.start_trial()

        def button(k: int) -> None:  # pressed, held a moment, released
            p.js(f"window.__pad.buttons[{k}].pressed = true")
            time.sleep(0.2)
            p.js(f"window.__pad.buttons[{k}].pressed = false")
            time.sleep(0.2)

        button(9)
        assert p.js("window.teleosand.confirming") is True
        button(1)  # B: keep sanding
        assert p.js("window.teleosand.confirming") is False
        time.sleep(0.5)
        assert p.step()["step"] == "trial"
        button(9)
        button(9)  # Start again: confirmed
        p.until_saved(1)
        assert not p.errors
    with Storage(tmp_path / "x.sqlite") as db:
        (trial,) = db.trials()
    assert trial.frames < 0.5 * 20.0 * protocol.frame_rate


NO_AUDIO = "delete window.AudioContext; delete window.webkitAudioContext;"


@pytest.mark.parametrize("on", [True, False], ids=["on", "off"])
def test_noise_and_swarf_reach_the_page_and_do_what_they_say(
    context: Any, tmp_path: Path, on: bool
) -> None:
    """Thesis sec. 8.2.3: the sander's sound follows contact and force; swarf gathers near
    the pad as material comes off, hides the colours there, and settles away."""
    # the whole part shown, and a goal deeper than a pass: near the pad, only the top layer
    base = _protocol(practice=30.0, goal=300e-6, over=400e-6)
    protocol = dataclasses.replace(base, noise=on, swarf=on, view="whole-part")
    with live_server(tmp_path / "x.sqlite", protocol) as url:
        p = Page(context.new_page())
        p.begin(url)
        p.pad(0.15, 0.0)
        p.start_trial()
        time.sleep(0.5)
        lifted = p.js("window.teleosand.audio ? {...window.teleosand.audio} : null")
        p.pad(0.15, 1.0)  # slowly along the part, sanding
        time.sleep(2.5)
        pressed = p.js("window.teleosand.audio ? {...window.teleosand.audio} : null")
        shot = tmp_path / "sanding.png"
        p.page.screenshot(path=str(shot))
        x = float(p.js("window.teleosand.lastFrame.x"))
        radius = float(p.js("window.teleosand.setup.pad_radius"))
        ring = [
            (x + r * np.cos(a), r * np.sin(a))
            for r in np.linspace(radius + 0.004, 1.5 * radius, 6)
            for a in np.linspace(0, 2 * np.pi, 48, endpoint=False)
            if abs(r * np.sin(a)) < 0.028 and abs(x + r * np.cos(a)) < 0.148  # on the part
        ]
        seen = _pixels(p, shot, ring)
        cover = float(p.js("window.teleosand.scene.swarfCover()"))
        p.pad(0.0, 0.0)
        time.sleep(3.0)
        settled = float(p.js("window.teleosand.scene.swarfCover()"))
        assert not p.errors
    # around the pad, the share of pixels of no colour of the layers: dust
    layers = np.array([START, GOAL, OVER, OUTSIDE])
    off = np.abs(seen[:, None, :] - layers[None, :, :]).max(axis=2).min(axis=1) > 30
    dusty = float(off.mean())
    print({"on": on, "lifted": lifted, "pressed": pressed, "cover": cover, "settled": settled,
           "dusty": dusty})  # fmt: skip
    if not on:
        assert lifted is None
        assert pressed is None
        assert cover == settled == 0.0
        assert dusty < 0.02  # only the top layer's colour near the pad
        return
    assert dusty > 0.05  # the dust hides the colours near the pad
    assert lifted["on"]
    assert lifted["context"] in ("running", "suspended")
    assert lifted["nodes"] > 0
    assert pressed["level"] > lifted["level"]  # louder pressed onto the part
    assert pressed["frequency"] < lifted["frequency"]  # the orbit slows under the force
    assert cover > 0.001
    assert settled < 0.7 * cover  # it clears: e^(-3/5) = 0.55


def test_a_page_without_audio_sands_in_silence(playwright: Any, tmp_path: Path) -> None:
    browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, headless=True)
    try:
        ctx = browser.new_context(viewport={"width": 1000, "height": 650})
        ctx.add_init_script(FAKE_PAD + NO_AUDIO)
        ctx.set_default_timeout(20_000)
        protocol = dataclasses.replace(_protocol(practice=2.0), noise=True)
        with live_server(tmp_path / "x.sqlite", protocol) as url:
            p = Page(ctx.new_page())
            p.begin(url)
            p.pad(0.5, 1.0)
            p.start_trial()
            audio = p.js("({...window.teleosand.audio})")
            p.until_saved(1)
            assert not p.errors
    finally:
        browser.close()
    assert audio["on"] is False
    assert audio["error"] == "no Web Audio"


def test_the_trial_bar_keeps_its_progress_at_800_by_600(playwright: Any, tmp_path: Path) -> None:
    browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, headless=True)
    try:
        ctx = browser.new_context(viewport={"width": 800, "height": 600})
        ctx.add_init_script(FAKE_PAD)
        ctx.set_default_timeout(20_000)
        with live_server(tmp_path / "x.sqlite", _protocol(practice=20.0)) as url:
            p = Page(ctx.new_page())
            p.begin(url)
            p.pad(0.5, 1.0)
            p.start_trial()
            p.wait("window.teleosand.frames > 10")
            _shot(p.page, "trial-800x600", tmp_path)
            bar = p.page.locator(".progress").bounding_box()
            assert bar is not None
            assert bar["width"] >= 60.0  # a narrower bar, but there
            part = p.page.locator("#hud-part")
            lines = part.evaluate(
                "e => e.getBoundingClientRect().height / parseFloat(getComputedStyle(e).lineHeight"
                " === 'normal' ? 1.2 * parseFloat(getComputedStyle(e).fontSize)"
                " : getComputedStyle(e).lineHeight)"
            )
            assert part.inner_text() == "Flat part"
            assert lines < 1.5  # one line
            assert p.page.locator("#hud-finish").is_visible()
            assert not p.errors
    finally:
        browser.close()
