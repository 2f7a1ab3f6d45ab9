"""Each ROS source's stamp reaches the watchdog on its own: fake messages, no master."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from teleosand.control import CommandReason, ControlInputs, ControllerConfig, Mode
from teleosand.removal import Preston, Sander

rospy = pytest.importorskip("rospy", reason="ROS 1 (rospy) is not installed")
geometry_msgs = pytest.importorskip("geometry_msgs.msg", reason="geometry_msgs is not installed")

PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
T = 100.0  # the tick, s


def config() -> ControllerConfig:
    return ControllerConfig(PAD, Preston(1.362e-9))


def inputs(t: float, stamps: tuple[tuple[str, float], ...]) -> ControlInputs:
    return ControlInputs((0.1, 0.0), 2.0, 1.33, (0.0, 1.0), 1.0, Mode.DEPTH,
                         min(s for _, s in stamps), stamps=stamps)  # fmt: skip


def robot_state(twist_at: float, pose_at: float) -> object:
    """RosRobot.state() on fake topics holding one twist and one pose message."""
    from teleosand.ros.adapters import RosRobot

    twist = geometry_msgs.TwistStamped()
    twist.header.stamp = rospy.Time.from_sec(twist_at)
    twist.twist.linear.x = 0.1
    pose = geometry_msgs.PoseStamped()
    pose.header.stamp = rospy.Time.from_sec(pose_at)
    robot = RosRobot.__new__(RosRobot)  # no subscribers, no master: the topics are fakes
    robot._twist = SimpleNamespace(topic="/twist", get=lambda: (twist, twist_at))  # type: ignore[attr-defined]
    robot._pose = SimpleNamespace(topic="/pose", get=lambda: (pose, pose_at))  # type: ignore[attr-defined]
    robot.frame_id = ""
    robot._tf = None  # type: ignore[attr-defined]  # the topics, not TF
    return robot.state()


@pytest.mark.parametrize(("twist_at", "pose_at", "late"), [
    (T, T + 3.0, "pose"), (T + 3.0, T, "twist"), (T, T - 0.5, "pose"), (T - 0.5, T, "twist"),
])  # fmt: skip
def test_the_robots_twist_and_pose_are_judged_each_on_its_own_stamp(
    twist_at: float, pose_at: float, late: str
) -> None:
    from teleosand.control import TeleopController

    state = robot_state(twist_at, pose_at)
    assert dict(state.stamps) == {"twist": twist_at, "pose": pose_at}  # type: ignore[attr-defined]
    ctl = TeleopController(config())
    ctl.step(T - 0.001, None)
    stamps = (("operator", T), *state.stamps, ("curvature", T))  # type: ignore[attr-defined]
    cmd = ctl.step(T, inputs(T, stamps))
    print(cmd.detail)
    assert cmd.safe
    assert cmd.detail.startswith(late)  # a stamp ahead is not hidden by the older one


@pytest.mark.parametrize(("w_at", "reason"), [
    (T + 3.0, CommandReason.INVALID_INPUT), (T - 0.5, CommandReason.STALE_INPUT),
])  # fmt: skip
def test_the_orbital_speed_is_judged_on_its_own_stamp(w_at: float, reason: CommandReason) -> None:
    from teleosand.ros.node import RosTeleopController

    ctl = RosTeleopController(config(), orbital_speed=lambda: (350.0, w_at))
    ctl.step(T - 0.001, None)
    cmd = ctl.step(T, inputs(T, (("operator", T), ("twist", T), ("pose", T), ("curvature", T))))
    print(cmd.detail)
    assert cmd.reason is reason
    assert cmd.detail.startswith("orbital_speed")
    fresh = RosTeleopController(config(), orbital_speed=lambda: (350.0, T))
    fresh.step(T - 0.001, None)
    ok = fresh.step(T, inputs(T, (("operator", T), ("twist", T), ("curvature", T))))
    assert not ok.safe
