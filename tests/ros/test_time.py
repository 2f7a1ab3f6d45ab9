"""The controller node on ROS time (``/use_sim_time``), its status rate, diagnostics and names.

Each test starts a real roscore on a free loopback port; the scripted probe publishes
``/clock`` (paused, running, jumping back) and the operator's Joy and records the node's
topics; the controller's ``~record`` gives every tick's time.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import signal
import time
from typing import Any

import numpy as np
import pytest

from teleosand.ros.status import STATUS_VALUES

from .conftest import Ros
from .test_loop import PART, joy, read_record

pytestmark = pytest.mark.ros

STATUS = "/teleosand_controller/status"
VALUES = "/teleosand_controller/status_values"
T0 = 1000.0  # s, ROS time of the probe's first /clock message


def distinct_steps(ts: list[float]) -> np.ndarray[Any, np.dtype[np.float64]]:
    return np.diff(np.asarray(ts, dtype=float))


def test_on_sim_time_the_loop_waits_for_the_clock_and_ticks_once_per_period(ros: Ros) -> None:
    record = ros.tmp / "record.jsonl"
    ros.roscore()
    ros.set_param("/use_sim_time", True)
    ros.plant("_rate:=200Hz")
    controller = ros.controller("_rate:=100Hz", f"_part:={PART}", f"_record:={record}")
    ros.wait_line(controller, "on ROS time (/clock)")
    script = [[0.0, *joy(trigger=0.0)], [2.0, *joy(stick=0.5, trigger=1.0)]]
    clock = {
        "rate": 250,
        "start": T0,
        # 1 s without /clock, 1.5 s paused at T0, then ROS time at half the wall's speed
        # (2 ms per message at 250 Hz), a jump back to 500 s, and on again.
        "script": [[1.0, 0.0], [2.5, 0.002], [5.0, "jump", 500.0], [5.01, 0.002]],
    }
    probe, out = ros.probe(
        {
            "duration": 7.0,
            "joy": {"topic": "joy", "rate": 50, "script": script},
            "clock": clock,
            "record": {STATUS: "String"},
        }
    )
    ros.wait_line(probe, "started")
    started = time.monotonic()
    time.sleep(0.9)
    # Before the first /clock message: not one tick (no flood of ticks at time 0).
    assert not record.exists() or read_record(record) == []
    ros.wait_exit(probe, 30.0)
    assert time.monotonic() - started > 6.0
    ros.stop(controller)
    data = json.loads(out.read_text(encoding="utf-8"))
    rows = read_record(record)
    ts = [r["t"] for r in rows]
    assert ts
    assert min(ts) >= 500.0 - 1e-9
    # Paused at T0: one tick at the first message, none while the clock stands still.
    assert sum(1 for t in ts if t == T0) == 1
    before_jump = [t for t in ts if t >= T0]
    after_jump = [t for t in ts if t < T0]
    assert len(before_jump) + len(after_jump) == len(ts)
    # One jump back, then increasing again; every tick a distinct time, a period apart.
    assert sum(1 for d in distinct_steps(ts) if d < 0) == 1
    for segment in (before_jump, after_jump):
        steps = distinct_steps(segment)
        assert len(steps) > 50
        assert np.all(steps > 0.0)
        # The clock moves 2 ms per message: a tick comes at the message that reaches the
        # deadline, or (when a tick was still running) at the next one; the deadlines stay on
        # the grid of 10 ms from the first tick, each taken once.
        k = np.floor((np.asarray(segment) - segment[0]) / 0.01 + 1e-6).astype(int)
        assert np.all(np.diff(k) >= 1)
        assert np.mean(np.diff(k) == 1) > 0.98
        assert np.mean(np.isclose(steps, 0.01, atol=1e-6)) > 0.8, np.round(steps, 6)
    # ~1.25 s of ROS time before the jump (2.5 s of wall at half speed), ~1 s after.
    sent = np.asarray(data["clock"])
    assert len(before_jump) == pytest.approx((sent.max() - T0) / 0.01, abs=3)
    # The watchdog on the same clock as the stamps: the inputs are fresh (not stale).
    reasons = {r["reason"] for r in rows if r["t"] > T0 + 0.2}
    assert "stale-input" not in reasons, reasons
    assert "no-input" not in reasons, reasons
    assert "depth-control" in reasons, reasons
    assert "went back from 1" in controller.text()
    statuses = [json.loads(s[2]) for s in data["records"][STATUS]]
    assert statuses
    assert all(s["t"] >= 500.0 for s in statuses)


def test_status_comes_at_ten_hertz_and_no_message_yet_is_no_fault(ros: Ros) -> None:
    ros.roscore()
    ros.controller("_rate:=100Hz")  # nothing publishes its inputs: no-input throughout
    probe, out = ros.probe(
        {"duration": 6.0, "record": {STATUS: "String"}, "wait_for": [STATUS.lstrip("/")]}
    )
    ros.wait_exit(probe, 30.0)
    rows = json.loads(out.read_text(encoding="utf-8"))["records"][STATUS]
    arrivals = np.asarray([r[0] for r in rows])
    arrivals = arrivals[arrivals > arrivals[0] + 0.5]  # from a steady state on
    rate = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
    assert rate == pytest.approx(10.0, rel=0.02), rate
    statuses = [json.loads(r[2]) for r in rows]
    assert {s["reason"] for s in statuses} == {"no-input"}
    assert all(s["faults"] == 0 and s["last_error"] == "" for s in statuses)


def test_diagnostics_and_the_numeric_status(ros: Ros) -> None:
    ros.roscore()
    ros.plant("_rate:=200Hz")
    ros.controller("_rate:=100Hz", f"_part:={PART}")
    script = [[0.0, *joy(trigger=0.0)], [2.0, *joy(stick=0.5, trigger=1.0)]]
    probe, out = ros.probe(
        {
            "duration": 5.0,
            "joy": {"topic": "joy", "rate": 50, "script": script},
            "record": {
                "/diagnostics": "DiagnosticArray",
                VALUES: "Float32MultiArray",
                STATUS: "String",
            },
            "wait_for": ["diagnostics", VALUES.lstrip("/"), STATUS.lstrip("/")],
        }
    )
    ros.wait_exit(probe, 30.0)
    records = json.loads(out.read_text(encoding="utf-8"))["records"]
    diagnostics = records["/diagnostics"]
    # Once a second, and at each change of level (no-input WARN -> hover OK at the start).
    levels = [d[2][0][0] for d in diagnostics]
    changes = sum(1 for a, b in itertools.pairwise(levels) if a != b)
    span = diagnostics[-1][1] - diagnostics[0][1]
    assert span > 4.0
    assert math.floor(span) <= len(diagnostics) <= math.ceil(span) + 1 + changes, levels
    # WARN before the first input (if the probe was in time to hear it).
    assert all(d[2][0][0] == 1 for d in diagnostics if d[2][0][2] == "no-input")
    # The probe's Joy stops at its end; a status while it still ran:
    pressing = [d[2][0] for d in diagnostics if d[2][0][2] == "depth-control"]
    assert pressing, [d[2][0][2] for d in diagnostics]
    level, name, message, values = pressing[-1]
    assert name == "/teleosand_controller: controller"
    assert level == 0, (level, message)
    for key in ("mode", "reason", "contact case", "force (N)", "age operator (s)", "faults"):
        assert key in values, values
    assert values["mode"] == "depth"
    assert values["contact case"] != "none"
    assert float(values["age operator (s)"]) < 0.1
    assert float(values["tick rate (Hz)"]) == pytest.approx(100.0, rel=0.05)
    assert values["clock"] == "wall"
    jsons = [json.loads(s[2]) for s in records[STATUS]]
    numeric = records[VALUES]
    assert numeric
    labels = numeric[-1][2]
    assert labels == [",".join(STATUS_VALUES)]
    forces = {float(np.float32(s["force"])) for s in jsons}
    by_name = [dict(zip(labels[0].split(","), row[3], strict=True)) for row in numeric]
    assert all(v["force"] in forces for v in by_name)
    pressing = [v for v in by_name if v["force"] > 1.0]
    assert pressing
    assert all(v["mode"] == 0.0 and v["safe"] == 0.0 for v in pressing)
    # Depth control has a contact case; held still (stationary) it has none.
    assert any(v["case"] >= 0 and v["stationary"] == 0.0 for v in pressing)
    assert all(v["case"] == -1 for v in pressing if v["stationary"] == 1.0)
    assert all(0.0 <= v["trigger"] <= 1.0 and math.isfinite(v["speed"]) for v in pressing)


def test_defaults_resolve_in_the_nodes_namespace(ros: Ros) -> None:
    ros.roscore()
    procs = []
    for cell in ("cell1", "cell2"):
        procs.append(ros.plant(f"__ns:=/{cell}", name=f"plant-{cell}"))
        procs.append(ros.controller(f"__ns:=/{cell}", name=f"controller-{cell}"))
    remapped = ros.controller("__ns:=/cell3", "joy:=/gamepad", name="controller-cell3")
    for proc in (*procs, remapped):  # each one's start-up line: its topics are registered
        kind = "plant" if "plant" in proc.name else "controller"
        ros.wait_line(proc, f"teleosand {kind} at")
    state = ros.system_state()
    for cell in ("cell1", "cell2"):
        node = f"/{cell}/teleosand_controller"
        assert state["publishers"][f"/{cell}/force_setpoint"] == [node]
        assert state["publishers"][f"{node}/status"] == [node]
        assert state["publishers"][f"{node}/status_values"] == [node]
        # The plant of the same cell meets the controller without remapping.
        assert f"/{cell}/teleosand_plant" in state["publishers"][f"/{cell}/tool_twist"]
        assert node in state["subscribers"][f"/{cell}/tool_twist"]
    assert "/status" not in state["publishers"]
    assert "/force_setpoint" not in state["publishers"]
    # /diagnostics is the standard shared topic.
    assert len(state["publishers"]["/diagnostics"]) == 3
    # The start-up line names the topics as resolved (after remapping).
    text = procs[1].text()
    assert "/cell1/joy, /cell1/tool_twist" in text
    assert "/cell1/teleosand_controller/status" in text
    assert "/gamepad, /cell3/tool_twist" in remapped.text()
    assert "/cell3/teleosand_controller" in state["subscribers"]["/gamepad"]


def test_a_misspelt_parameter_is_refused_and_does_not_block_the_next_start(ros: Ros) -> None:
    ros.roscore()
    bad = ros.controller("_rat:=100Hz", name="controller-typo")
    ros.wait_exit(bad, 30.0)
    assert bad.popen.returncode == 2
    text = bad.text()
    for part in ("~rat", "did you mean 'rate'", "known: "):
        assert part in text, text[-2000:]
    assert not ros.has_param("/teleosand_controller/rat")
    good = ros.controller("_rate:=100Hz")
    ros.wait(
        lambda: ros.publishes("/teleosand_controller", "/force_setpoint"),
        30.0,
        "the controller to start after the refused one",
        good,
    )
    ros.wait_line(good, "teleosand controller at 100 Hz")


def test_a_refused_nested_parameter_leaves_no_empty_table_to_refuse_the_next_start(
    ros: Ros,
) -> None:
    # `_tool/belt_speed:=5` alone is no tool (a [tool] table needs its shape): refused. Its
    # removal must take the `~tool` namespace it created with it, or the empty table left on
    # the server reads as a [tool] table without a shape and refuses every later start.
    ros.roscore()
    bad = ros.controller("_preset:=belt-75", "_tool/belt_speed:=5m/s", name="controller-tool")
    ros.wait_exit(bad, 30.0)
    assert bad.popen.returncode == 2
    assert "~tool/shape" in bad.text(), bad.text()[-2000:]
    assert not ros.has_param("/teleosand_controller/tool")
    good = ros.controller("_preset:=belt-75")
    ros.wait_line(good, "teleosand controller at 100 Hz", 120.0)


def test_a_recorded_session_played_with_its_clock_gives_fresh_inputs_and_distinct_ticks(
    ros: Ros,
) -> None:
    ros.roscore()
    ros.plant("_rate:=200Hz")
    live = ros.controller("_rate:=100Hz", f"_part:={PART}")
    ros.wait_line(live, "teleosand controller at")
    bag = ros.tmp / "session.bag"
    recorder = ros.start(
        "rosbag-record", ["rosbag", "record", "-O", str(bag), "/joy", "/tool_twist", "/tool_pose"]
    )
    ros.wait(
        lambda: any(
            n.startswith("/record_")
            for ns in ros.system_state()["subscribers"].values()
            for n in ns
        ),
        20.0,
        "rosbag record to subscribe",
        recorder,
    )
    script = [[0.0, *joy(trigger=0.0)], [1.0, *joy(stick=0.5, trigger=1.0)]]
    probe, _ = ros.probe({"duration": 4.0, "joy": {"topic": "joy", "rate": 50, "script": script}})
    ros.wait_exit(probe, 30.0)
    # SIGINT to the group, then wait for the bag: the `rosbag` wrapper can exit before its
    # recorder has renamed `session.bag.active`, and stop() kills what is left of the group
    os.killpg(recorder.pid, signal.SIGINT)
    active = bag.with_name(bag.name + ".active")
    ros.wait(lambda: bag.is_file() and not active.exists(), 20.0, "rosbag to close the bag")
    ros.stop(recorder)
    ros.stop(live)
    ros.stop(ros.procs[1])  # the plant: the bag holds its measurements
    assert bag.is_file()

    ros.set_param("/use_sim_time", True)
    record = ros.tmp / "replayed.jsonl"
    replayed = ros.controller(
        "_rate:=100Hz", f"_part:={PART}", f"_record:={record}", name="replayed"
    )
    ros.wait_line(replayed, "on ROS time (/clock)")
    play = ros.start("rosbag-play", ["rosbag", "play", "--clock", "--hz=500", str(bag)])
    ros.wait_exit(play, 60.0)
    time.sleep(0.5)
    ros.stop(replayed)
    rows = read_record(record)
    ts = np.asarray([r["t"] for r in rows])
    # One tick per 10 ms of the bag's time, each at a time of its own.
    assert len(np.unique(ts)) == len(ts)
    assert np.all(np.diff(ts) > 0.0)
    # Deadlines a loaded machine lets pass are skipped, never made up with a burst.
    k = np.floor((ts - ts[0]) / 0.01 + 1e-6)
    assert np.all(np.diff(k) >= 1)
    assert np.mean(np.diff(k) == 1) > 0.85
    span = ts[-1] - ts[0]
    assert span > 3.0
    assert len(ts) == pytest.approx(span * 100.0, rel=0.12)
    # The bag's inputs are fresh on the bag's clock: no stale input while the Joy lasts
    # (the plant's measurements go on in the bag after the probe's last Joy).
    joys = [r["used"]["joy"] for r in rows if r["used"]["joy"] is not None]
    first, last = min(joys), max(joys)
    reasons = [r["reason"] for r in rows if first <= r["t"] <= last]
    assert reasons
    assert reasons.count("stale-input") == 0, sorted(set(reasons))
    assert reasons.count("depth-control") > 100
