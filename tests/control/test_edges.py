"""The part's ends: the law with the pad over an end, and the safe state beyond the limit."""

from __future__ import annotations

import math

import pytest

from teleosand.control import PROFILES, CommandReason, ForceCommand, Mode, TeleopController
from teleosand.devices.simulated import IdealRobot, SimClock, SimForceUnit
from teleosand.errors import ParameterOutOfRangeError
from teleosand.parts import ConstantCurvaturePart, FlatPart
from teleosand.removal import (
    Edge,
    Sander,
    force_for_depth,
    force_for_depth_at_edge,
    max_force_at_edge,
    max_force_within_model,
)
from teleosand.teleop import TeleopLoop
from teleosand.teleop.operators import DeviceInput, FedOperator
from teleosand.teleop.run import part_curvature

from .helpers import KP, PAD, config, inputs

R = PAD.pad_radius
HALF_PI = 0.5 * math.pi


def _command(distance: float | None, **kw: object) -> ForceCommand:
    ctl = TeleopController(config(slew_rate=1e9, **kw.pop("cfg", {})))  # type: ignore[arg-type]
    ctl.step(0.0, inputs(0.0, edge_distance=distance, **kw))
    return ctl.step(0.001, inputs(0.001, edge_distance=distance, **kw))


@pytest.mark.parametrize("mode", [Mode.DEPTH, Mode.FORCE])
@pytest.mark.parametrize("distance", [0.4 * R - 1e-6, 0.0, -R, -10.0])
def test_beyond_the_overhang_limit_the_pad_lifts(mode: Mode, distance: float) -> None:
    cmd = _command(distance, mode=mode)
    assert cmd.force == 0.0
    assert cmd.reason is CommandReason.OFF_PART
    assert cmd.safe
    assert cmd.fault
    assert "over the end" in cmd.detail


def test_at_rest_off_the_part_no_stationary_force() -> None:
    """Issue: 18.5 N was applied at rest entirely off the part."""
    ctl = TeleopController(config(slew_rate=1e9))
    cmds = [ctl.step(k * 1e-3, inputs(k * 1e-3, velocity=(0.0, 0.0), edge_distance=-R))
            for k in range(300)]  # fmt: skip
    assert all(c.force == 0.0 and c.reason is CommandReason.OFF_PART for c in cmds)
    on = TeleopController(config(slew_rate=1e9))
    last = [on.step(k * 1e-3, inputs(k * 1e-3, velocity=(0.0, 0.0))) for k in range(300)][-1]
    assert last.reason is CommandReason.STATIONARY  # the same ticks on the part press


def test_the_limit_is_the_stated_share_and_is_configurable() -> None:
    assert _command(0.4 * R + 1e-9).reason is CommandReason.DEPTH_CONTROL
    assert _command(0.8 * R - 1e-6, cfg={"max_overhang": 0.1}).reason is CommandReason.OFF_PART
    with pytest.raises(ParameterOutOfRangeError, match="max_overhang"):
        config(max_overhang=1.0)


@pytest.mark.parametrize("distance", [0.9 * R, 0.6 * R, 0.4 * R + 1e-9])
def test_depth_control_uses_the_law_of_the_cut_contact(distance: float) -> None:
    # inputs(): travel along x at 0.1 m/s on the unconstrained part, k2 along y
    cmd = _command(distance)
    want = force_for_depth_at_edge(
        10e-6, 0.1, 2.0, 1.33, HALF_PI, Edge(distance, HALF_PI), sander=PAD, preston=KP
    ).force
    uncut = force_for_depth(10e-6, 0.1, 2.0, 1.33, HALF_PI, sander=PAD, preston=KP).force
    assert cmd.force == pytest.approx(want, rel=1e-12)
    assert cmd.reason is CommandReason.DEPTH_CONTROL
    if distance < 0.7 * R:  # once the end cuts the pressure ellipse the force changes
        assert abs(want / uncut - 1.0) > 1e-3


def test_an_end_that_does_not_reach_the_pad_changes_nothing() -> None:
    assert _command(R) == _command(None)
    assert _command(1.0) == _command(None)


def test_the_normal_decides_the_edge_against_travel() -> None:
    """An end met head on, or one along travel (a pass along the end of the part)."""
    head_on = _command(0.5 * R, edge_normal=(1.0, 0.0))
    assert head_on == _command(0.5 * R)  # None: the normal is along travel
    assert _command(0.5 * R, edge_normal=(-1.0, 0.0)) == head_on  # the end behind the pad
    along = _command(0.5 * R, edge_normal=(0.0, 1.0))  # cuts the width across travel
    want = force_for_depth_at_edge(
        10e-6, 0.1, 2.0, 1.33, HALF_PI, Edge(0.5 * R, 0.0), sander=PAD, preston=KP
    ).force
    assert along.force == pytest.approx(want, rel=1e-12)


def test_the_pad_model_bound_falls_over_the_end() -> None:
    soft = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009, max_compression_fraction=0.012)
    ctl = TeleopController(config(slew_rate=1e9).__class__(soft, KP, slew_rate=1e9))
    u = dict(mode=Mode.FORCE, k1=0.0, k2=0.0, edge_distance=0.45 * R)
    ctl.step(0.0, inputs(0.0, **u))
    cmd = ctl.step(0.001, inputs(0.001, **u))
    bound = max_force_at_edge(0.0, 0.0, Edge(0.45 * R, HALF_PI), soft)
    assert cmd.model_limited
    assert cmd.force == pytest.approx(bound, rel=1e-12)
    assert bound < 0.8 * max_force_within_model(0.0, 0.0, soft)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("edge_distance", math.nan),
        ("edge_distance", "near"),
        ("edge_distance", 10**400),
        ("edge_distance", True),
        ("edge_normal", (10**400, 0)),
        ("edge_normal", (1.0, 1.0)),
        ("edge_normal", (math.nan, 0.0)),
        ("edge_normal", "x"),
    ],
)
def test_a_broken_edge_input_is_invalid(field: str, value: object) -> None:
    kw = {"edge_distance": 0.01, field: value}
    ctl = TeleopController(config())
    cmd = ctl.step(0.0, inputs(0.0, **kw))
    assert cmd.reason is CommandReason.INVALID_INPUT
    assert field in cmd.detail


@pytest.mark.parametrize(
    "part", [FlatPart(0.3, 0.06), ConstantCurvaturePart(0.3, 0.06, 2.0, 1.33)], ids=str
)
def test_the_loop_hands_the_controller_the_end_from_the_robot_position(part: object) -> None:
    clock = SimClock()
    robot = IdealRobot(start=(0.15 + 0.2 * R, 0.0))  # 60 % of the pad over the end
    unit = SimForceUnit(clock, bandwidth=None, min_force=0.0)
    operator = FedOperator(Mode.FORCE, PROFILES["ch5"], (-1.0, 1.0), lambda: robot.position[0])
    loop = TeleopLoop(
        TeleopController(config()),
        robot,
        unit,
        operator,
        lambda t, op: (0.0, 0.0),
        part_curvature(part),  # type: ignore[arg-type]
        part=part,  # type: ignore[arg-type]
    )
    operator.feed(DeviceInput(0.0, None, 1.0, 0.0))
    cmd = loop.tick(0.0)
    assert cmd.reason is CommandReason.OFF_PART
    assert unit.force_on_part == 0.0
