"""The screenshot of a part filled with fairing compound, partly sanded, for the docs.

Runs the real server (in this process, on 127.0.0.1 and a free port, with a fresh SQLite
file) and Debian's Chromium through Playwright, as the browser tests do, on ch5-virtual's flat
part (the whole part in view) filled with synthetic patches of filler
(:mod:`teleosand.parts.filler`: two domes, a strip at an angle, a cluster of pinholes) and
shown against a 5 um tolerance, in the practice's constant-force mode. The gamepad, injected,
sands from the middle to the left-hand end and back with the trigger at 0.4, and lifts
the sander to the left-hand end; the page is written at 1280x800 to
``docs/img/virtual_surface.png`` (or ``--out``).

    PYTHONPATH=src .venv/bin/python scripts/virtual_surface_screenshot.py

Filler stands a few tens of micrometres proud here, not the tenths of a millimetre of a real
part, so that sanding it off takes seconds; the simulation runs in real time, as in a session.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the browser tests' helpers: a live server, a filled part

from tests.virtual.filled import filled_stations  # noqa: E402
from tests.virtual.live import add_participant, live_server  # noqa: E402
from tests.virtual.test_browser import ARGS, CHROMIUM, FAKE_PAD  # noqa: E402

import teleosand.experiments.session as session_module  # noqa: E402
from teleosand.experiments.protocol import load_builtin_protocol  # noqa: E402
from teleosand.parts.filler import Cluster, Dome, Strip  # noqa: E402

SIZE = {"width": 1280, "height": 800}
#: The filler, m: heights a few tens of micrometres.
PATCHES = [
    Dome(-0.09, 0.004, radius=0.016, height=10e-6),
    Strip(-0.035, -0.004, length=0.06, width=0.016, height=14e-6, angle=0.5),
    Dome(0.04, -0.006, radius=0.014, height=12e-6),
    Cluster(0.095, 0.006, radius=0.012, count=7, dome_radius=0.008, height=12e-6, seed=4),
]
TOLERANCE = 5e-6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "virtual_surface.png")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    session_module.station_for = filled_stations(PATCHES, TOLERANCE)
    protocol = dataclasses.replace(load_builtin_protocol("ch5-virtual"), practice_duration=60.0)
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

            pad(-0.6, 0.4)  # to the left, pressed lightly, and back
            page.click("#intro-start")
            page.wait_for_function("window.teleosand.frames > 0")
            for stick, where in ((-0.6, "< -0.1"), (0.6, "> -0.05")):
                pad(stick, 0.4)
                page.wait_for_function(
                    f"window.teleosand.lastFrame.x {where}", timeout=60_000, polling=20
                )
            pad(-1.0, 0.0)  # lifted, to the left-hand end: the filler left in plain view
            page.wait_for_function(
                "window.teleosand.lastFrame.x < -0.13 && window.teleosand.lastFrame.v === 0",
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
