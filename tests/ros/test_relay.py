"""The force-setpoint relay: its decision offline, and a SIGKILLed controller over a roscore.

The acceptance case: the relay forwards the controller's setpoints to a driver that holds
the last force it received (the probe, which records every message), the controller is
SIGKILLed, and the driver must hold zero within the relay's timeout; then the controller
comes back and its setpoints go through again.
"""

from __future__ import annotations

import json
import math
import signal
import sys
import time

import numpy as np
import pytest

from teleosand.cli import build_parser
from teleosand.errors import FieldError, ParameterOutOfRangeError
from teleosand.ros.relay import RelayNodeSettings, SetpointGate

from .conftest import Ros
from .test_loop import joy

TIMEOUT = 0.15  # s, the relay's ~timeout in the ROS test
RELAY_RATE = 200.0  # Hz


# ------------------------------------------------------------------ the decision, offline


def test_fresh_setpoints_go_through_stale_ones_give_zero_and_fresh_ones_again() -> None:
    gate = SetpointGate(timeout=0.15)
    assert (gate.decide(0.0).force, gate.decide(0.0).reason) == (0.0, "no-setpoint")
    assert gate.setpoint(8.55, 1.0).force == 8.55
    assert gate.decide(1.15).force == 8.55  # exactly the timeout old: still fresh
    stale = gate.decide(1.1501)
    assert (stale.force, stale.reason, stale.forwarding) == (0.0, "stale-setpoint", False)
    assert gate.decide(5.0).force == 0.0  # and stays zero while the controller is gone
    back = gate.setpoint(12.0, 5.0)
    assert (back.force, back.reason, back.forwarding) == (12.0, "forward", True)
    assert gate.setpoint(0.0, 5.01).force == 0.0  # the controller's own zero is forwarded


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, -0.5])
def test_a_setpoint_the_pad_cannot_take_gives_zero_until_a_good_one(bad: float) -> None:
    gate = SetpointGate(timeout=0.15)
    gate.setpoint(10.0, 0.0)
    got = gate.setpoint(bad, 0.01)
    assert (got.force, got.reason) == (0.0, "invalid-setpoint")
    assert gate.decide(0.02).force == 0.0  # the last setpoint is the bad one: not the one before
    assert gate.setpoint(10.0, 0.03).force == 10.0


def test_a_silent_heartbeat_gives_zero_even_while_setpoints_arrive() -> None:
    gate = SetpointGate(timeout=0.15, heartbeat_timeout=0.3)
    assert gate.setpoint(5.0, 0.0).reason == "stale-heartbeat"  # none heard yet
    gate.heartbeat(0.0)
    assert gate.setpoint(5.0, 0.1).force == 5.0
    assert gate.setpoint(5.0, 0.31).reason == "stale-heartbeat"
    gate.heartbeat(0.32)
    assert gate.setpoint(5.0, 0.33).force == 5.0


@pytest.mark.parametrize("timeout", [0.0, -0.1, math.nan, math.inf])
def test_the_gate_refuses_a_timeout_that_is_not_a_positive_duration(timeout: float) -> None:
    with pytest.raises(ParameterOutOfRangeError, match="timeout"):
        SetpointGate(timeout)


def test_the_parameters_carry_their_units_and_a_typo_is_refused() -> None:
    s = RelayNodeSettings.from_params(
        {"timeout": "100ms", "rate": "0.5kHz", "topics": {"command_scalar": "/acf/force"}}
    )
    assert (s.timeout, s.rate, s.topics.command_scalar) == (0.1, 500.0, "/acf/force")
    assert RelayNodeSettings.from_params({}).timeout == TIMEOUT
    with pytest.raises(FieldError, match="unit is missing"):
        RelayNodeSettings.from_params({"timeout": 0.15})
    with pytest.raises(FieldError, match="timeuot"):
        RelayNodeSettings.from_params({"timeuot": "150ms"})
    with pytest.raises(FieldError, match="setpoint"):
        RelayNodeSettings.from_params({"topics": {"setpoint": ""}})


def test_the_command_line_has_the_relay() -> None:
    args = build_parser().parse_args(["ros-relay", "--timeout", "150ms", "out:=/acf/force"])
    assert (args.timeout, args.ros_args, args.name) == (
        0.15,
        ["out:=/acf/force"],
        "teleosand_relay",
    )


# ------------------------------------------------------------------ over a real roscore


@pytest.mark.ros
def test_a_sigkilled_controller_leaves_the_holding_driver_at_zero_within_the_timeout(
    ros: Ros,
) -> None:
    ros.roscore()
    ros.plant("_rate:=200Hz")
    relay_argv = [sys.executable, "-m", "teleosand", "ros-relay"]
    relay_args = [f"_timeout:={TIMEOUT * 1e3:g}ms", f"_rate:={RELAY_RATE:g}Hz"]
    relay = ros.start("relay", [*relay_argv, *relay_args])
    controller = ros.controller("_rate:=200Hz", "_mode:=force")  # full trigger: 18.5 N
    ros.wait_line(controller, "teleosand controller at", 60.0)
    probe, out = ros.probe(
        {
            "duration": 9.0,
            "joy": {"topic": "joy", "rate": 50, "script": [[0.0, *joy(trigger=1.0)]]},
            "record": {
                "force_setpoint": "WrenchStamped",
                "force_command": "WrenchStamped",
                "force_command_scalar": "Float32",
            },
            "wait_for": ["force_setpoint", "force_command", "force_command_scalar"],
        }
    )
    ros.wait_line(probe, "started")
    ros.wait_line(relay, "forwarding")
    time.sleep(1.5)
    ros.stop(controller, signal.SIGKILL)
    time.sleep(2.0)
    again = ros.controller("_rate:=200Hz", "_mode:=force", name="controller-again")
    ros.wait_line(again, "teleosand controller at", 60.0)
    ros.wait_exit(probe, 60.0)
    assert relay.running()
    wire = json.loads(out.read_text(encoding="utf-8"))["records"]

    setpoints = np.array([[w[0], w[4]] for w in wire["force_setpoint"]])
    gap = int(np.argmax(np.diff(setpoints[:, 0])))
    t_killed, t_back = setpoints[gap, 0], setpoints[gap + 1, 0]
    assert setpoints[gap, 1] == pytest.approx(18.5), "the controller was pressing when killed"
    driver = np.array([[w[0], w[4]] for w in wire["force_command"]])  # arrival, force.z
    before = driver[(driver[:, 0] > t_killed - 1.0) & (driver[:, 0] <= t_killed + 0.01)]
    assert len(before) > 150
    assert np.all(before[:, 1] == pytest.approx(18.5)), "forwarded"
    last_forwarded = before[-1, 0]
    after = driver[driver[:, 0] > last_forwarded]
    t_zero = after[after[:, 1] == 0.0][0, 0]
    reaction = t_zero - last_forwarded
    print(
        f"controller killed -> zero at the driver: {reaction * 1e3:.0f} ms "
        f"(timeout {TIMEOUT * 1e3:g} ms, relay at {RELAY_RATE:g} Hz)"
    )
    period = 1.0 / RELAY_RATE
    assert TIMEOUT - 0.005 <= reaction <= TIMEOUT + 3 * period + 0.005

    # While the controller is gone the driver gets zero, and keeps getting it at the rate.
    gone = driver[(driver[:, 0] >= t_zero) & (driver[:, 0] < t_back)]
    assert np.all(gone[:, 1] == 0.0)
    assert len(gone) >= 0.8 * RELAY_RATE * (t_back - t_zero), len(gone)
    # A driver that holds the last force holds the zero through a gap; gaps come from this
    # 2-core machine's scheduling while the new controller starts (up to 0.2 s seen).
    assert np.median(np.diff(gone[:, 0])) < 1.5 * period
    scalar = np.array([[s[0], s[2]] for s in wire["force_command_scalar"]])
    held = scalar[scalar[:, 0] < t_back][-1, 1]
    assert held == 0.0, "the scalar driver holds zero too"

    # Back: the new controller's setpoints go through again.
    back = driver[driver[:, 0] > t_back]
    pressing = back[back[:, 1] > 0.0]
    assert len(pressing) > 100
    sent = set(setpoints[setpoints[:, 0] >= t_back, 1])
    assert set(pressing[:, 1]) <= sent, "what goes through is what the controller sent"
    assert np.all(pressing[-100:, 1] == pytest.approx(18.5))  # after the slew-limited ramp
    late = back[(back[:, 0] > pressing[0, 0]) & (back[:, 0] < pressing[-1, 0])]
    assert np.all(late[:, 1] > 0.0), "no zero while fresh setpoints arrive"
