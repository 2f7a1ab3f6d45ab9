"""Depth control with measured moments or a tilted pad.

The force the controller commands is checked against a direct computation written here: the
spring grid of ``tests/removal/test_tilt.py`` (the pad's potential energy minimised over the
plane of compression) gives the contact at that force and those moments, its width across
the travel is measured on the region's boundary sampled densely, and Preston's law
``h = k_p v F / (v_l w)`` must give back the target depth.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from teleosand.control import (
    CommandReason,
    ControlInputs,
    ControllerConfig,
    ForceCommand,
    Mode,
    TeleopController,
    TriggerScale,
)
from teleosand.errors import InvalidParameterError
from teleosand.files.controller import parse_controller_config
from teleosand.removal import (
    BeltMotion,
    OrbitalMotion,
    RectangularPad,
    RotaryMotion,
    RoundPad,
    Sander,
    Tool,
)
from tests.removal.test_tilt import reference_plane

from .helpers import KP, PAD, inputs

FAST = 1e9
BIG = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)  # thesis-flat: R = 44 mm
TARGETS = TriggerScale(10e-6, 60.0)
PALM = Tool(RectangularPad(0.114, 0.102), OrbitalMotion(0.0012, 1200.0), 672e3, 0.009)


def run(cfg: ControllerConfig, u: ControlInputs, n: int = 3) -> ForceCommand:
    ctl = TeleopController(cfg)
    ctl.step(0.0, None)
    cmd = ctl.step(0.0, replace(u, stamp=0.0))
    for k in range(1, n + 1):
        cmd = ctl.step(0.001 * k, replace(u, stamp=0.001 * k))
    return cmd


def flat(velocity: tuple[float, float] = (0.1, 0.0), **kw: object) -> ControlInputs:
    return inputs(velocity=velocity, k1=0.0, k2=0.0, k2_direction=(1.0, 0.0), **kw)


def grid_width(plane: np.ndarray, lateral: np.ndarray, *, R: float | None,
               rect: tuple[float, float] | None) -> float:  # fmt: skip
    """Extent across the travel of {d + a x + b y > 0} on the face, from its boundary."""
    d, a, b = plane
    if R is not None:
        t = np.linspace(0.0, 2 * math.pi, 400_001)
        rim = np.stack([R * np.cos(t), R * np.sin(t)])
    else:
        L, W = rect  # type: ignore[misc]
        s = np.linspace(-0.5, 0.5, 200_001)
        rim = np.concatenate(
            [np.stack([s * L, np.full_like(s, sgn * W / 2)]) for sgn in (-1, 1)]
            + [np.stack([np.full_like(s, sgn * L / 2), s * W]) for sgn in (-1, 1)],
            axis=1,
        )
    keep = rim[:, d + a * rim[0] + b * rim[1] >= 0.0]
    # where the lift line crosses the face: points of the line inside it
    g = math.hypot(a, b)
    u = np.linspace(-1.0, 1.0, 400_001) * 0.2
    base = -d / g * np.array([a / g, b / g])
    line = base[:, None] + np.outer(np.array([-b / g, a / g]), u)
    inside = (
        line[0] ** 2 + line[1] ** 2 <= R * R
        if R is not None
        else (np.abs(line[0]) <= rect[0] / 2) & (np.abs(line[1]) <= rect[1] / 2)  # type: ignore[index]
    )
    pts = np.concatenate([keep, line[:, inside]], axis=1)
    proj = lateral @ pts
    return float(proj.max() - proj.min())


@pytest.mark.parametrize(
    ("moments", "travel"), [((0.5, -0.3), 0.0), ((-0.9, 0.2), 1.0), ((0.0, 0.7), 2.5)]
)
def test_measured_moments_give_the_depth_on_a_round_pad(
    moments: tuple[float, float], travel: float
) -> None:
    cfg = ControllerConfig(BIG, KP, slew_rate=FAST, targets=TARGETS, moments="measured")
    v_l = 0.1
    u = flat((v_l * math.cos(travel), v_l * math.sin(travel)), moments=moments)
    cmd = run(cfg, u)
    assert cmd.reason is CommandReason.DEPTH_CONTROL
    assert cmd.tilted
    F = cmd.force
    plane = reference_plane(F, *moments, sander=BIG, rectangle=None)
    lateral = np.array([-math.sin(travel), math.cos(travel)])
    w = grid_width(plane, lateral, R=BIG.pad_radius, rect=None)
    depth = 1.362e-9 * BIG.eccentricity * BIG.orbital_speed * F / (v_l * w)
    assert depth == pytest.approx(10e-6, rel=2e-4)
    # and it differs from the level pad's force: the contact has lifted, the moments matter
    level = run(ControllerConfig(BIG, KP, slew_rate=FAST, targets=TARGETS), u)
    assert abs(level.force - F) > 1e-3 * F


def test_measured_moments_on_a_held_rectangular_pad_turn_into_its_frame() -> None:
    held, k2_angle, travel = 0.6, 0.25, -0.4  # rad from the part's x axis
    cfg = ControllerConfig(PALM, KP, slew_rate=FAST, targets=TargetsLow(), moments="measured",
                           pad_orientation=held)  # fmt: skip
    mx, my = 0.3, -0.2  # N m about the part frame's axes
    v_l = 0.05
    u = inputs(velocity=(v_l * math.cos(travel), v_l * math.sin(travel)), k1=0.0, k2=0.0,
               k2_direction=k2_angle, moments=(mx, my), trigger=1.0)  # fmt: skip
    cmd = run(cfg, u)
    assert cmd.tilted
    F = cmd.force
    c, s = math.cos(held), math.sin(held)  # the pad's length axis from the part's x axis
    pad_m = (c * mx + s * my, -s * mx + c * my)
    square = Sander(0.05, 1.0, 1.0, 672e3, 0.009)  # stiffness only: the rectangle is given
    plane = reference_plane(F, *pad_m, sander=square, rectangle=(0.114, 0.102))
    across = travel - held  # the travel from the pad's length axis
    lateral = np.array([-math.sin(across), math.cos(across)])
    w = grid_width(plane, lateral, R=None, rect=(0.114, 0.102))
    depth = 1.362e-9 * 0.0012 * 1200.0 * F / (v_l * w)
    assert depth == pytest.approx(TargetsLow().max_depth, rel=1e-3)


def TargetsLow() -> TriggerScale:  # noqa: N802 - a constant's builder
    return TriggerScale(6e-6, 60.0)


def test_no_moments_is_the_level_law_exactly() -> None:
    level = run(ControllerConfig(BIG, KP, slew_rate=FAST, targets=TARGETS), flat())
    zero = run(
        ControllerConfig(BIG, KP, slew_rate=FAST, targets=TARGETS, moments="measured"),
        flat(moments=(0.0, 0.0)),
    )
    assert zero.force == level.force
    assert not zero.tilted


def test_a_small_held_tilt_on_a_curved_part_is_close_to_the_level_law() -> None:
    base = ControllerConfig(PAD, KP, slew_rate=FAST, targets=TARGETS)
    level = run(base, inputs())
    held = run(replace(base, moments="tilt", tilt=(1e-6, -1e-6)), inputs())
    assert held.tilted
    assert held.force == pytest.approx(level.force, rel=1e-4)
    # about the part's x axis, here the k1 direction: the ellipse shifts along k2; inside
    # the pad it removes as the level one, cut by the rim it does not
    inside = run(replace(base, moments="tilt", tilt=(0.004, 0.0)), inputs())
    assert inside.tilted
    assert inside.force == pytest.approx(level.force, rel=1e-9)
    cut = run(replace(base, moments="tilt", tilt=(0.02, 0.0)), inputs())
    assert cut.tilted
    assert cut.force < 0.9 * level.force


def test_measured_tilt_is_read_each_tick() -> None:
    cfg = ControllerConfig(BIG, KP, slew_rate=FAST, targets=TARGETS, moments="tilt")
    a = run(cfg, flat(tilt=(0.001, 0.0)))
    b = run(cfg, flat(tilt=(0.002, 0.0)))
    assert a.tilted
    assert b.tilted
    assert a.force != b.force
    missing = run(cfg, flat())
    assert missing.reason is CommandReason.INVALID_INPUT
    assert "tilt" in missing.detail


@pytest.mark.parametrize(
    "moments",
    [(math.nan, 0.0), (0.0, math.inf), (-math.inf, 1.0), None, "0.2", (1.0,), (10**400, 0.0)],
)
def test_broken_moments_are_the_safe_state(moments: object) -> None:
    cfg = ControllerConfig(BIG, KP, slew_rate=FAST, targets=TARGETS, moments="measured")
    cmd = run(cfg, flat(moments=moments))
    assert cmd.reason is CommandReason.INVALID_INPUT
    assert cmd.force == 0.0
    assert "moments" in cmd.detail
    assert run(cfg, flat(moments=(0.1, 0.0))).reason is CommandReason.DEPTH_CONTROL


def test_stale_moments_are_the_safe_state() -> None:
    cfg = ControllerConfig(BIG, KP, slew_rate=FAST, targets=TARGETS, moments="measured")
    ctl = TeleopController(cfg)
    ctl.step(0.0, None)
    for k in range(1, 300):
        t = 0.001 * k
        u = flat(moments=(0.1, 0.0), stamp=t, stamps=(("moments", min(t, 0.1)),))
        cmd = ctl.step(t, u)
        if t - 0.1 > cfg.max_input_age:
            assert cmd.reason is CommandReason.STALE_INPUT
            assert "moments" in cmd.detail
            assert cmd.force == 0.0
            break
    else:
        pytest.fail("stale moments never gave the safe state")


@pytest.mark.parametrize("mode", [Mode.FORCE, Mode.DEPTH])
def test_moments_that_tip_the_tool_over_are_the_safe_state(mode: Mode) -> None:
    cfg = ControllerConfig(BIG, KP, slew_rate=FAST, targets=TARGETS, moments="measured")
    # 2 N m over a 44 mm radius: no contact carries it below 45.5 N
    cmd = run(cfg, flat(moments=(2.0, 0.0), trigger=0.5, mode=mode))
    assert cmd.reason is CommandReason.INVALID_INPUT
    assert cmd.force == 0.0
    assert "tip" in cmd.detail
    assert math.isfinite(cmd.requested)


def test_a_depth_the_moments_cannot_remove_falls_back_to_the_level_law_flagged() -> None:
    # a small depth under large moments: below the least depth at these moments
    cfg = ControllerConfig(BIG, KP, slew_rate=FAST, targets=TARGETS, moments="measured")
    cmd = run(cfg, flat(moments=(0.3, 0.0), trigger=0.06))
    assert not cmd.tilted
    assert "tilt:" in cmd.detail
    assert "least average depth" in cmd.detail
    # the level law's force is below the tipping force: the safe state, never a tipped pad
    assert cmd.force == 0.0
    assert cmd.reason is CommandReason.INVALID_INPUT
    # a larger depth the moments cannot remove either: the level law's force, flagged
    cmd = run(cfg, flat(moments=(0.6, -0.4), trigger=0.8))
    level = run(ControllerConfig(BIG, KP, slew_rate=FAST, targets=TARGETS), flat(trigger=0.8))
    assert cmd.reason is CommandReason.DEPTH_CONTROL
    assert not cmd.tilted
    assert cmd.force == level.force
    assert "least average depth" in cmd.detail
    assert "the level law" in cmd.detail


def test_measured_moments_on_a_curved_part_fall_back_to_the_level_law_flagged() -> None:
    cfg = ControllerConfig(PAD, KP, slew_rate=FAST, targets=TARGETS, moments="measured")
    level = run(ControllerConfig(PAD, KP, slew_rate=FAST, targets=TARGETS), inputs())
    cmd = run(cfg, inputs(moments=(0.05, 0.0)))
    assert cmd.reason is CommandReason.DEPTH_CONTROL
    assert not cmd.tilted
    assert "level law" in cmd.detail
    assert cmd.force == level.force


def test_a_tilt_that_compresses_the_pad_beyond_its_bound_is_the_safe_state() -> None:
    pad = Sander(0.044, 0.0047, 350.0, 672e3, 0.009, max_compression_fraction=0.02)
    cfg = ControllerConfig(pad, KP, slew_rate=FAST, targets=TARGETS, moments="tilt",
                           tilt=(0.005, 0.0))  # fmt: skip
    cmd = run(cfg, flat(mode=Mode.FORCE))
    assert cmd.reason is CommandReason.INVALID_INPUT
    assert cmd.force == 0.0
    assert "bound" in cmd.detail


def test_the_tilted_law_needs_a_speed_constant_over_the_pad() -> None:
    disk = Tool(RoundPad(0.0625), RotaryMotion(250.0), 672e3, 0.009)
    with pytest.raises(InvalidParameterError, match="rotary"):
        ControllerConfig(disk, KP, moments="measured")
    spinning = Tool(RoundPad(0.0285), OrbitalMotion(0.0047, 350.0, 20.0), 672e3, 0.009)
    with pytest.raises(InvalidParameterError, match="random-orbital"):
        ControllerConfig(spinning, KP, moments="tilt", tilt=(0.0, 0.001))
    with pytest.raises(InvalidParameterError, match="moments = 'tilt'"):
        ControllerConfig(PAD, KP, tilt=(0.0, 0.001))
    with pytest.raises(InvalidParameterError, match="tilt_x"):
        ControllerConfig(PAD, KP, moments="tilt", tilt=(2.0, 0.0))


def test_a_belt_under_moments_uses_its_own_abrasive_speed() -> None:
    belt = Tool(RectangularPad(0.15, 0.075), BeltMotion(5.0), 672e3, 0.009)
    deep = TriggerScale(40e-6, 60.0)
    cfg = ControllerConfig(belt, KP, slew_rate=FAST, targets=deep, moments="measured")
    v_l = 0.05
    cmd = run(cfg, flat((v_l, 0.0), moments=(0.3, -0.1)))
    assert cmd.tilted
    plane = reference_plane(cmd.force, 0.3, -0.1, sander=BIG, rectangle=(0.15, 0.075))
    w = grid_width(plane, np.array([0.0, 1.0]), R=None, rect=(0.15, 0.075))
    depth = 1.362e-9 * (5.0 + v_l) * cmd.force / (v_l * w)
    assert depth == pytest.approx(40e-6, rel=1e-3)


def test_the_config_file_reads_the_moments_and_a_fixed_tilt() -> None:
    cfg = parse_controller_config('moments = "tilt"\ntilt = ["0.1deg", "-0.2deg"]')
    assert cfg.moments == "tilt"
    assert cfg.tilt == pytest.approx((math.radians(0.1), math.radians(-0.2)))
    assert parse_controller_config('moments = "measured"').moments == "measured"
    with pytest.raises(InvalidParameterError, match=r"c\.toml: moments"):
        parse_controller_config('moments = "guessed"', source="c.toml")
    with pytest.raises(InvalidParameterError, match=r"c\.toml: tilt.*must be absent"):
        parse_controller_config('tilt = ["1deg", "0deg"]', source="c.toml")
