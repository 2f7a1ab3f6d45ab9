"""``teleosand teleop --sim --bag``: a simulated session as the controller node's bag.

No ROS and no DDS: the node's loop runs in simulated time on the simulated plant; the bag is
read back with ``rosbags`` (topics, types, what the plant did) and replayed by
``teleosand replay`` without a difference, in each format.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="the ros2 extra (cyclonedds) is not installed")
pytest.importorskip("rosbags", reason="the bags extra (rosbags) is not installed")

from rosbags.highlevel import AnyReader

from teleosand.cli import main
from teleosand.ros2.bags import SESSION_TOPIC, replay

TYPES = {
    "/joy": "sensor_msgs/msg/Joy",
    "/tool_twist": "geometry_msgs/msg/TwistStamped",
    "/tool_pose": "geometry_msgs/msg/PoseStamped",
    "/force_measured": "geometry_msgs/msg/WrenchStamped",
    "/force_setpoint": "geometry_msgs/msg/WrenchStamped",
    "/force_setpoint_scalar": "std_msgs/msg/Float32",
    "/tool_twist_cmd": "geometry_msgs/msg/TwistStamped",
    "/teleosand_controller/status": "std_msgs/msg/String",
    SESSION_TOPIC: "std_msgs/msg/String",
}
RATE = 200.0  # Hz
DURATION = 4.0  # s


@pytest.mark.parametrize(
    ("name", "storage"), [("session.bag", "mcap"), ("session-mcap", "mcap"), ("sq", "sqlite3")]
)
def test_a_simulated_session_is_a_node_bag_that_replays_without_difference(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, storage: str
) -> None:
    path = tmp_path / name
    argv = ["teleop", "--sim", "--operator", "strokes", "--part", "variable"]
    argv += ["--rate", f"{RATE:g}Hz", "--duration", f"{DURATION:g}s", "--plant", "lag+delay"]
    argv += ["--bag", str(path), "--bag-storage", storage, "--json"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    ticks = int(DURATION * RATE) + 1
    assert summary["ticks"] == ticks

    with AnyReader([path]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == TYPES
        rows: dict[str, list[tuple[int, object]]] = {t: [] for t in TYPES}
        for conn, t_ns, raw in reader.messages():
            rows[conn.topic].append((t_ns, reader.deserialize(raw, conn.msgtype)))
    for topic in ("/joy", "/tool_twist", "/tool_pose", "/force_measured"):
        assert len(rows[topic]) == ticks
    # Every message stamped with its tick's time, a period apart.
    stamps = np.array([t for t, _ in rows["/tool_twist"]])
    assert np.all(np.diff(stamps) == round(1e9 / RATE))
    for t_ns, msg in rows["/force_setpoint"]:
        assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == t_ns  # type: ignore[attr-defined]
    # A closed loop: the tool travels along the part and the pad presses with the setpoint.
    x = np.array([m.pose.position.x for _, m in rows["/tool_pose"]])  # type: ignore[attr-defined]
    assert np.ptp(x) > 0.05
    setpoint = np.array([m.wrench.force.z for _, m in rows["/force_setpoint"]])  # type: ignore[attr-defined]
    measured = np.array([m.wrench.force.z for _, m in rows["/force_measured"]])  # type: ignore[attr-defined]
    assert setpoint.max() > 5.0
    assert measured.max() > 0.5 * setpoint.max()
    session = json.loads(rows[SESSION_TOPIC][0][1].data)  # type: ignore[attr-defined]
    assert session["params"]["part"] == "variable-curvature-depth"

    result = replay(path)
    assert result.identical
    assert result.ticks == ticks
    assert result.inputs == {p: ticks for p in ("joy", "twist", "pose", "force_measured")}
    assert result.reasons == summary["reasons"]
    assert result.reasons.get("depth-control", 0) > 100

    assert main(["replay", str(path)]) == 0
    assert "0 ticks differ" in capsys.readouterr().out


def test_a_bag_needs_the_stick_to_drive_the_motion(tmp_path: Path) -> None:
    # The sinusoid moves the robot without the stick; the node's loop could not replay it.
    assert main(["teleop", "--sim", "--bag", str(tmp_path / "s.bag")]) == 2
    assert not (tmp_path / "s.bag").exists()
