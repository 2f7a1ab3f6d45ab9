"""The node against arm drivers' interfaces: TF inputs, an unstamped base-frame twist, a wrench
on a chosen axis, over a real roscore.

The simulated plant stands in for the arm: it publishes the tool on ``/tf`` in its base frame
(and, on topics the controller does not read, what it really did, in the part frame, for the
checks). The expected values are computed here from those truths, with numpy's interpolation
and scipy's rotations, not with the node's code.
"""

from __future__ import annotations

import json
import math
import os
import signal
import time
import xmlrpc.client
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from teleosand.ros import controller_config_from_params

from .conftest import Ros
from .test_loop import TRIP, joy, read_record

pytestmark = pytest.mark.ros

WINDOW = 0.02  # s, the node's default ~tf_window


def launch(ros: Ros, name: str, *args: str) -> Any:
    """``roslaunch teleosand_ros NAME args`` with the master it starts on the test's port."""
    return ros.start("roslaunch", ["roslaunch", "-p", str(ros.port), "teleosand_ros", name, *args])


def topic_types(ros: Ros) -> dict[str, str]:
    with xmlrpc.client.ServerProxy(ros.master_uri) as m:
        _, _, types = m.getTopicTypes("/pytest")
    return {t: kind for t, kind in types}


def expected_tf_inputs(
    rows: list[dict[str, Any]], poses: list[list[Any]]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position and velocity the node should have read from TF at each row's TF stamp:
    the true position (part frame) interpolated at the stamp, and its difference over the
    window before it. Returns (rows' values, expected values, stamps)."""
    truth = np.array([[p[1], p[2], p[3]] for p in poses])  # stamp, x, y
    truth = truth[np.argsort(truth[:, 0])]
    got, want, stamps = [], [], []
    for r in rows:
        u = r["inputs"]
        if u is None:
            continue
        t1 = r["used"]["twist"]
        if not truth[0, 0] + WINDOW < t1 <= truth[-1, 0]:
            continue
        t0 = t1 - WINDOW
        x1, y1 = (np.interp(t1, truth[:, 0], truth[:, k]) for k in (1, 2))
        x0, y0 = (np.interp(t0, truth[:, 0], truth[:, k]) for k in (1, 2))
        got.append([*u["velocity"]])
        want.append([(x1 - x0) / WINDOW, (y1 - y0) / WINDOW])
        stamps.append(t1)
    return np.array(got), np.array(want), np.array(stamps)


def node_pid(ros: Ros, node: str) -> int:
    """The process id of a node a launch file started, asked of the node itself."""
    code, _, uri = ros._call("lookupNode", "/pytest", node)
    assert code == 1, uri
    with xmlrpc.client.ServerProxy(uri) as node_api:
        code, _, pid = node_api.getPid("/pytest")
    assert code == 1, pid
    return int(pid)


def test_ur_launch_sends_an_unstamped_twist_in_the_base_frame(ros: Ros) -> None:
    """ur_acf.launch with the simulated arm: a part turned 90 degrees about the base's z, so a
    command along the part's x arrives along the base's y, as a ``Twist`` (the type of a UR
    twist_controller's command: a subscriber of another type would get nothing)."""
    record = ros.tmp / "record.jsonl"
    xyz, rpy = [0.4, 0.1, 0.05], [0.0, 0.0, 90.0]
    proc = launch(
        ros,
        "ur_acf.launch",
        "sim:=true",
        f"record:={record}",
        "part_xyz:=['400mm', '100mm', '50mm']",
        "part_rpy:=['0deg', '0deg', '90deg']",
        "acf_force:=acf/force",
    )
    ros.wait(
        lambda: (
            ros.publishes("/teleosand_controller", "/twist_controller/command")
            and ros.publishes("/teleosand_relay", "/acf/force")
            and record.exists()  # opened after the warm-up, before the loop starts
        ),
        40.0,
        "the launch file's nodes",
        proc,
    )
    script = [[0.0, *joy(trigger=0.0)], [0.5, *joy(stick=1.0, trigger=1.0)]]
    probe, out = ros.probe(
        {
            "duration": 4.0,
            "joy": {"topic": "joy", "rate": 50, "script": script},
            "record": {
                "twist_controller/command": "Twist",
                "acf/force": "Float32",
                "sim/tool_pose": "PoseStamped",
            },
            "wait_for": ["twist_controller/command", "acf/force", "sim/tool_pose"],
        }
    )
    ros.wait_line(probe, "started")
    ros.wait_exit(probe, 30.0)
    types = topic_types(ros)
    # A controller that dies leaves the relay beside the ACF, zeroing it (not required="true").
    os.kill(node_pid(ros, "/teleosand_controller"), signal.SIGKILL)
    after, after_out = ros.probe(
        {"duration": 1.5, "record": {"acf/force": "Float32"}, "wait_for": ["acf/force"]},
        name="after",
    )
    ros.wait_exit(after, 30.0)
    records = json.loads(after_out.read_text(encoding="utf-8"))["records"]
    zeros = [f[2] for f in records["acf/force"]]
    ros.stop(proc)
    assert len(zeros) > 100, "the relay kept publishing after the controller died"
    assert set(zeros[-100:]) == {0.0}
    assert types["/twist_controller/command"] == "geometry_msgs/Twist"
    assert types["/acf/force"] == "std_msgs/Float32"
    wire = json.loads(out.read_text(encoding="utf-8"))["records"]
    rows = read_record(record)
    twists = np.array([t[2:] for t in wire["twist_controller/command"]])
    assert len(twists) > 200, "the driver's topic got the commands"
    # In the part frame the stick moves the tool along x only; in the base frame that is y.
    commands = np.array([[*r["velocity_command"], 0.0] for r in rows])
    base = Rotation.from_euler("xyz", rpy, degrees=True).apply(commands)
    assert np.max(twists[:, 1]) > 0.05, "moving along the base's y"
    assert np.max(np.abs(twists[:, 0])) < 1e-12
    assert np.all(twists[:, 2:] == 0.0), "no z, no rotation"
    # Each command on the wire is one of the ticks' commands, rotated (unstamped: by value).
    for v in twists[:, :3]:
        assert np.min(np.linalg.norm(base - v, axis=1)) < 1e-9, v
    # The simulated arm, taking the same Twist in its base frame, moved along the part's x
    # and the controller saw it through TF.
    got, want, _ = expected_tf_inputs(rows, wire["sim/tool_pose"])
    assert len(got) > 200
    assert np.max(want[:, 0]) > 0.05
    np.testing.assert_allclose(got, want, atol=2e-6)
    forces = [f[2] for f in wire["acf/force"]]
    assert max(forces) > 1.0, "the relay forwarded the setpoint to the ACF's topic"
    assert xyz  # the translation only moves the part: the rotation alone turns the command


def test_tf_inputs_give_the_part_frame_motion_and_go_safe_when_tf_stops(ros: Ros) -> None:
    """No twist or pose topic: the tool from TF in a base frame the part is tilted and turned
    in; the velocity the controller sees is the part-frame motion; when the arm's TF stops,
    the force goes to zero within the watchdog age."""
    record = ros.tmp / "record.jsonl"
    pose = [
        "_part_pose/xyz:=['350mm', '-120mm', '80mm']",
        "_part_pose/rpy:=['4deg', '-3deg', '120deg']",
    ]
    ros.roscore()
    plant = ros.plant(
        "_rate:=200Hz",
        "_publish_tf:=true",
        "_topics/twist:=truth_twist",
        "_topics/pose:=truth_pose",
        *pose,
    )
    controller = ros.controller(
        "_rate:=200Hz",
        "_mode:=force",  # constant force: zero only from the watchdog
        "_tool_pose_source:=tf",
        f"_record:={record}",
        "_topics/twist:=not_read",
        "_topics/pose:=not_read_either",
        *pose,
    )
    ros.wait_line(controller, "teleosand controller at", 60.0)
    started = controller.text()
    assert "TF part <- tool" in started, started  # what it reads, not the unread topics
    assert "not_read" not in started, started
    script = [
        [0.0, *joy(trigger=0.0)],
        [0.3, *joy(stick=1.0, trigger=1.0)],
        [1.5, *joy(stick=-1.0, trigger=1.0)],
    ]
    probe, out = ros.probe(
        {
            "duration": 5.0,
            "joy": {"topic": "joy", "rate": 50, "script": script},
            "record": {"force_setpoint": "WrenchStamped", "truth_pose": "PoseStamped"},
            "wait_for": ["force_setpoint", "truth_pose"],
        }
    )
    ros.wait_line(probe, "started")
    time.sleep(3.0)
    ros.stop(plant, signal.SIGKILL)  # the arm dies: its TF stops
    ros.wait_exit(probe, 30.0)
    assert "not_read" not in json.dumps(ros.system_state()["subscribers"])
    wire = json.loads(out.read_text(encoding="utf-8"))["records"]
    rows = read_record(record)
    got, want, stamps = expected_tf_inputs(rows, wire["truth_pose"])
    assert len(got) > 300
    assert np.max(np.abs(want[:, 0])) > 0.05, "it moved both ways along the part's x"
    assert np.min(want[:, 0]) < -0.05
    np.testing.assert_allclose(got, want, atol=2e-6)
    for r in rows:  # never a NaN or a spike from TF: the inputs are TF's or none
        if r["inputs"] is not None:
            assert all(math.isfinite(c) for c in r["inputs"]["velocity"])
            assert max(abs(c) for c in r["inputs"]["velocity"]) < 0.6
    # TF stopped: the state ages from the last TF stamp, and the watchdog lifts the pad.
    max_age = controller_config_from_params({}).max_input_age
    t_last = max(r["used"]["twist"] for r in rows if r["used"]["twist"] is not None)
    wrench = np.array([[w[1], w[4]] for w in wire["force_setpoint"]])
    before = wrench[(wrench[:, 0] > t_last - 0.5) & (wrench[:, 0] <= t_last)]
    assert np.all(before[:, 1] == pytest.approx(18.5)), "full force in force mode before"
    after = wrench[wrench[:, 0] > t_last]
    t_zero = after[after[:, 1] == 0.0][0, 0]
    reaction = t_zero - t_last
    print(f"last TF stamp -> zero force: {reaction * 1e3:.2f} ms (watchdog {max_age * 1e3:g})")
    assert max_age < reaction <= max_age + TRIP
    assert np.all(after[after[:, 0] >= t_zero][:, 1] == 0.0), "and zero from then on"
    stale = [r for r in rows if r["t"] >= t_zero]
    assert stale
    assert all(r["reason"] == "stale-input" for r in stale)
    assert stamps.max() <= t_last


def test_franka_launch_sends_the_force_on_the_configured_axis_and_sign(ros: Ros) -> None:
    """franka_fzi.launch with the simulated arm: the setpoint on force.x, negative, in the
    named end-effector frame, to the FZI controller's target_wrench; the twist stamped in the
    base frame."""
    record = ros.tmp / "record.jsonl"
    proc = launch(
        ros,
        "franka_fzi.launch",
        "sim:=true",
        f"record:={record}",
        "force_axis:=x",
        "force_sign:=-1",
        "force_frame:=panda_link8",
        "part_rpy:=['0deg', '0deg', '-30deg']",
    )
    ros.wait(
        lambda: (
            ros.publishes("/teleosand_controller", "/cartesian_force_controller/target_wrench")
            and record.exists()
        ),
        40.0,
        "the launch file's nodes",
        proc,
    )
    script = [[0.0, *joy(trigger=0.0)], [0.5, *joy(stick=1.0, trigger=1.0)]]
    probe, out = ros.probe(
        {
            "duration": 4.0,
            "joy": {"topic": "joy", "rate": 50, "script": script},
            "record": {
                "cartesian_force_controller/target_wrench": "WrenchStamped",
                "cartesian_velocity/command": "TwistStampedFrame",
            },
            "wait_for": ["cartesian_force_controller/target_wrench"],
        }
    )
    ros.wait_line(probe, "started")
    ros.wait_exit(probe, 30.0)
    ros.stop(proc)
    wire = json.loads(out.read_text(encoding="utf-8"))["records"]
    rows = {r["t"]: r for r in read_record(record)}
    wrenches = wire["cartesian_force_controller/target_wrench"]
    assert len(wrenches) > 200
    fx = np.array([w[2] for w in wrenches])
    assert np.all(fx <= 0.0), "pressing: negative x"
    assert fx.min() < -1.0
    assert all(w[3] == 0.0 and w[4] == 0.0 for w in wrenches), "nothing on y or z"
    assert {w[5] for w in wrenches} == {"panda_link8"}
    matched = [w for w in wrenches if w[1] in rows]
    assert len(matched) > 0.9 * len(wrenches)
    for w in matched:  # the record's (positive) setpoint, negated on x
        assert w[2] == -rows[w[1]]["force"] + 0.0
    twists = wire["cartesian_velocity/command"]
    assert {t[5] for t in twists} == {"panda_link0"}
    turn = Rotation.from_euler("z", -30.0, degrees=True)
    for t in twists:
        if t[1] in rows:
            v = turn.apply([*rows[t[1]]["velocity_command"], 0.0])
            np.testing.assert_allclose(t[2:5], v, atol=1e-12)


def _dumped(name: str, ros: Ros, *args: str) -> dict[str, dict[str, Any]]:
    """``roslaunch --dump-params``, split by node: ``{node: {param: value}}``."""
    import subprocess

    import yaml

    text = subprocess.run(
        ["roslaunch", "--dump-params", "teleosand_ros", name, *args],
        env=ros.env,
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout
    nodes: dict[str, dict[str, Any]] = {}
    for key, value in yaml.safe_load(text).items():
        node, _, param = key.lstrip("/").partition("/")
        here = nodes.setdefault(node, {})
        *path, leaf = param.split("/")
        for part in path:
            here = here.setdefault(part, {})
        here[leaf] = value
    return nodes


@pytest.mark.parametrize(
    "name", ["sim.launch", "ur_acf.launch", "franka_fzi.launch", "acf_relay.launch"]
)
def test_launch_files_set_only_parameters_the_nodes_accept(ros: Ros, name: str) -> None:
    from teleosand.ros import ControllerNodeSettings, PlantNodeSettings
    from teleosand.ros.relay import RelayNodeSettings

    readers: dict[str, Any] = {
        "ros-node": ControllerNodeSettings.from_params,
        "ros-plant": PlantNodeSettings.from_params,
        "ros-relay": RelayNodeSettings.from_params,
    }
    args = ["sim:=true"] if name in ("ur_acf.launch", "franka_fzi.launch") else []
    nodes = _dumped(name, ros, *args)
    if "use_sim_time" in nodes:  # the one global parameter, which rospy reads itself
        assert isinstance(nodes.pop("use_sim_time")[""], bool)
    kinds = _node_types(Path(__file__).resolve().parents[2] / "launch" / name)
    assert set(nodes) <= set(kinds), (nodes, kinds)
    for node, params in nodes.items():
        readers[kinds[node]](params)  # raises on an unknown or malformed parameter
        if kinds[node] == "ros-node":
            controller_config_from_params(params, params.get("config") or None)


def _node_types(path: Path) -> dict[str, str]:
    """Node name -> type of a launch file, the files it includes (``$(dirname)/...``) too."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    kinds = {n.get("name", ""): n.get("type", "") for n in root.iter("node")}
    for include in root.iter("include"):
        kinds |= _node_types(path.parent / include.get("file", "").replace("$(dirname)/", ""))
    return kinds


STATIC_PUBLISHER = """
import math, sys, rospy, tf2_ros
from geometry_msgs.msg import TransformStamped
rospy.init_node("calibration")
msg = TransformStamped()
msg.header.stamp = rospy.Time.now()
msg.header.frame_id, msg.child_frame_id = "base", "part"
msg.transform.translation.x, msg.transform.translation.y = 0.4, 0.1
msg.transform.rotation.z = msg.transform.rotation.w = math.sqrt(0.5)  # yaw 90 deg
tf2_ros.StaticTransformBroadcaster().sendTransform(msg)
print("published", flush=True)
rospy.spin()
"""


def test_the_part_pose_can_come_from_another_nodes_tf_static(ros: Ros) -> None:
    """No ~part_pose: a calibration node publishes base -> part on /tf_static; the node reads
    the tool through it and rotates its base-frame command by it, looked up in TF."""
    import sys

    record = ros.tmp / "record.jsonl"
    ros.roscore()
    calibration = ros.start("calibration", [sys.executable, "-c", STATIC_PUBLISHER])
    ros.wait_line(calibration, "published")
    ros.plant(
        "_publish_tf:=true",
        "_topics/twist:=truth_twist",
        "_topics/pose:=truth_pose",
        "_part_pose/xyz:=['400mm', '100mm', '0m']",
        "_part_pose/rpy:=['0deg', '0deg', '90deg']",
        "_twist_type:=unstamped",
        "_twist_frame:=base",
        "_topics/twist_command:=twist_controller/command",
    )
    ros.controller(
        "_rate:=200Hz",
        "_tool_pose_source:=tf",
        "_twist_type:=unstamped",
        "_twist_frame:=base",
        "_topics/twist_command:=twist_controller/command",
        f"_record:={record}",
    )
    script = [[0.0, *joy(trigger=0.0)], [0.3, *joy(stick=1.0, trigger=1.0)]]
    probe, out = ros.probe(
        {
            "duration": 3.5,
            "joy": {"topic": "joy", "rate": 50, "script": script},
            "record": {"twist_controller/command": "Twist", "truth_pose": "PoseStamped"},
            "wait_for": ["twist_controller/command", "truth_pose"],
        }
    )
    ros.wait_line(probe, "started")
    ros.wait_exit(probe, 30.0)
    wire = json.loads(out.read_text(encoding="utf-8"))["records"]
    rows = read_record(record)
    twists = np.array([t[2:5] for t in wire["twist_controller/command"]])
    assert np.max(twists[:, 1]) > 0.05, "part x is base y"
    assert np.max(np.abs(twists[:, 0])) < 1e-9
    got, want, _ = expected_tf_inputs(rows, wire["truth_pose"])
    assert len(got) > 200
    assert np.max(want[:, 0]) > 0.05
    np.testing.assert_allclose(got, want, atol=2e-6)
