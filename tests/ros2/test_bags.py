"""A session recorded as a bag, in every format, replays exactly; a changed one does not.

No DDS here: the controller's core is fed scripted messages in-process, and its inputs and
outputs go into the bags as the node writes them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("cyclonedds", reason="the ros2 extra (cyclonedds) is not installed")
pytest.importorskip("rosbags", reason="the bags extra (rosbags) is not installed")

from teleosand.ros.settings import ControllerNodeSettings, controller_config_from_params, load_part
from teleosand.ros2 import msgs
from teleosand.ros2.bags import BagRecorder, replay, session_record
from teleosand.ros2.node import PORT_TYPES
from teleosand.ros2.ports import ControllerCore, split_ns

PART = "variable-curvature-depth"
T0 = 1_765_000_000_000_000_000  # ns
TICK = 5_000_000  # ns, 200 Hz


def header(t_ns: int, frame: str) -> msgs.Header:
    return msgs.Header(msgs.Time(*split_ns(t_ns)), frame)


def wire(msg: Any) -> Any:
    """The message as a subscriber gets it: through CDR (Joy's axes in float32)."""
    return type(msg).deserialize(msg.serialize())


def record(path: Path, storage: str = "mcap", tamper: int | None = None) -> int:
    """Run 400 scripted ticks through the core into a bag; return the ticks."""
    params: dict[str, Any] = {"part": PART, "rate": "200Hz"}
    settings = ControllerNodeSettings.from_params(params)
    config = controller_config_from_params(params)
    topics = {
        "joy": "/joy", "twist": "/tool_twist", "pose": "/tool_pose",
        "force_setpoint": "/force_setpoint", "twist_command": "/tool_twist_cmd",
        "status": "/teleosand_controller/status",
    }  # fmt: skip
    bag = BagRecorder(
        path, session_record("/teleosand_controller", params, topics), storage=storage
    )
    ticks = [0]

    def sink(port: str, t_ns: int, value: Any) -> None:
        if port == "force_setpoint":
            wrench = msgs.WrenchStamped(header(t_ns, "tool"))
            wrench.wrench.force.z = value + (1e-9 if ticks[0] == tamper else 0.0)
            bag.write(topics[port], msgs.WrenchStamped, t_ns, wrench)
        elif port == "twist_command":
            twist = msgs.TwistStamped(header(t_ns, "part"))
            twist.twist.linear.x, twist.twist.linear.y = value
            bag.write(topics[port], msgs.TwistStamped, t_ns, twist)

    core = ControllerCore(settings, config, load_part(PART), topics, sink)
    x, v = -0.05, 0.0
    for k in range(400):
        t_ns = T0 + k * TICK
        ticks[0] = k
        if k % 4 == 0:  # Joy at 50 Hz: hover, then the trigger pulled and the stick pushed
            trigger = 0.0 if k < 40 else 0.8
            joy = msgs.Joy(header(t_ns - 1_000_000, ""), [-0.5, 0, 1, 0, 0, 1 - 2 * trigger],
                           [0, 0, 0, 0])  # fmt: skip
            joy = wire(joy)
            core.put("joy", joy, t_ns)
            bag.write("/joy", PORT_TYPES["joy"], t_ns, joy)
        if k != 250:  # one tick without a new robot state
            v = min(0.1, v + 0.002)
            x += v * TICK * 1e-9
            twist = msgs.TwistStamped(header(t_ns - 2_000_000, "part"))
            twist.twist.linear.x = v
            pose = msgs.PoseStamped(header(t_ns - 2_000_000, "part"))
            pose.pose.position.x = x
            for port, msg in (("twist", wire(twist)), ("pose", wire(pose))):
                core.put(port, msg, t_ns)
                bag.write(topics[port], PORT_TYPES[port], t_ns, msg)
        core.tick(t_ns)
    bag.close()
    return 400


@pytest.mark.parametrize(("name", "storage"), [("s.bag", "mcap"), ("s-mcap", "mcap"),
                                               ("s-sqlite3", "sqlite3")])  # fmt: skip
def test_a_recorded_session_replays_with_zero_difference(
    tmp_path: Path, name: str, storage: str
) -> None:
    ticks = record(tmp_path / name, storage)
    r = replay(tmp_path / name)
    assert r.ticks == ticks
    assert r.identical
    assert (r.force_differences, r.velocity_differences) == (0, 0)
    assert r.inputs == {"joy": 100, "twist": 399, "pose": 399}
    assert {"hover", "depth-control"} <= set(r.reasons)


def test_a_changed_setpoint_is_reported(tmp_path: Path) -> None:
    record(tmp_path / "s.bag", tamper=300)
    r = replay(tmp_path / "s.bag")
    assert not r.identical
    assert r.force_differences == 1
    assert r.force_max_difference == pytest.approx(1e-9, rel=1e-3)
