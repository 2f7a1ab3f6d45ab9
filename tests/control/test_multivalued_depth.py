"""Depth control where the smallest force for a depth jumps: the slew limit bounds the jump.

On the saddle of issue 11 (88 mm pad) the depth rises to 2.274 um at 18.0 N, falls to
2.067 um at 20.3 N and rises again, so the least force that removes a slowly rising target
jumps from about 18 N to about 21.9 N as the target passes 2.274 um. The controller asks for
that jump in one tick; the force it commands climbs at its slew rate instead.
"""

from __future__ import annotations

import math

import numpy as np

from teleosand.control import ControlInputs, ControllerConfig, Mode, TeleopController
from teleosand.control.config import TriggerScale
from teleosand.files.presets import load_preset
from teleosand.removal import depth_for_force, force_for_depth

PRESET = load_preset("thesis-flat")
K1, K2, HEADING, SPEED = 5.392, -0.654, 1.340, 0.2499
PEAK_DEPTH = 2.274e-6  # m, the local maximum of depth(force), near 18.0 N
DT = 1e-3  # s, 1 kHz ticks


def test_slowly_rising_target_crosses_the_local_maximum_at_the_slew_rate() -> None:
    cfg = ControllerConfig(
        PRESET.sander, PRESET.preston, targets=TriggerScale(2.5e-6, 18.5), detector=None
    )
    ctl = TeleopController(cfg)
    velocity = (SPEED * math.cos(HEADING), SPEED * math.sin(HEADING))  # k2 along x
    t = np.arange(0.0, 4.0 + DT / 2, DT)
    trigger = 0.8 + 0.2 * t / t[-1]  # 2.0 -> 2.5 um in 4 s
    cmds = [
        ctl.step(float(ti), ControlInputs(velocity, K1, K2, (1.0, 0.0), float(g), Mode.DEPTH, ti))
        for ti, g in zip(t, trigger, strict=True)
    ]
    force = np.array([c.force for c in cmds])
    requested = np.array([c.requested for c in cmds])
    steps = np.diff(force)[1:]  # after touch-down

    jump = int(np.argmax(np.diff(requested)))
    f_before, f_after = requested[jump], requested[jump + 1]
    slew_step = cfg.slew_rate * DT
    print(
        f"\nrequested force jumps {f_before:.3f} -> {f_after:.3f} N at "
        f"t = {t[jump + 1]:.3f} s (target {trigger[jump + 1] * 2.5:.4f} um); "
        f"largest commanded step {np.abs(steps).max():.3f} N (slew limit {slew_step:.3f} N)"
    )
    # the law's smallest force jumps across the dip of depth(force) ...
    assert f_before < 18.1 < 21.5 < f_after
    assert f_after - f_before > 5 * slew_step
    law = force_for_depth(PEAK_DEPTH * 1.0001, SPEED, K1, K2, HEADING, **_law())
    assert law.force > 21.5
    assert law.solutions == 1
    # ... the command never steps by more than the slew limit ...
    assert np.all(np.abs(steps) <= slew_step * (1 + 1e-9))
    assert any(c.slew_limited for c in cmds[jump + 1 :])
    # ... and it reaches the larger branch and follows the law there again
    settled = jump + 1 + math.ceil((f_after - f_before) / slew_step) + 1
    assert np.allclose(force[settled:], requested[settled:], rtol=0, atol=1e-12)
    depth = depth_for_force(force[-1], SPEED, K1, K2, HEADING, **_law()).depth
    assert abs(depth / (trigger[-1] * 2.5e-6) - 1.0) < 1e-9
    assert force[-1] > 21.5


def _law() -> dict[str, object]:
    return {"sander": PRESET.sander, "preston": PRESET.preston}
