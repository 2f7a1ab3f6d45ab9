"""The tool's state from TF, on a real ``tf2_ros.Buffer`` filled here (no master needed).

The arm's TF is made in the test: the tool moving at a known velocity in a part that is
turned and tilted in the base frame, sampled at a driver's rate; the expected velocity in the
part frame is scipy's rotation of the base-frame velocity, not the node's code.
"""

from __future__ import annotations

import contextlib
import math
import os
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from teleosand.errors import DeviceError, NoMessageYetError

if os.environ.get("TELEOSAND_REQUIRE_ROS") != "1":
    pytest.importorskip("tf2_ros", reason="ROS 1's tf2_ros (Debian python3-tf2-ros) is absent")

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped

from teleosand.ros.adapters import TfToolState

PART_RPY = [3.0, -5.0, 120.0]  # deg
PART_XYZ = [0.4, -0.1, 0.05]  # m
T0 = 1000.0  # s, TF's clock


def transform(parent: str, child: str, stamp: float, xyz: list[float], quat: list[float]) -> Any:
    msg = TransformStamped()
    msg.header.stamp = rospy.Time.from_sec(stamp) if stamp else rospy.Time(0)
    msg.header.frame_id = parent
    msg.child_frame_id = child
    t, r = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = xyz
    r.x, r.y, r.z, r.w = quat
    return msg


def arm(rate: float, duration: float, v_part: list[float]) -> tuple[Any, Rotation]:
    """A buffer with the part (static) and the tool moving at ``v_part`` (m/s, part frame),
    sampled at ``rate`` (Hz) from T0 for ``duration`` (s), in the base frame."""
    buf = tf2_ros.Buffer(cache_time=rospy.Duration(30.0), debug=False)
    rot = Rotation.from_euler("xyz", PART_RPY, degrees=True)
    buf.set_transform_static(transform("base", "part", 0.0, PART_XYZ, list(rot.as_quat())), "test")
    start = np.array([0.02, -0.01, 0.0])
    for k in range(round(rate * duration) + 1):
        t = T0 + k / rate
        p_base = rot.apply(start + np.array(v_part) * (t - T0)) + PART_XYZ
        buf.set_transform(transform("base", "tool", t, list(p_base), list(rot.as_quat())), "test")
    return buf, rot


@pytest.mark.parametrize("rate", [50.0, 125.0, 500.0])
def test_the_velocity_is_the_part_frame_motion_whatever_the_tf_rate(rate: float) -> None:
    v = [0.12, -0.03, 0.0]
    buf, _ = arm(rate, 1.0, v)
    position, velocity, stamp = TfToolState(buf, "part", "tool", 0.02).read()
    assert stamp == pytest.approx(T0 + 1.0, abs=1e-9)
    np.testing.assert_allclose(velocity, v[:2], atol=1e-9)
    np.testing.assert_allclose(position, [0.02 + 0.12, -0.01 - 0.03], atol=1e-9)


def test_a_velocity_in_the_base_frame_is_rotated_into_the_part_frame() -> None:
    # The same motion told the other way round: a base-frame velocity the test rotates with
    # scipy; the node sees it in the part frame.
    rot = Rotation.from_euler("xyz", PART_RPY, degrees=True)
    v_base = rot.apply([0.0, 0.1, 0.0])
    buf, _ = arm(200.0, 0.5, list(rot.inv().apply(v_base)))
    _, velocity, _ = TfToolState(buf, "part", "tool", 0.02).read()
    np.testing.assert_allclose(velocity, [0.0, 0.1], atol=1e-9)


def test_a_tf_that_stops_gives_the_same_state_with_its_old_stamp() -> None:
    buf, _ = arm(100.0, 0.5, [0.1, 0.0, 0.0])
    state = TfToolState(buf, "part", "tool", 0.02)
    first = state.read()
    for _ in range(5):  # no new sample: no new stamp, no division by zero, no spike
        assert state.read() == first


def test_lookups_that_cannot_be_made_are_device_errors() -> None:
    buf, _ = arm(100.0, 0.005, [0.1, 0.0, 0.0])  # one sample only: no window back yet
    with pytest.raises(DeviceError, match="TF part <- tool"):
        TfToolState(buf, "part", "tool", 0.02).read()
    with pytest.raises(DeviceError, match="TF part <- flange"):
        TfToolState(buf, "part", "flange", 0.02).read()
    static = tf2_ros.Buffer(debug=False)
    static.set_transform_static(transform("part", "tool", 0.0, [0, 0, 0], [0, 0, 0, 1]), "t")
    with pytest.raises(DeviceError, match="static"):
        TfToolState(static, "part", "tool", 0.02).read()


def test_a_non_finite_tool_position_leaves_the_last_good_state_to_age() -> None:
    buf, rot = arm(100.0, 0.5, [0.1, 0.0, 0.0])
    state = TfToolState(buf, "part", "tool", 0.02)
    good = state.read()
    nan = transform("base", "tool", T0 + 0.6, [math.nan, 0.0, 0.0], list(rot.as_quat()))
    with contextlib.suppress(Exception):  # tf2 refuses it (and says so on stderr)
        buf.set_transform(nan, "test")
    assert state.read() == good


def test_a_tf_not_heard_from_yet_is_no_input_and_one_that_fails_later_is_a_fault() -> None:
    buf, _ = arm(100.0, 0.005, [0.1, 0.0, 0.0])  # not a window of TF yet
    state = TfToolState(buf, "part", "tool", 0.02)
    with pytest.raises(NoMessageYetError):  # the loop counts no fault for it
        state.read()
    full, _ = arm(100.0, 0.5, [0.1, 0.0, 0.0])
    state = TfToolState(full, "part", "tool", 0.02)
    state.read()
    state.part_frame = "elsewhere"  # the same reader, once it has read: a failure is a fault
    with pytest.raises(DeviceError) as failed:
        state.read()
    assert not isinstance(failed.value, NoMessageYetError)
