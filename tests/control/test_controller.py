"""The controller's strategies and limits, against the law it applies."""

from __future__ import annotations

import itertools
import math

import pytest

from teleosand.control import (
    CommandReason,
    ControllerConfig,
    Mode,
    StationaryDetector,
    TeleopController,
    TriggerScale,
)
from teleosand.errors import InvalidParameterError
from teleosand.removal import (
    ContactCase,
    Sander,
    depth_for_force,
    force_for_depth,
    max_force_within_model,
)

from .helpers import KP, PAD, config, inputs

FAST = 1e9  # a slew rate that never binds, N/s


def test_depth_mode_applies_the_law_with_the_heading() -> None:
    ctl = TeleopController(config(slew_rate=FAST))
    ctl.step(0.0, None)  # the first tick has no time step to slew over
    for k, (v, d, heading) in enumerate(
        [((0.1, 0.0), (0.0, 1.0), math.pi / 2), ((0.0, 0.08), (0.0, 1.0), 0.0),
         ((0.06, 0.06), 0.0, math.pi / 4), ((-0.1, 0.0), math.pi / 2, math.pi / 2)]
    ):  # fmt: skip
        t = 0.01 * (k + 1)
        cmd = ctl.step(t, inputs(t, velocity=v, k2_direction=d, trigger=0.5))
        r = force_for_depth(5e-6, math.hypot(*v), 2.0, 1.33, heading, sander=PAD, preston=KP)
        assert cmd.reason is CommandReason.DEPTH_CONTROL
        assert cmd.force == pytest.approx(r.force, rel=1e-9)
        assert cmd.case is ContactCase.UNCONSTRAINED


def test_measured_orbital_speed_scales_the_depth() -> None:
    # half the nominal speed: compensated only with a law floor at or below half
    ctl = TeleopController(config(slew_rate=FAST, law_orbital_floor=0.5))
    ctl.step(0.0, None)
    slow = ctl.step(0.001, inputs(0.001, orbital_speed=175.0))
    pad = PAD.__class__(PAD.pad_radius, PAD.eccentricity, 175.0, PAD.pad_modulus,
                        PAD.pad_thickness)  # fmt: skip
    want = force_for_depth(10e-6, 0.1, 2.0, 1.33, math.pi / 2, sander=pad, preston=KP).force
    assert slow.force == pytest.approx(want, rel=1e-9)


def test_constant_force_mode_and_trigger_scaling() -> None:
    ctl = TeleopController(config(slew_rate=FAST))
    ctl.step(0.0, None)
    cmd = ctl.step(0.001, inputs(0.001, mode=Mode.FORCE, trigger=0.4))
    assert cmd.reason is CommandReason.CONSTANT_FORCE
    assert cmd.force == pytest.approx(0.4 * 18.5)


def test_hover_when_the_trigger_is_released() -> None:
    ctl = TeleopController(config(slew_rate=FAST))
    ctl.step(0.0, None)
    assert ctl.step(0.001, inputs(0.001)).force > 0.0
    cmd = ctl.step(0.002, inputs(0.002, trigger=0.01))
    assert cmd.reason is CommandReason.HOVER
    assert cmd.force == 0.0
    assert cmd.safe
    assert not cmd.fault


def test_stationary_sander_gets_the_constant_force() -> None:
    ctl = TeleopController(config(slew_rate=FAST))
    reasons = []
    for k in range(200):
        t = k * 1e-3
        cmd = ctl.step(t, inputs(t, velocity=(0.0, 0.0), trigger=0.5))
        reasons.append(cmd.reason)
    assert reasons[5] is CommandReason.DEPTH_CONTROL  # the filter has not risen yet
    assert reasons[-1] is CommandReason.STATIONARY
    assert cmd.force == pytest.approx(0.5 * 18.5)
    first = reasons.index(CommandReason.STATIONARY)
    # p ~ 0.97 at rest: the filter passes 0.5 after tau ln(0.97 / 0.47) ~ 36 ms
    assert 25 <= first <= 45


def test_no_detector_means_no_stationary_force() -> None:
    ctl = TeleopController(config(slew_rate=FAST, detector=None))
    for k in range(200):
        cmd = ctl.step(k * 1e-3, inputs(k * 1e-3, velocity=(0.0, 0.0)))
    assert cmd.reason is CommandReason.DEPTH_CONTROL
    assert cmd.force == 0.0


def test_range_limits_and_saturation_flag() -> None:
    ctl = TeleopController(config(slew_rate=FAST, min_force=2.0, max_force=25.0))
    ctl.step(0.0, None)
    high = ctl.step(0.001, inputs(0.001, velocity=(0.3, 0.0)))
    assert high.force == 25.0
    assert high.saturated
    assert high.requested > 25.0
    low = ctl.step(0.002, inputs(0.002, velocity=(0.001, 0.0)))
    assert low.force == 2.0
    assert low.saturated


def test_slew_limit_and_touch_down_at_min_force() -> None:
    ctl = TeleopController(config(slew_rate=100.0, min_force=2.0))
    forces = [ctl.step(k * 1e-3, inputs(k * 1e-3)).force for k in range(400)]
    assert forces[0] == 2.0  # touch-down
    steps = [b - a for a, b in itertools.pairwise(forces)]
    assert max(steps) <= 100.0 * 1e-3 + 1e-12
    assert forces[-1] == pytest.approx(21.532, rel=1e-3)  # reached the law's force


def test_config_validation() -> None:
    with pytest.raises(InvalidParameterError):
        config(max_force=10.0)  # below the 18.5 N target
    with pytest.raises(InvalidParameterError):
        config(slew_rate=-1.0)
    with pytest.raises(InvalidParameterError):
        config(max_input_age=math.nan)
    with pytest.raises(InvalidParameterError):
        TriggerScale(0.0, 10.0)
    with pytest.raises(InvalidParameterError):
        ControllerConfig(PAD, KP, detector="x")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError):
        StationaryDetector((0.2, 0.8), (0.0,), (1.0, 2.0))  # type: ignore[arg-type]


def test_the_force_is_clamped_to_the_pad_models_bound_and_reported() -> None:
    # A pad trusted to 5 % of its thickness: 0.45 mm, about 29 N on this part; the depth
    # asked for (the trigger's share of 30 um) needs more.
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009, max_compression_fraction=0.05)
    cfg = ControllerConfig(pad, KP, slew_rate=FAST, targets=TriggerScale(30e-6, 40.0))
    bound = max_force_within_model(2.0, 1.33, pad)
    assert 20.0 < bound < 40.0
    ctl = TeleopController(cfg)
    ctl.step(0.0, None)
    cmd = ctl.step(0.001, inputs(0.001))
    assert cmd.reason is CommandReason.DEPTH_CONTROL
    assert cmd.model_limited
    assert math.isfinite(cmd.force)
    assert cmd.force == bound
    assert cmd.requested > bound  # what the law asked for, beyond the bound
    r = depth_for_force(cmd.force, 0.1, 2.0, 1.33, sander=pad, preston=KP)  # within it
    assert r.compression == pytest.approx(pad.max_compression, rel=1e-9)
    # Constant-force mode is clamped too; a lighter request is not.
    cmd = ctl.step(0.002, inputs(0.002, mode=Mode.FORCE))
    assert (cmd.force, cmd.model_limited) == (bound, True)
    cmd = ctl.step(0.003, inputs(0.003, mode=Mode.FORCE, trigger=0.25))
    assert (cmd.force, cmd.model_limited) == (10.0, False)


def test_the_models_bound_leaves_the_watchdog_and_the_slew_limit_alone() -> None:
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009, max_compression_fraction=0.05)
    cfg = ControllerConfig(pad, KP, slew_rate=1000.0, targets=TriggerScale(30e-6, 40.0))
    bound = max_force_within_model(2.0, 1.33, pad)
    ctl = TeleopController(cfg)
    ctl.step(0.0, None)
    forces = []
    for k in range(1, 60):
        t = 0.001 * k
        cmd = ctl.step(t, inputs(t))
        assert cmd.model_limited
        assert math.isfinite(cmd.force)
        assert cmd.force <= bound
        forces.append(cmd.force)
    steps = [b - a for a, b in itertools.pairwise(forces)]
    assert max(steps) <= 1000.0 * 0.001 + 1e-12  # rises at the slew rate, to the bound
    assert forces[-1] == bound
    stale = ctl.step(1.0, inputs(0.5))
    assert stale.reason is CommandReason.STALE_INPUT
    assert stale.force == 0.0
    assert not stale.model_limited
    nan = ctl.step(1.001, inputs(1.001, k1=math.nan))
    assert nan.reason is CommandReason.INVALID_INPUT
    assert nan.force == 0.0


def test_the_law_is_bound_once_per_controller(monkeypatch: pytest.MonkeyPatch) -> None:
    from teleosand.control import controller as module

    built: list[object] = []

    class Counting(module.BoundLaw):
        __slots__ = ()

        def __init__(self, *args: object, **kw: object) -> None:
            built.append(args)
            super().__init__(*args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(module, "BoundLaw", Counting)
    ctl = TeleopController(config(slew_rate=FAST, width="thesis"))
    ctl.step(0.0, None)
    for k in range(1, 20):
        t = 0.01 * k
        cmd = ctl.step(t, inputs(t, trigger=0.5 + 0.02 * k))
        r = force_for_depth(
            (0.5 + 0.02 * k) * ctl.config.targets.max_depth, 0.1, 2.0, 1.33, math.pi / 2,
            sander=PAD, preston=KP, width="thesis",
        )  # fmt: skip
        assert cmd.force == r.force
    assert len(built) == 1
    # the per-tick check of the thesis's width still refuses a saddle, as the free function does
    cmd = ctl.step(0.3, inputs(0.3, k2=-1.0))
    assert cmd.reason is CommandReason.INVALID_INPUT
    assert "width" in cmd.detail
