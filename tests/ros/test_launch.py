"""``roslaunch teleosand_ros sim.launch``: master, plant and controller from the launch file,
in the namespace of one cell."""

from __future__ import annotations

import json
import time

import pytest

from .conftest import Ros
from .test_loop import joy, read_record

pytestmark = pytest.mark.ros


def test_the_launch_file_brings_up_the_whole_loop(ros: Ros) -> None:
    record = ros.tmp / "record.jsonl"
    launch = ros.start(
        "roslaunch",
        [
            "roslaunch",
            "-p",
            str(ros.port),  # no master runs yet: roslaunch starts one on this port
            "teleosand_ros",
            "sim.launch",
            "rate:=100Hz",
            "ns:=cell1",
            f"record:={record}",
        ],
    )
    ros.wait(
        lambda: (
            ros.publishes("/cell1/teleosand_controller", "/cell1/force_setpoint")
            and ros.publishes("/cell1/teleosand_plant", "/cell1/tool_twist")
        ),
        30.0,
        "the launch file's nodes",
        launch,
    )
    script = [[0.0, *joy(trigger=0.0)], [0.5, *joy(stick=1.0, trigger=1.0)]]
    probe, out = ros.probe(
        {
            "duration": 5.0,
            "joy": {"topic": "/cell1/joy", "rate": 50, "script": script},
            "record": {
                "/cell1/force_setpoint": "WrenchStamped",
                "/cell1/teleosand_controller/status": "String",
            },
            "wait_for": ["cell1/force_setpoint", "cell1/teleosand_controller/status"],
        }
    )
    ros.wait_line(probe, "started")
    time.sleep(3.0)  # the trigger is pulled, the force is up
    ros.stop(launch)  # SIGINT: roslaunch stops its nodes, and the master it started
    assert not launch.running()
    ros.wait_exit(probe, 30.0)
    wire = json.loads(out.read_text(encoding="utf-8"))["records"]
    reasons = {json.loads(s[2])["reason"] for s in wire["/cell1/teleosand_controller/status"]}
    assert {"hover", "depth-control"} <= reasons, reasons
    forces = [w[4] for w in wire["/cell1/force_setpoint"]]
    # The shutdown hook's zero is the last setpoint, after a pressing one of the same tick.
    assert forces[-2] > 1.0, forces[-5:]
    assert forces[-1] == 0.0, forces[-5:]
    assert wire["/cell1/force_setpoint"][-1][1] == wire["/cell1/force_setpoint"][-2][1]
    rows = read_record(record)
    assert rows
    assert rows[-1]["force"] == forces[-2]
