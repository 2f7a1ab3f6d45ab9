"""The ROS 2 node reads no wrench torque: measured moments are refused, a fixed tilt is not."""

from __future__ import annotations

import pytest

pytest.importorskip("cyclonedds", reason="the ros2 extra (cyclonedds) is not installed")

from teleosand.errors import InvalidParameterError
from teleosand.ros.settings import ControllerNodeSettings, controller_config_from_params
from teleosand.ros2.node import refuse_measured_moments


def test_measured_moments_are_the_ros1_nodes() -> None:
    settings = ControllerNodeSettings.from_params({})
    config = controller_config_from_params({"moments": "measured"})
    with pytest.raises(InvalidParameterError, match="ROS 2 node reads no wrench torque"):
        refuse_measured_moments(settings, config)


def test_a_tilt_needs_a_fixed_value_and_a_fixed_one_is_honoured() -> None:
    settings = ControllerNodeSettings.from_params({})
    with pytest.raises(InvalidParameterError, match="no tilt topic"):
        refuse_measured_moments(settings, controller_config_from_params({"moments": "tilt"}))
    fixed = controller_config_from_params({"moments": "tilt", "tilt": ["0.1deg", "0deg"]})
    refuse_measured_moments(settings, fixed)  # no error: the controller applies it


@pytest.mark.parametrize(
    ("key", "value"), [("sensor_to_pad", ["0mm", "0mm", "-80mm"]), ("wrench_z_into_part", True)]
)
def test_the_wrench_options_are_refused(key: str, value: object) -> None:
    settings = ControllerNodeSettings.from_params({key: value})
    with pytest.raises(InvalidParameterError, match="ROS 1 node's option"):
        refuse_measured_moments(settings, controller_config_from_params({}))
