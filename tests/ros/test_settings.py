"""The ROS nodes' plain-Python parts: parameters, Joy mapping, pacing, status, orbital speed.

None of these needs rospy; they run in the default suite.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from teleosand.control import (
    CommandReason,
    ControlInputs,
    ControllerConfig,
    ForceCommand,
    Mode,
    TeleopController,
)
from teleosand.errors import FieldError, InvalidParameterError
from teleosand.files.controller import parse_controller_config
from teleosand.parts import ConstantCurvaturePart, VariableCurvaturePart
from teleosand.removal import ContactCase, Preston, Sander
from teleosand.ros import (
    ControllerNodeSettings,
    JoyMapping,
    JoyReader,
    MalformedMessageError,
    Pacer,
    PlantNodeSettings,
    controller_config_from_params,
    load_part,
    status_payload,
)
from teleosand.ros.node import RosTeleopController

# ------------------------------------------------------------------ parameters


def test_controller_parameters_default_to_the_documented_values() -> None:
    s = ControllerNodeSettings.from_params({})
    assert s == ControllerNodeSettings()
    assert (s.rate, s.topics.joy, s.topics.twist, s.topics.force_setpoint) == (
        100.0,
        "joy",
        "tool_twist",
        "force_setpoint",
    )
    assert s.topics.orbital_speed == ""
    assert s.velocity_feed == "measured"


def test_controller_parameters_take_units_and_plain_unitless_numbers() -> None:
    s = ControllerNodeSettings.from_params(
        {
            "rate": "0.5kHz",
            "status_rate": "2Hz",
            "velocity_feed": "150ms",
            "operator": {"profile": "ch7", "axis": [0, 2], "travel": "50mm"},
            "joy": {"mode_button": -1, "trigger_axis": 2, "invert_stick": False},
            "topics": {"orbital_speed": "sander/omega"},
            "mode": "force",
        }
    )
    assert s.rate == 500.0
    assert s.status_rate == 2.0
    assert s.velocity_feed == pytest.approx(0.15)
    assert s.axis == (0.0, 1.0)
    assert s.travel == pytest.approx(0.05)
    assert s.profile == "ch7"
    assert s.joy == JoyMapping(trigger_axis=2, invert_stick=False, mode_button=None)
    assert s.topics.orbital_speed == "sander/omega"
    assert s.mode is Mode.FORCE


@pytest.mark.parametrize(
    ("params", "name"),
    [
        ({"rat": 100}, "~rat"),
        ({"topics": {"joystick": "x"}}, "~topics/joystick"),
        ({"rate": "fast"}, "~rate"),
        ({"rate": -1}, "~rate"),
        ({"rate": True}, "~rate"),
        ({"operator": {"profile": "ch9"}}, "~operator/profile"),
        ({"operator": {"axis": [0, 0]}}, "~operator/axis"),
        ({"joy": {"stick_axis": -1}}, "joy/stick_axis"),
        ({"joy": {"trigger_rest": 1.0, "trigger_full": 1.0}}, "joy/trigger_full"),
        ({"mode": "torque"}, "~mode"),
    ],
)
def test_a_bad_parameter_is_named(params: dict[str, object], name: str) -> None:
    with pytest.raises(InvalidParameterError) as info:
        ControllerNodeSettings.from_params(params)
    assert info.value.name == name


def test_the_configuration_keys_are_the_config_files() -> None:
    params = {
        "preset": "thesis-flat",
        "targets": {"max_depth": "5um"},
        "limits": {"max_force": "40N", "slew_rate": "200N/s", "max_slew_gap": "5ms"},
        "watchdog": {"max_input_age": "50ms", "max_future": "2ms", "min_orbital_speed": "50rad/s"},
        "stationary": {"enabled": False},
        "rate": "500Hz",  # the node's own: not the configuration's
    }
    cfg = controller_config_from_params(params)
    text = """preset = "thesis-flat"
targets = {max_depth = "5um"}
[limits]
max_force = "40N"
slew_rate = "200N/s"
max_slew_gap = "5ms"
[watchdog]
max_input_age = "50ms"
max_future = "2ms"
min_orbital_speed = "50rad/s"
[stationary]
enabled = false
"""
    assert cfg == parse_controller_config(text)
    assert cfg.max_input_age == pytest.approx(0.05)
    assert (cfg.max_slew_gap, cfg.max_future, cfg.min_orbital_speed) == (0.005, 0.002, 50.0)
    assert cfg.detector is None


def test_every_parameter_of_the_cues_is_a_ros_parameter() -> None:
    stationary = {
        "command_timeout": "0.3s",
        "rest_command": "1mm/s",
        "moving_speed": "2cm/s",
        "velocity_tau": "30ms",
        "look_ahead": "0.1s",
    }
    cues = controller_config_from_params({"stationary": stationary}).cues
    assert (cues.command_timeout, cues.look_ahead) == (0.3, 0.1)
    assert cues.rest_command == pytest.approx(1e-3)
    assert (cues.moving_speed, cues.velocity_tau) == (pytest.approx(0.02), pytest.approx(0.03))
    with pytest.raises(InvalidParameterError, match="~stationary/velocity_tau"):
        controller_config_from_params({"stationary": {"velocity_tau": "-1s"}})


def test_parameters_override_the_config_file_key_by_key(tmp_path: Path) -> None:
    path = tmp_path / "teleop.toml"
    path.write_text('[limits]\nmax_force = "45N"\nslew_rate = "300N/s"\n', encoding="utf-8")
    cfg = controller_config_from_params({"limits": {"slew_rate": "100N/s"}}, path)
    assert (cfg.max_force, cfg.slew_rate) == (45.0, 100.0)
    with pytest.raises(InvalidParameterError) as info:
        controller_config_from_params({"limits": {"max_forse": 1}})
    assert info.value.name == "~limits/max_forse"
    with pytest.raises(InvalidParameterError, match="~config"):
        controller_config_from_params({}, tmp_path / "missing.toml")


def test_plant_parameters_start_from_a_preset() -> None:
    s = PlantNodeSettings.from_params({})
    assert (s.plant.force_bandwidth, s.plant.delay, s.rate) == (6.0, 0.25, 200.0)
    s = PlantNodeSettings.from_params(
        {"plant": "full", "delay": "100ms", "force_bandwidth": "none", "start": ["10mm", "0mm"]}
    )
    assert s.plant.force_bandwidth is None
    assert s.plant.delay == pytest.approx(0.1)
    assert s.plant.min_force == 2.0
    assert s.start == (0.01, 0.0)
    with pytest.raises(InvalidParameterError, match="~plant"):
        PlantNodeSettings.from_params({"plant": "perfect"})
    with pytest.raises(InvalidParameterError, match="~dealy"):
        PlantNodeSettings.from_params({"dealy": 0.1})


def test_the_part_comes_from_a_scenario_or_a_part_table(tmp_path: Path) -> None:
    assert isinstance(load_part("variable-curvature-depth"), VariableCurvaturePart)
    part_file = tmp_path / "part.toml"
    part_file.write_text(
        '[part]\nkind = "constant"\nlength = "200mm"\nwidth = "50mm"\nkx = "2/m"\nky = "1/m"\n',
        encoding="utf-8",
    )
    assert load_part(str(part_file)) == ConstantCurvaturePart(0.2, 0.05, 2.0, 1.0)
    part_file.write_text('[part]\nkind = "constant"\nlength = "200"\n', encoding="utf-8")
    with pytest.raises(FieldError, match=r"part\.length"):
        load_part(str(part_file))
    with pytest.raises(InvalidParameterError, match="~part"):
        load_part(str(tmp_path / "nothing.toml"))


# ------------------------------------------------------------------ Joy


def test_joy_follows_joy_node_conventions() -> None:
    r = JoyReader(JoyMapping())
    axes = [0.0] * 6
    assert r.read(axes, [0] * 4) == (0.0, 0.0, False)  # trigger axis still at Linux's 0
    axes[5] = 1.0  # released
    assert r.read(axes, [0] * 4)[1] == 0.0
    axes[5] = 0.0  # now 0 means half pulled
    assert r.read(axes, [0] * 4)[1] == 0.5
    axes[0], axes[5] = 1.0, -1.0  # stick pushed left, trigger full
    assert r.read(axes, [0, 0, 1, 0]) == (-1.0, 1.0, True)


def test_joy_clamps_values_at_the_ends_and_passes_nan_on() -> None:
    r = JoyReader(JoyMapping())
    full = -32768 / 32767  # joy_node's scaling of the kernel's most negative value
    stick, trigger, _ = r.read([full, 0, 0, 0, 0, full], [0] * 4)
    assert (stick, trigger) == (1.0, 1.0)
    stick, trigger, _ = r.read([math.nan, 0, 0, 0, 0, math.inf], [0] * 4)
    assert math.isnan(stick)
    assert math.isnan(trigger)


@pytest.mark.parametrize("axis", [1e30, -1e30, 1.5, -1.2])
def test_joy_axes_beyond_their_range_are_refused_not_clamped(
    axis: float, curved_pad: Sander, preston: Preston
) -> None:
    from teleosand.control import PROFILES, StickMapping

    stick, trigger, _ = JoyReader(JoyMapping()).read([axis, 0, 0, 0, 0, axis], [0] * 4)
    assert not -1.0 <= stick <= 1.0  # passed on as broken, not as full stick
    assert not 0.0 <= trigger <= 1.0
    assert StickMapping(PROFILES["ch5"], (-0.1, 0.1)).target(stick) == 0.0  # asks for a stop
    ctl = TeleopController(ControllerConfig(curved_pad, preston))
    cmd = ctl.step(0.0, ControlInputs((0.1, 0.0), 2.0, 1.33, (0.0, 1.0), trigger, Mode.DEPTH, 0.0))
    assert (cmd.reason, cmd.force) == (CommandReason.INVALID_INPUT, 0.0)


def test_a_joy_message_too_short_for_the_mapping_is_malformed() -> None:
    r = JoyReader(JoyMapping())
    with pytest.raises(MalformedMessageError, match="axes"):
        r.read([0.0] * 5, [0] * 4)
    with pytest.raises(MalformedMessageError, match="buttons"):
        r.read([0.0] * 6, [0, 0])
    assert JoyReader(JoyMapping(mode_button=None)).read([0.0] * 6, [])[2] is False


# ------------------------------------------------------------------ pacing, status


def test_the_pacer_keeps_absolute_deadlines_and_skips_missed_ones() -> None:
    now = [100.0]

    def sleep(d: float) -> None:
        assert d > 0.0
        now[0] += d

    p = Pacer(500.0, clock=lambda: now[0], sleep=sleep)
    ticks = [p.wait() for _ in range(3)]
    assert ticks == pytest.approx([100.0, 100.002, 100.004])
    now[0] += 0.0025  # a late tick does not shift the later deadlines
    assert p.wait() == pytest.approx(100.0065)
    assert p.wait() == pytest.approx(100.008)
    now[0] += 0.0101  # a stall of five periods: skip four, do not burst
    assert p.wait() == pytest.approx(100.0181)
    assert p.skipped == 4
    assert p.ticks == 6
    assert p.wait() == pytest.approx(100.020)
    with pytest.raises(InvalidParameterError):
        Pacer(0.0)


def test_status_carries_case_stationary_flag_and_reason() -> None:
    cmd = ForceCommand(
        2.0, 21.5, CommandReason.DEPTH_CONTROL, 21.5, 0.2, ContactCase.PARTIALLY_CONSTRAINED
    )
    s = status_payload(
        cmd,
        threshold=0.5,
        mode=Mode.DEPTH,
        faults=3,
        recent_faults=1,
        last_error=MalformedMessageError("3 axes"),
        ticks=10,
        skipped=1,
    )
    assert s["case"] == "partially-constrained"
    assert s["stationary"] is False
    assert (s["reason"], s["safe"], s["mode"]) == ("depth-control", False, "depth")
    assert s["last_error"] == "MalformedMessageError: 3 axes"
    assert s["faults"] == 3
    assert s["model_limited"] is False
    limited = ForceCommand(2.0, 29.1, CommandReason.CONSTANT_FORCE, 40.0, model_limited=True)
    assert status_payload(
        limited, threshold=0.5, mode=Mode.FORCE, faults=0, recent_faults=0, last_error=None,
        ticks=1, skipped=0,
    )["model_limited"] is True  # fmt: skip


# ------------------------------------------------------------------ orbital speed


def _inputs(stamp: float) -> ControlInputs:
    return ControlInputs((0.1, 0.0), 2.0, 1.33, (0.0, 1.0), 1.0, Mode.DEPTH, stamp)


def test_a_configured_orbital_speed_is_a_required_input(
    curved_pad: Sander, preston: Preston
) -> None:
    cfg = ControllerConfig(curved_pad, preston, slew_rate=1e6)
    measured: list[tuple[float, float] | None] = [None]
    ctl = RosTeleopController(cfg, lambda: measured[0])
    assert ctl.step(0.0, _inputs(0.0)).reason is CommandReason.NO_INPUT
    measured[0] = (0.5 * curved_pad.orbital_speed, 0.0)
    slow = ctl.step(0.01, _inputs(0.01))
    plain = TeleopController(cfg)
    plain.step(0.0, _inputs(0.0))
    nominal = plain.step(0.01, _inputs(0.01))
    assert slow.reason is CommandReason.DEPTH_CONTROL
    assert slow.requested > nominal.requested  # half the orbital speed needs more force
    # The measurement's arrival time counts towards the inputs' age.
    assert ctl.step(0.2, _inputs(0.2)).reason is CommandReason.STALE_INPUT
