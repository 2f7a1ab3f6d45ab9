"""Screenshots of every stage of a virtual-sanding session, for the docs.

Runs the real server (in this process, on 127.0.0.1 and a free port, with a fresh SQLite
file) and Debian's Chromium through Playwright, as the browser tests do, takes one
participant through consent, the instructions, the practice, the tests and the
questionnaire - the gamepad injected, since headless Chromium has none - and writes PNGs
at 1280x800 into ``docs/img/virtual/`` (or ``--out``). It also shows ch5-virtual's whole-part
view, a trial with swarf, a lost connection and the experimenter's page.

    PYTHONPATH=src .venv/bin/python scripts/virtual_screenshots.py

The protocols are the shipped ones with shorter tests, and the simulation runs faster than
real time (``time_scale``) so that the layers' colours show within seconds.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the browser tests' helpers: a live server, a participant

from tests.virtual.live import KEY, add_participant, live_server  # noqa: E402
from tests.virtual.test_browser import ARGS, CHROMIUM, FAKE_PAD  # noqa: E402

from teleosand.experiments.protocol import Protocol, load_builtin_protocol  # noqa: E402

SIZE = {"width": 1280, "height": 800}


def _protocol(name: str, **changes: Any) -> Protocol:
    short = {"trial_duration": 20.0, "practice_duration": 20.0, "time_scale": 3.0}
    return dataclasses.replace(load_builtin_protocol(name), **{**short, **changes})


class Session:
    """One participant's page, with the steps the browser tests take."""

    def __init__(self, ctx: Any, url: str, out: Path) -> None:
        self.page = ctx.new_page()
        self.errors: list[str] = []
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.out = out
        self.page.goto(f"{url}/?resume={add_participant(url)}")
        self.wait("window.teleosand.view && window.teleosand.view.kind === 'consent'")

    def wait(self, condition: str) -> None:
        self.page.wait_for_function(condition)

    def pad(self, stick: float, trigger: float) -> None:
        self.page.evaluate(
            f"window.__pad.connected = true; window.__pad.axes[0] = {stick};"
            f" window.__pad.buttons[7].value = {trigger};"
        )

    def shot(self, name: str) -> None:
        time.sleep(0.4)  # a few animation frames after the last change
        path = self.out / f"{name}.png"
        self.page.screenshot(path=str(path))
        print(path.relative_to(ROOT) if path.is_relative_to(ROOT) else path)

    def to_intro(self) -> None:
        self.page.click("#slide-agree")
        self.wait("window.teleosand.view.kind === 'instructions'")
        self.page.click("#slide-next")
        self.wait("window.teleosand.view.step === 'trial-intro'")

    def start(self) -> None:
        self.page.click("#intro-start")
        self.wait("window.teleosand.view.step === 'trial' && window.teleosand.frames > 0")

    def sand(self, seconds: float) -> None:
        """Back and forth along the part, pressed onto it."""
        t_end = time.monotonic() + seconds
        stick = 0.6
        while time.monotonic() < t_end:
            self.pad(stick, 0.9)
            time.sleep(1.3)
            stick = -stick

    def finish(self) -> None:
        """Finish early (Enter, then Enter to confirm), unless the time ran out first."""
        over = "window.teleosand.view.step !== 'trial'"
        self.page.keyboard.press("Enter")
        self.wait(f"window.teleosand.confirming === true || {over}")
        if self.page.evaluate(over):
            return
        self.page.keyboard.press("Enter")
        self.wait(over)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "virtual")
    args = parser.parse_args()
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    from playwright.sync_api import sync_playwright

    tmp = Path(tempfile.mkdtemp(prefix="teleosand-shots-"))
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, headless=True)
        ctx = browser.new_context(viewport=SIZE)
        ctx.add_init_script(FAKE_PAD)
        ctx.set_default_timeout(30_000)
        with live_server(tmp / "ch7.sqlite", _protocol("ch7-virtual")) as url:
            s = Session(ctx, url, out)
            s.shot("01-consent")
            s.page.click("#slide-agree")
            s.wait("window.teleosand.view.kind === 'instructions'")
            s.shot("02-instructions")
            s.page.click("#slide-next")
            s.wait("window.teleosand.view.step === 'trial-intro'")
            s.shot("03-practice-intro")
            s.start()
            s.sand(4.0)
            s.pad(0.3, 0.9)
            s.shot("04-practice-in-contact")
            s.finish()
            s.shot("05-between-trials")
            s.start()
            s.sand(6.0)
            s.pad(0.2, 0.9)
            s.shot("06-trial-in-contact")
            s.pad(0.2, 0.0)
            s.wait("!window.teleosand.lastFrame.contact")
            s.shot("07-trial-lifted")
            s.page.keyboard.press("Enter")
            s.wait("window.teleosand.confirming === true")
            s.shot("08-finish-confirm")
            s.page.keyboard.press("Enter")
            for _ in range(3):  # the other tests, finished early
                s.wait("window.teleosand.view.step === 'trial-intro'")
                s.start()
                s.sand(1.5)
                s.finish()
            s.wait("window.teleosand.view.step === 'questionnaire'")
            s.shot("09-questionnaire")
            ex = ctx.new_page()
            ex.goto(f"{url}/experimenter#key={KEY}")
            ex.wait_for_function("document.querySelectorAll('#people tbody tr').length > 0")
            time.sleep(0.5)
            ex.screenshot(path=str(out / "14-experimenter.png"))
            print(out / "14-experimenter.png")
            ex.close()
            radios = s.page.locator("#q-form input[type=radio][value='5']")
            for k in range(radios.count()):
                radios.nth(k).check()
            s.page.click("#q-submit")
            s.wait("window.teleosand.view.step === 'done'")
            s.shot("10-end")
            errors = list(s.errors)
            lost = Session(ctx, url, out)
            lost.to_intro()
            lost.pad(0.4, 0.9)
            lost.start()
            time.sleep(2.0)
        lost.wait("!window.teleosand.connected && !document.querySelector('#offline').hidden")
        lost.shot("13-lost-connection")
        errors += lost.errors
        ch5 = _protocol("ch5-virtual", practice_duration=90.0)
        with live_server(tmp / "ch5.sqlite", ch5) as url:
            s = Session(ctx, url, out)
            s.to_intro()
            s.start()
            s.sand(12.0)
            s.pad(0.2, 0.9)
            s.shot("11-ch5-whole-part")
            errors += s.errors
        with live_server(tmp / "swarf.sqlite", _protocol("ch7-virtual", swarf=True)) as url:
            s = Session(ctx, url, out)
            s.to_intro()
            s.start()
            s.pad(0.25, 1.0)
            time.sleep(3.0)
            s.shot("12-swarf")
            errors += s.errors
        browser.close()
    if errors:
        raise SystemExit(f"the page reported errors: {errors}")


if __name__ == "__main__":
    main()
