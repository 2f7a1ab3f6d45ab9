"""The screenshot of a part filled with fairing compound, partly sanded, for the docs.

Runs the real server (in this process, on 127.0.0.1 and a free port, with a fresh SQLite
file) and Debian's Chromium through Playwright, as the browser tests do, on the built-in
``surface-virtual`` protocol's practice: its flat part, the whole part in view, with a dome,
a strip at an angle and a cluster of filler (15-30 um) and a 3 um tolerance, sanded with
constant force. The gamepad, injected, sands from the middle to the left-hand end and back
with the trigger at 0.5 and lifts the sander to the left-hand end; the page is written at
1280x800 to ``docs/img/virtual_surface.png`` (or ``--out``).

    PYTHONPATH=src .venv/bin/python scripts/virtual_surface_screenshot.py
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the browser tests' helpers: a live server, a participant

from tests.virtual.live import add_participant, live_server  # noqa: E402
from tests.virtual.test_browser import ARGS, CHROMIUM, FAKE_PAD  # noqa: E402

from teleosand.experiments.protocol import load_builtin_protocol  # noqa: E402

SIZE = {"width": 1280, "height": 800}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "virtual_surface.png")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    protocol = load_builtin_protocol("surface-virtual")
    tmp = Path(tempfile.mkdtemp(prefix="teleosand-shots-"))
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, headless=True)
        ctx = browser.new_context(viewport=SIZE)
        ctx.add_init_script(FAKE_PAD)
        ctx.set_default_timeout(30_000)
        with live_server(tmp / "surface.sqlite", protocol) as url:
            page = ctx.new_page()
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(f"{url}/?resume={add_participant(url)}")
            page.wait_for_function("window.teleosand.view?.kind === 'consent'")
            page.click("#slide-agree")
            page.wait_for_function("window.teleosand.view.kind === 'instructions'")
            page.click("#slide-next")
            page.wait_for_function("window.teleosand.view.step === 'trial-intro'")

            def pad(stick: float, trigger: float) -> None:
                page.evaluate(
                    f"window.__pad.connected = true; window.__pad.axes[0] = {stick};"
                    f" window.__pad.buttons[7].value = {trigger};"
                )

            pad(-0.6, 0.5)  # to the left, pressed, and back
            page.click("#intro-start")
            page.wait_for_function("window.teleosand.frames > 0")
            for stick, where in ((-0.6, "< -0.085"), (0.6, "> -0.02")):
                pad(stick, 0.5)
                page.wait_for_function(
                    f"window.teleosand.lastFrame.x {where}", timeout=60_000, polling=20
                )
            pad(-1.0, 0.0)  # lifted, to the left-hand end: the filler left in plain view
            page.wait_for_function(
                "window.teleosand.lastFrame.x < -0.09 && window.teleosand.lastFrame.v === 0",
                timeout=60_000,
            )
            time.sleep(0.8)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(args.out))
            print(args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out)
        browser.close()
    if errors:
        raise SystemExit(f"the page reported errors: {errors}")


if __name__ == "__main__":
    main()
