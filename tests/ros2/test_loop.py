"""The ROS 2 controller and plant in a closed loop over DDS, against the controller offline.

Each test runs the plant, the controller (recording the session as bags) and scripted
probes as separate processes on a random DDS domain, loopback only. The checks tie them
together: what the probe received on the wire is what the controller's bag says it sent,
the Joy the controller took is what the probe published, and the bag replayed through the
controller offline (``teleosand replay``) gives the same commands. A DDS monitor lists the
topics, types and QoS on the domain.
"""

from __future__ import annotations

import json
import math
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from .conftest import Dds

pytestmark = pytest.mark.ros2

RATE = 200.0  # Hz, the controller's loop in these tests
TRIP = 2.0 / RATE + 0.005  # the watchdog trips in the first tick after the age, +5 ms
PART = "variable-curvature-depth"
REST, FULL = 1.0, -1.0  # joy_node's trigger axis: released, fully pulled
MAX_AGE = 0.1  # s, the controller's default watchdog age


def joy(stick: float = 0.0, trigger: float = 0.0, mode: bool = False) -> list[Any]:
    raw = REST + trigger * (FULL - REST)
    return [[-stick, 0.0, 1.0, 0.0, 0.0, raw], [0, 0, int(mode), 0]]


def read_bag(path: Path) -> dict[str, list[tuple[int, Any]]]:
    """Every message of a bag by topic: ``(log time ns, message)``."""
    from rosbags.highlevel import AnyReader

    out: dict[str, list[tuple[int, Any]]] = {}
    with AnyReader([path]) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return out


def ns(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def start_loop(
    dds: Dds, *controller_args: str, storage: str = "mcap", namespace: str = "/"
) -> dict[str, Path]:
    bags = {"ros1": dds.tmp / "session.bag", "ros2": dds.tmp / f"session-{storage}"}
    ns_args = ["-r", f"__ns:={namespace}"]
    dds.teleosand("plant", "ros2-plant", "--ros-args", "-p", "rate:=200Hz", *ns_args)
    dds.teleosand(
        "controller", "ros2-node", "--part", PART, "--bag", str(bags["ros1"]),
        "--bag", str(bags["ros2"]), "--bag-storage", storage,
        "--ros-args", "-p", f"rate:={RATE:g}Hz", *ns_args, *controller_args,
    )  # fmt: skip
    return bags


def replay(dds: Dds, bag: Path) -> dict[str, Any]:
    done = dds.run("replay", str(bag), "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    summary: dict[str, Any] = json.loads(done.stdout)
    print(f"replay {bag.name}: {summary}")
    return summary


WIRE = {
    "/force_setpoint": "WrenchStamped",
    "/force_setpoint_scalar": "Float32",
    "/tool_twist_cmd": "TwistStamped",
    "/teleosand_controller/status": "String",
}


def test_closed_loop_over_dds_matches_the_controller_offline(dds: Dds) -> None:
    bags = start_loop(dds)
    script = [
        [0.0, *joy(trigger=0.0)],  # hover
        [0.5, *joy(stick=1.0, trigger=1.0)],  # depth control along +x
        [1.5, *joy(stick=-1.0, trigger=1.0)],  # and back
        [2.4, *joy(trigger=1.0, mode=True)],  # mode button: constant force
        [2.6, *joy(trigger=0.5)],
        [3.4, *joy(trigger=0.7, mode=True)],  # and back to depth control
        [3.6, *joy(stick=0.6, trigger=0.7)],
    ]
    probe, out = dds.probe(
        {
            "duration": 4.5,
            "joy": {"topic": "/joy", "rate": 50, "script": script},
            "record": {**WIRE, "/tool_twist": "TwistStamped"},
            "wait_for": ["/force_setpoint", "/teleosand_controller/status", "/tool_twist"],
        }
    )
    dds.wait_line(probe, "started")
    # A DDS monitor's view of the domain, from the builtin topics.
    listing = dds.run("dds-topics", "--wait", "1s", "--json")
    time.sleep(0.5)
    # A subscriber that joins late: it hears the loop from its first sample on, nothing older.
    late, late_out = dds.probe(
        {"duration": 1.0, "record": {"/force_setpoint": "WrenchStamped"},
         "wait_for": ["/force_setpoint"]},
        name="late",
    )  # fmt: skip
    t_late = time.time_ns()
    dds.wait_exit(late, 30.0)
    dds.wait_exit(probe, 30.0)
    dds.stop(dds.procs[1])  # the controller: SIGINT closes its bags
    assert dds.procs[1].popen.returncode == 0, dds.procs[1].text()
    data = json.loads(out.read_text(encoding="utf-8"))
    wire = data["records"]

    # 0. What a DDS monitor sees: ROS 2 topic and type names and rclcpp's QoS profiles.
    assert listing.returncode == 0, listing.stderr
    endpoints = json.loads(listing.stdout)
    print("DDS monitor (DCPSPublication, DCPSSubscription):")
    for e in endpoints:
        print(f"  {e['kind']:<12} {e['topic']:<28} {e['ros_type']:<32} {e['reliability']}, "
              f"{e['durability']}, keep last {e['depth']}")  # fmt: skip
    seen = {
        (e["kind"], e["topic"], e["ros_type"], e["reliability"], e["durability"], e["depth"])
        for e in endpoints
    }
    assert all(e["type_name"] == e["ros_type"].replace("/msg/", "::msg::dds_::") + "_"
               for e in endpoints)  # fmt: skip
    reliable, best_effort = ("reliable", "volatile", 10), ("best effort", "volatile", 5)
    wrench, twist, pose = (f"geometry_msgs/msg/{t}" for t in ("WrenchStamped", "TwistStamped",
                                                              "PoseStamped"))  # fmt: skip
    expected = [
        # the controller: outputs with the default profile, inputs with sensor data
        ("publisher", "rt/force_setpoint", wrench, *reliable),
        ("publisher", "rt/force_setpoint_scalar", "std_msgs/msg/Float32", *reliable),
        ("publisher", "rt/tool_twist_cmd", twist, *reliable),
        ("publisher", "rt/teleosand_controller/status", "std_msgs/msg/String", *reliable),
        ("subscription", "rt/joy", "sensor_msgs/msg/Joy", *best_effort),
        ("subscription", "rt/tool_twist", twist, *best_effort),
        ("subscription", "rt/tool_pose", pose, *best_effort),
        ("subscription", "rt/force_measured", wrench, *best_effort),
        # the plant: measurements as a driver publishes them, commands reliable
        ("publisher", "rt/tool_twist", twist, *best_effort),
        ("publisher", "rt/tool_pose", pose, *best_effort),
        ("publisher", "rt/force_measured", wrench, *best_effort),
        ("subscription", "rt/tool_twist_cmd", twist, *reliable),
        ("subscription", "rt/force_setpoint_scalar", "std_msgs/msg/Float32", *reliable),
        # the operator's joy
        ("publisher", "rt/joy", "sensor_msgs/msg/Joy", *reliable),
    ]
    for endpoint in expected:
        assert endpoint in seen, endpoint

    # 1. What went out on the wire is what the node's bag says it sent, tick by tick.
    recorded = read_bag(bags["ros2"])
    sent = {ns(m.header): m.wrench.force.z for _, m in recorded["/force_setpoint"]}
    wrench = wire["/force_setpoint"]
    assert len(wrench) > 0.9 * RATE * 4.5, len(wrench)
    for row in wrench:
        assert row[1] in sent, "a setpoint the node did not record"
        assert (row[2], row[3], row[4], row[5]) == (0.0, 0.0, sent[row[1]], "tool")
    commands = {ns(m.header): m for _, m in recorded["/tool_twist_cmd"]}
    for row in wire["/tool_twist_cmd"]:
        m = commands[row[1]]
        assert [row[2], row[3], row[5]] == [m.twist.linear.x, m.twist.linear.y, "part"]
    scalars = np.float32([r[2] for r in wire["/force_setpoint_scalar"]])
    assert set(scalars) <= set(np.float32(list(sent.values())))

    # 2. The Joy the node took is the probe's, and the twist the plant's, stamped by it.
    published = {j[0]: j for j in data["joy"]}
    taken = recorded["/joy"]
    assert len(taken) > 0.9 * len(published)
    for t, m in taken:
        stamp = ns(m.header)
        assert stamp in published
        assert stamp <= t
        assert list(m.axes) == [float(np.float32(a)) for a in published[stamp][1]]
        assert list(m.buttons) == published[stamp][2]
    for _, m in recorded["/tool_twist"]:
        assert m.header.frame_id == "part"

    # 3. Offline, the recorded inputs through a fresh controller: the same commands, in
    #    either bag format.
    for kind in ("ros1", "ros2"):
        r = replay(dds, bags[kind])
        assert r["ticks"] == len(sent)
        assert r["force_differences"] == 0
        assert r["velocity_differences"] == 0
        assert {"hover", "depth-control", "constant-force"} <= set(r["reasons"])
    statuses = [json.loads(s[2]) for s in wire["/teleosand_controller/status"]]
    assert {"depth-control", "constant-force", "hover"} <= {s["reason"] for s in statuses}

    # 4. The late subscriber: everything it got was sent after it was started, and from its
    #    first sample on it missed nothing.
    late_data = json.loads(late_out.read_text(encoding="utf-8"))
    late_rows = late_data["records"]["/force_setpoint"]
    first = late_rows[0][1]
    joined = (late_rows[0][0] - late_data["created_ns"]) * 1e-9
    print(f"late subscriber: first setpoint {joined * 1e3:.0f} ms after its participant was "
          f"made; {len(late_rows)} setpoints")  # fmt: skip
    assert joined < 2.0
    assert first >= t_late
    after = sorted(s for s in sent if first <= s <= late_rows[-1][1])
    assert [r[1] for r in late_rows] == after


def test_the_watchdog_lifts_the_pad_when_the_plant_dies(dds: Dds) -> None:
    # In a namespace, with the operator's Joy remapped from elsewhere: ROS 2 names as rcl
    # resolves them, on a sqlite3 bag.
    bags = start_loop(
        dds, "-p", "mode:=force", "-r", "joy:=/operator/joy", storage="sqlite3", namespace="/cell1"
    )
    probe, out = dds.probe(
        {
            "duration": 7.0,
            "joy": {"topic": "/operator/joy", "rate": 50, "script": [[0.0, *joy(trigger=1.0)]]},
            # started once the plant publishes too: the loop is closed before the clock runs
            "record": {
                "/cell1/force_setpoint": "WrenchStamped",
                "/cell1/tool_twist": "TwistStamped",
            },
            "wait_for": ["/cell1/force_setpoint", "/cell1/tool_twist"],
        }
    )
    dds.wait_line(probe, "started")
    time.sleep(2.0)
    dds.stop(dds.procs[0], signal.SIGKILL)  # the plant dies: its twist falls silent
    time.sleep(1.0)
    again = dds.teleosand(
        "plant-again", "ros2-plant", "--ros-args", "-p", "rate:=200Hz", "-r", "__ns:=/cell1"
    )
    dds.wait_line(again, "started")
    dds.wait_exit(probe, 30.0)
    dds.stop(dds.procs[1])
    recorded = read_bag(bags["ros2"])
    assert "/operator/joy" in recorded
    data = json.loads(out.read_text(encoding="utf-8"))
    wire = data["records"]["/cell1/force_setpoint"]

    twist = [(t, ns(m.header)) for t, m in recorded["/cell1/tool_twist"]]
    taken_at = np.array([t for t, _ in twist])
    gap = int(np.argmax(np.diff(taken_at)))
    t_last, stamp_last = twist[gap]
    t_back = twist[gap + 1][0]
    force = np.array(
        [[ns(m.header), m.wrench.force.z] for _, m in recorded["/cell1/force_setpoint"]]
    )
    before = force[(force[:, 0] > t_last - 0.5e9) & (force[:, 0] <= t_last)]
    assert np.all(before[:, 1] == pytest.approx(18.5)), ("full force before", before[:, 1])
    after = force[force[:, 0] > t_last]
    t_zero = after[after[:, 1] == 0.0][0, 0]
    # The controller's input is as old as the older of twist and pose, both the plant's.
    reaction = (t_zero - stamp_last) * 1e-9
    print(f"last twist stamp -> zero force: {reaction * 1e3:.2f} ms (watchdog age "
          f"{MAX_AGE * 1e3:g} ms)")  # fmt: skip
    assert MAX_AGE < reaction <= MAX_AGE + TRIP + 0.005
    silent = force[(force[:, 0] >= t_zero) & (force[:, 0] < t_back)]
    assert np.all(silent[:, 1] == 0.0), "zero until the twist is back"
    last_joy = data["joy"][-1][0]  # then the operator falls silent too
    back = force[(force[:, 0] > t_back + 0.3e9) & (force[:, 0] <= last_joy)]
    assert len(back) > 0.3 * RATE
    assert np.all(back[:, 1] == pytest.approx(18.5)), "and full force again once it is back"
    # The zero went out on the wire too, and the sqlite3 and ROS 1 bags replay exactly.
    assert any(r[4] == 0.0 and t_zero <= r[1] < t_back for r in wire)
    for kind in ("ros1", "ros2"):
        r = replay(dds, bags[kind])
        assert r["force_differences"] == 0
        assert r["velocity_differences"] == 0
        assert "stale-input" in r["reasons"]
    assert not math.isnan(reaction)
