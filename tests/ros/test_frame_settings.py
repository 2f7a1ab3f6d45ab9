"""The part's pose and the output options of the nodes, without rospy: the rotations against
scipy's, and the parameters' validation. They run in the default suite."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from teleosand.errors import FieldError, InvalidParameterError
from teleosand.ros import ControllerNodeSettings, PlantNodeSettings
from teleosand.ros.frames import PartPose, quaternion_from_rpy, rotate, unit_quaternion

angle = st.floats(-math.pi, math.pi, allow_nan=False)
coordinate = st.floats(-2.0, 2.0, allow_nan=False)
vector = st.tuples(coordinate, coordinate, coordinate)


@settings(max_examples=300, deadline=None)
@given(angle, angle, angle, vector)
def test_rpy_rotations_are_scipys_fixed_axis_xyz(r: float, p: float, y: float, v: tuple) -> None:
    q = quaternion_from_rpy(r, p, y)
    ref = Rotation.from_euler("xyz", [r, p, y])  # extrinsic x, y, z: REP 103's roll, pitch, yaw
    want = ref.as_quat()  # scipy's order is (x, y, z, w), as ROS's
    assert min(np.abs(np.subtract(q, want)).max(), np.abs(np.add(q, want)).max()) < 1e-12
    np.testing.assert_allclose(rotate(q, v), ref.apply(v), atol=1e-12)
    pose = PartPose((0.1, -0.2, 0.3), (r, p, y))
    np.testing.assert_allclose(pose.to_base(v), ref.apply(v), atol=1e-12)
    np.testing.assert_allclose(pose.to_part(v), ref.inv().apply(v), atol=1e-12)
    np.testing.assert_allclose(
        pose.point_to_base(v), ref.apply(v) + np.array([0.1, -0.2, 0.3]), atol=1e-12
    )


def test_a_part_turned_a_quarter_about_z_sends_part_x_along_base_y() -> None:
    pose = PartPose((0.4, 0.0, 0.0), (0.0, 0.0, math.radians(90.0)))
    np.testing.assert_allclose(pose.to_base((0.1, 0.0, 0.0)), (0.0, 0.1, 0.0), atol=1e-15)
    np.testing.assert_allclose(pose.to_base((0.0, 0.1, 0.0)), (-0.1, 0.0, 0.0), atol=1e-15)


@pytest.mark.parametrize(
    "q", [(0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.1), (math.nan, 0.0, 0.0, 1.0), (1, 1, 0, 0)]
)
def test_a_quaternion_that_is_no_rotation_is_refused(q: tuple) -> None:
    with pytest.raises(InvalidParameterError, match="unit quaternion"):
        unit_quaternion(q)


def test_a_float32_quaternion_is_taken_and_made_unit() -> None:
    q = unit_quaternion(np.float32([0.0, 0.0, 0.70710677, 0.70710677]))
    assert math.isclose(math.fsum(c * c for c in q), 1.0, abs_tol=1e-15)


def test_a_non_finite_part_pose_is_refused() -> None:
    with pytest.raises(InvalidParameterError, match="part_pose/rpy"):
        PartPose((0.0, 0.0, 0.0), (0.0, math.inf, 0.0))


# ------------------------------------------------------------------ parameters


def test_the_new_parameters_default_to_what_the_node_did_before() -> None:
    s = ControllerNodeSettings.from_params({})
    assert (s.tool_pose_source, s.twist_type, s.twist_frame) == ("topic", "stamped", "part")
    assert (s.force_axis, s.force_sign, s.force_frame, s.part_pose) == ("z", 1, "tool", None)
    assert s.tf_window == 0.02
    # The wrench's frame follows ~tool_frame unless ~force_frame names another.
    assert ControllerNodeSettings.from_params({"tool_frame": "flange"}).force_frame == "flange"


def test_driver_style_parameters_are_read_with_their_units() -> None:
    s = ControllerNodeSettings.from_params(
        {
            "tool_pose_source": "tf",
            "base_frame": "base_link",
            "tool_frame": "pad",
            "frame_id": "panel",
            "part_pose": {"xyz": ["600mm", "0m", "2cm"], "rpy": ["0deg", "0deg", "90deg"]},
            "tf_window": "10ms",
            "twist_type": "unstamped",
            "twist_frame": "base",
            "force_axis": "x",
            "force_sign": -1,
            "force_frame": "ee_link",
        }
    )
    assert s.part_pose == PartPose((0.6, 0.0, 0.02), (0.0, 0.0, math.pi / 2))
    assert (s.base_frame, s.tool_frame, s.frame_id, s.tf_window) == (
        "base_link",
        "pad",
        "panel",
        0.01,
    )
    assert (s.twist_type, s.twist_frame, s.force_axis, s.force_sign, s.force_frame) == (
        "unstamped",
        "base",
        "x",
        -1,
        "ee_link",
    )
    assert ControllerNodeSettings.from_params(
        {"part_pose": {"rpy": ["0deg", "0deg", "1rad"]}}
    ).part_pose == PartPose((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))


@pytest.mark.parametrize(
    ("params", "named", "allowed"),
    [
        ({"tool_pose_source": "odometry"}, "~tool_pose_source", "'topic', 'tf'"),
        ({"twist_type": "Twist"}, "~twist_type", "'stamped', 'unstamped'"),
        ({"twist_frame": "world"}, "~twist_frame", "'part', 'base'"),
        ({"force_axis": "-z"}, "~force_axis", "'x', 'y', 'z'"),
        ({"force_sign": 0}, "~force_sign", "+1 or -1"),
        ({"force_sign": "-1N"}, "~force_sign", "whole number"),
        ({"tf_window": "0ms"}, "~tf_window", "> 0 s"),
        ({"tf_window": 0.02}, "~tf_window", "unit"),
        ({"part_pose": {"xyz": [0.1, 0.0, 0.0]}}, "~part_pose/xyz[0]", "length with its unit"),
        ({"part_pose": {"rpy": ["90deg"]}}, "~part_pose/rpy", "a list of 3"),
        ({"part_pose": {"yaw": "90deg"}}, "~part_pose/yaw", "known: rpy, xyz"),
        ({"part_pose": ["0m"] * 6}, "~part_pose", "namespace"),
        ({"part_pose": {}, "base_frame": "part"}, "~base_frame", "other than the part frame"),
        ({"tool_pose_source": "tf", "tool_frame": ""}, "~tool_frame", "a TF frame other"),
        ({"tool_pose_source": "tf", "tool_frame": "part"}, "~tool_frame", "a TF frame other"),
        ({"twist_fram": "base"}, "~twist_fram", "did you mean 'twist_frame'"),
    ],
)
def test_a_bad_value_names_the_parameter_and_what_is_allowed(
    params: dict, named: str, allowed: str
) -> None:
    with pytest.raises(FieldError) as err:
        ControllerNodeSettings.from_params(params)
    text = str(err.value)
    assert named in text, text
    assert allowed in text, text


def test_the_simulated_arm_reads_tf_and_command_options() -> None:
    s = PlantNodeSettings.from_params(
        {
            "publish_tf": True,
            "base_frame": "base",
            "part_pose": {"xyz": ["0.4m", "0m", "0m"], "rpy": ["0deg", "0deg", "90deg"]},
            "twist_type": "unstamped",
            "twist_frame": "base",
            "topics": {"twist": "", "pose": ""},
        }
    )
    assert s.publish_tf
    assert (s.twist_type, s.twist_frame) == ("unstamped", "base")
    assert s.part_pose.to_part((0.0, 0.1, 0.0)) == pytest.approx((0.1, 0.0, 0.0), abs=1e-15)
    assert PlantNodeSettings.from_params({}).part_pose == PartPose()
    with pytest.raises(FieldError, match="~publish_tf"):
        PlantNodeSettings.from_params({"publish_tf": "sometimes"})
