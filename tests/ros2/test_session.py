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


def test_a_wrench_on_another_axis_with_a_sign_and_frame_replays_without_difference(
    tmp_path: Path,
) -> None:
    from teleosand.control import Mode
    from teleosand.ros2.session import record_sim_session
    from teleosand.teleop.plants import Plant

    params = {"part": "table41-flat-depth", "rate": "200Hz", "mode": "depth"}
    params |= {"force_axis": "x", "force_sign": -1, "force_frame": "panda_link8"}

    def press_and_stroke(t: float) -> tuple[float, float, Mode]:
        return (0.6 if t % 2.0 < 1.0 else -0.6), 0.8, Mode.DEPTH

    path = tmp_path / "fzi.bag"
    record_sim_session(path, params, press_and_stroke, plant=Plant(), duration=2.0)
    with AnyReader([path]) as reader:
        (conn,) = [c for c in reader.connections if c.topic == "/force_setpoint"]
        wrenches = [reader.deserialize(raw, conn.msgtype) for _, _, raw in reader.messages([conn])]
    fx = np.array([w.wrench.force.x for w in wrenches])
    assert fx.min() < -5.0
    assert fx.max() <= 0.0
    assert all(w.wrench.force.y == w.wrench.force.z == 0.0 for w in wrenches)
    assert {w.header.frame_id for w in wrenches} == {"panda_link8"}
    result = replay(path)
    assert result.identical
    assert result.ticks == 401


@pytest.mark.parametrize(
    ("key", "value"),
    [("tool_pose_source", "tf"), ("twist_type", "unstamped"), ("twist_frame", "base")],
)
def test_the_ros2_node_refuses_the_ros1_nodes_tf_and_twist_options(key: str, value: str) -> None:
    from teleosand.errors import InvalidParameterError
    from teleosand.ros.settings import ControllerNodeSettings
    from teleosand.ros2.node import refuse_ros1_only

    params: dict[str, object] = {key: value}
    if value == "tf":
        params["tool_frame"] = "tool0"
    settings = ControllerNodeSettings.from_params(params)
    with pytest.raises(InvalidParameterError, match=f"{key}.*ROS 1 node's"):
        refuse_ros1_only(settings)


_SINE = """
name = "sine"
preset = "{preset}"
grid = "1mm"
[part]
kind = "flat"
length = "300mm"
width = "90mm"
[trajectory]
kind = "sinusoid"
amplitude = "80mm"
period = "4s"
sample_rate = "1kHz"
[strategy]
kind = "depth"
depth = "10um"
"""


def _setpoints(path: Path) -> np.ndarray:
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == "/force_setpoint"]
        return np.array(
            [reader.deserialize(raw, c.msgtype).wrench.force.z  # type: ignore[attr-defined]
             for c, _, raw in reader.messages(connections=conns)]
        )  # fmt: skip


def test_a_scenario_naming_a_preset_file_records_a_node_that_loads_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The node of the bag runs the scenario's preset file: twice the coefficient, half the
    depth controller's force (Preston's law is linear in it on a flat part)."""
    from teleosand.files.presets import Preset, load_preset, write_preset
    from teleosand.removal import Preston

    flat = load_preset("thesis-flat")
    doubled = Preset("fitted", "", flat.tool, Preston(2 * flat.preston.coefficient))
    write_preset(tmp_path / "p" / "fitted.toml", doubled)
    forces = {}
    for name, preset in (("builtin", "thesis-flat"), ("fitted", "p/fitted.toml")):
        part = tmp_path / f"{name}.toml"
        part.write_text(_SINE.format(preset=preset), "utf-8")
        argv = ["teleop", "--sim", "--operator", "strokes", "--part", str(part), "--duration",
                "1.5s", "--rate", "200Hz", "--plant", "ideal", "--bag", str(tmp_path / name),
                "--out", str(tmp_path / f"out-{name}"), "--json"]  # fmt: skip
        assert main(argv) == 0, capsys.readouterr().err
        params = json.loads(capsys.readouterr().out)["params"]
        assert load_preset(params["preset"]).preston.coefficient == pytest.approx(
            (2.0 if name == "fitted" else 1.0) * flat.preston.coefficient, rel=1e-15
        )
        forces[name] = _setpoints(tmp_path / name)
        assert replay(tmp_path / name).identical
    builtin, fitted = forces["builtin"], forces["fitted"]
    # where neither is held by the slew limit (500 N/s: 2.5 N a tick) or the targets' 18.5 N
    # the law sets the force
    free = np.r_[False, (np.abs(np.diff(builtin)) < 1.0) & (np.abs(np.diff(fitted)) < 1.0)]
    pressed = free & (builtin > 5.0) & (builtin < 18.0)
    assert pressed.sum() > 20
    assert np.allclose(fitted[pressed] / builtin[pressed], 0.5, rtol=1e-9)
