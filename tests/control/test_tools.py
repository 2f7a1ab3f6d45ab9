"""The controller with tools other than the round orbital sander.

The flat part's forces are checked against the closed form of Preston's law written out here
(``F = h v_l w / (k_p v)``, the abrasive speed ``v`` of each kind computed in the test), the
others against the tool law called with the angles worked out by hand, and the frame
handling against invariance under a turn of the whole scene.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.control import (
    CommandReason,
    ControlInputs,
    ControllerConfig,
    Mode,
    TeleopController,
    TriggerScale,
)
from teleosand.errors import InvalidParameterError
from teleosand.files.controller import parse_controller_config
from teleosand.files.presets import load_preset
from teleosand.removal import (
    BeltMotion,
    OrbitalMotion,
    RectangularPad,
    RotaryMotion,
    RoundPad,
    Tool,
    ToolLaw,
)

from .helpers import KP, PAD, inputs

FAST = 1e9  # N/s: no slew limit in these checks
PALM = Tool(RectangularPad(0.114, 0.102), OrbitalMotion(0.0012, 1200.0), 672e3, 0.009)
BELT = Tool(RectangularPad(0.15, 0.075), BeltMotion(5.0), 672e3, 0.009)
DISK = Tool(RoundPad(0.0625), RotaryMotion(250.0), 672e3, 0.009)
TARGETS = TriggerScale(2e-6, 60.0)


def steady(cfg: ControllerConfig, u: ControlInputs, n: int = 3) -> list:
    ctl = TeleopController(cfg)
    ctl.step(0.0, None)
    return [ctl.step(0.001 * k, _at(u, 0.001 * k)) for k in range(1, n + 1)]


def _at(u: ControlInputs, t: float) -> ControlInputs:
    from dataclasses import replace

    return replace(u, stamp=t)


def flat(velocity: tuple[float, float], **kw: object) -> ControlInputs:
    return inputs(velocity=velocity, k1=0.0, k2=0.0, k2_direction=(1.0, 0.0), **kw)


def test_a_sander_and_its_round_orbital_tool_command_the_same_forces() -> None:
    a = ControllerConfig(PAD, KP, slew_rate=FAST)
    b = ControllerConfig(Tool.from_sander(PAD), KP, slew_rate=FAST)
    assert a == b
    assert a.tool == Tool.from_sander(PAD)
    assert a.sander == PAD
    rng = np.random.default_rng(3)
    for _ in range(20):
        k1 = float(rng.uniform(-3.0, 5.0))
        k2 = float(rng.uniform(-3.0, k1))
        angle = float(rng.uniform(-math.pi, math.pi))
        u = inputs(velocity=(0.1 * math.cos(angle), 0.1 * math.sin(angle)), k1=k1, k2=k2)
        fa = [c.force for c in steady(a, u)]
        fb = [c.force for c in steady(b, u)]
        assert fa == fb


def test_the_sander_of_another_tool_is_refused_with_the_reason() -> None:
    cfg = ControllerConfig(PALM, KP)
    with pytest.raises(InvalidParameterError, match="round orbital sander") as err:
        _ = cfg.sander
    # the tool in words, not its dataclass's repr, and what to choose instead
    text = str(err.value)
    assert "'a 114 x 102 mm rectangular orbital pad'" in text, text
    assert "Tool(" not in text, text
    assert "thesis-curved" in text, text
    assert cfg.pad_radius is None
    assert ControllerConfig(DISK, KP).pad_radius == 0.0625


def test_the_thesis_width_and_a_held_orientation_need_the_right_pad() -> None:
    with pytest.raises(InvalidParameterError, match="round pad"):
        ControllerConfig(BELT, KP, width="thesis")
    with pytest.raises(InvalidParameterError, match="no orientation"):
        ControllerConfig(PAD, KP, pad_orientation=0.3)
    with pytest.raises(InvalidParameterError, match="Tool or a Sander"):
        ControllerConfig("pad", KP)  # type: ignore[arg-type]


@pytest.mark.parametrize("angle", [0.0, 0.4, math.pi / 2])
def test_palm_sander_on_a_flat_part_presses_the_closed_form_force(angle: float) -> None:
    tool = Tool(RectangularPad(0.114, 0.102, angle), PALM.kind, 672e3, 0.009)
    cfg = ControllerConfig(tool, KP, slew_rate=FAST, targets=TARGETS, max_force=60.0)
    cmd = steady(cfg, flat((0.1, 0.0)))[-1]
    # width across the travel of a rectangle at ``angle`` to it: the projection of its sides
    w = 0.114 * abs(math.sin(angle)) + 0.102 * abs(math.cos(angle))
    expected = 2e-6 * 0.1 * w / (1.362e-9 * 0.0012 * 1200.0)
    assert cmd.reason is CommandReason.DEPTH_CONTROL
    assert cmd.force == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize(("vx", "sign"), [(0.1, 1.0), (-0.1, -1.0)])
def test_a_held_belt_is_faster_travelling_with_the_belt_than_against_it(
    vx: float, sign: float
) -> None:
    # the belt's length axis held along +x of the part; travel along +x or -x
    cfg = ControllerConfig(
        BELT, KP, slew_rate=FAST, targets=TARGETS, max_force=60.0, pad_orientation=0.0
    )
    cmd = steady(cfg, flat((vx, 0.0)))[-1]
    v = abs(5.0 + sign * 0.1)  # |v_b b + v_l t|: the belt's and the travel's velocities
    expected = 2e-6 * 0.1 * 0.075 / (1.362e-9 * v)
    assert cmd.force == pytest.approx(expected, rel=1e-9)


def test_a_belt_at_a_fixed_angle_to_the_travel_is_the_same_either_way() -> None:
    cfg = ControllerConfig(BELT, KP, slew_rate=FAST, targets=TARGETS, max_force=60.0)
    ahead = steady(cfg, flat((0.1, 0.0)))[-1].force
    back = steady(cfg, flat((-0.1, 0.0)))[-1].force
    assert ahead == pytest.approx(back, rel=1e-12)
    assert ahead == pytest.approx(2e-6 * 0.1 * 0.075 / (1.362e-9 * 5.1), rel=1e-9)


def test_a_held_pad_on_a_curved_part_is_the_tool_law_at_the_angle_to_the_travel() -> None:
    held = 0.7  # rad: the pad's length axis from the part's x axis
    cfg = ControllerConfig(PALM, KP, slew_rate=FAST, targets=TARGETS, pad_orientation=held)
    k2_angle, travel = 0.3, 2.0  # the k2 direction and the travel, from the part's x axis
    u = inputs(
        velocity=(0.08 * math.cos(travel), 0.08 * math.sin(travel)),
        k1=3.0,
        k2=-1.5,
        k2_direction=k2_angle,
    )
    cmd = steady(cfg, u)[-1]
    turned = Tool(RectangularPad(0.114, 0.102, held - travel), PALM.kind, 672e3, 0.009)
    r = ToolLaw(turned, KP, beyond_model="flag").force_for_depth(
        2e-6, 0.08, 3.0, -1.5, travel - k2_angle
    )
    assert cmd.force == pytest.approx(float(r.force), rel=1e-12)


@pytest.mark.parametrize("tool", [PALM, BELT, DISK], ids=["palm", "belt", "disk"])
def test_turning_the_whole_scene_leaves_the_force(tool: Tool) -> None:
    held = 0.2 if isinstance(tool.shape, RectangularPad) else None
    cfg = ControllerConfig(tool, KP, slew_rate=FAST, targets=TARGETS, pad_orientation=held)

    def force(turn: float) -> float:
        d, v = 0.4 + turn, 1.1 + turn
        c = ControllerConfig(
            tool,
            KP,
            slew_rate=FAST,
            targets=TARGETS,
            pad_orientation=None if held is None else held + turn,
        )
        u = inputs(velocity=(0.1 * math.cos(v), 0.1 * math.sin(v)), k1=2.5, k2=-1.0,
                   k2_direction=d)  # fmt: skip
        return steady(c, u)[-1].force

    assert cfg.tool == tool
    base = force(0.0)
    assert base > 0.0
    for turn in (0.9, -2.5, math.pi):
        assert force(turn) == pytest.approx(base, rel=1e-9)


def test_another_tool_is_held_below_its_compression_bound() -> None:
    # flat part, whole pad in contact: compression F / (s A); the bound is s * 4.5 mm * A
    cfg = ControllerConfig(
        PALM, KP, slew_rate=FAST, targets=TriggerScale(1e-3, 9000.0), max_force=9000.0
    )
    cmds = steady(cfg, flat((0.1, 0.0)))
    bound = 672e3 / 0.009 * 0.0045 * 0.114 * 0.102
    cmd = cmds[-1]
    assert cmd.model_limited
    assert cmd.force <= bound
    assert cmd.force == pytest.approx(bound, rel=1e-5)
    # constant-force mode meets the same bound
    cmd = steady(cfg, flat((0.1, 0.0), mode=Mode.FORCE))[-1]
    assert cmd.model_limited
    assert cmd.force == pytest.approx(bound, rel=1e-5)


@pytest.mark.parametrize("tool", [PALM, BELT, DISK], ids=["palm", "belt", "disk"])
def test_a_part_end_under_another_tool_is_off_part(tool: Tool) -> None:
    cfg = ControllerConfig(tool, KP, slew_rate=FAST, targets=TARGETS)
    reach = 0.5 * math.hypot(0.15, 0.075) if tool is BELT else None
    reach = reach or (0.5 * math.hypot(0.114, 0.102) if tool is PALM else 0.0625)
    near = steady(cfg, flat((0.1, 0.0), edge_distance=0.99 * reach, edge_normal=(1.0, 0.0)))
    assert near[-1].reason is CommandReason.OFF_PART
    assert "round orbital" in near[-1].detail
    far = steady(cfg, flat((0.1, 0.0), edge_distance=1.01 * reach, edge_normal=(1.0, 0.0)))
    assert far[-1].reason is CommandReason.DEPTH_CONTROL


def test_a_rotary_tool_measured_slower_is_pressed_harder_down_to_the_floor() -> None:
    cfg = ControllerConfig(DISK, KP, slew_rate=FAST, targets=TARGETS)
    nominal = steady(cfg, flat((0.1, 0.0)))[-1].force
    slower = steady(cfg, flat((0.1, 0.0), orbital_speed=225.0))[-1].force
    # flat part: F = h v_l w / (k_p v-bar), v-bar = (2/3) omega R: force ~ 1 / omega
    assert nominal == pytest.approx(2e-6 * 0.1 * 0.125 / (1.362e-9 * 2 / 3 * 250 * 0.0625))
    assert slower == pytest.approx(nominal * 250.0 / 225.0, rel=1e-12)
    stalled = steady(cfg, flat((0.1, 0.0), orbital_speed=90.0))[-1]
    assert stalled.reason is CommandReason.SANDER_STALLED


def test_a_belt_has_no_orbital_speed_to_measure() -> None:
    cfg = ControllerConfig(BELT, KP, slew_rate=FAST, targets=TARGETS)
    assert cfg.drive_speed is None
    cmd = steady(cfg, flat((0.1, 0.0), orbital_speed=300.0))[-1]
    assert cmd.reason is CommandReason.INVALID_INPUT
    assert "belt" in cmd.detail


def test_the_config_file_takes_a_tool_preset_a_tool_table_and_an_orientation() -> None:
    cfg = parse_controller_config('preset = "belt-75"\npad_orientation = "90deg"')
    assert cfg.tool == load_preset("belt-75").tool
    assert cfg.pad_orientation == pytest.approx(math.pi / 2)
    cfg = parse_controller_config(
        '[tool]\nshape = "square"\nside = "100mm"\nkind = "rotary"\n'
        'spindle_speed = "2000rpm"\npad_modulus = "672kPa"\npad_thickness = "9mm"\n'
    )
    assert cfg.tool.shape == RectangularPad(0.1, 0.1)
    assert cfg.preston == load_preset("thesis-curved").preston
    with pytest.raises(InvalidParameterError, match=r"c.toml: pad_orientation"):
        parse_controller_config('pad_orientation = "10deg"', source="c.toml")
    with pytest.raises(InvalidParameterError, match=r"c.toml: width"):
        parse_controller_config('preset = "palm-quarter-sheet"\nwidth = "thesis"', source="c.toml")
    with pytest.raises(InvalidParameterError, match=r"c.toml: tool.diameter"):
        parse_controller_config('[tool]\nshape = "round"\nkind = "rotary"', source="c.toml")
