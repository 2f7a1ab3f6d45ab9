"""The one import of rospy and the message classes, guarded.

Debian's ROS 1 is not a pip package: the venv sees it through a ``.pth`` file that
``make setup`` writes when ``/usr/lib/python3/dist-packages/rospy`` exists. Without it this
module still imports, so that the package's documentation and doctests work everywhere;
:func:`require_ros` then says what is missing.
"""

from __future__ import annotations

from typing import Any

from ..errors import RosUnavailableError

__all__ = [
    "ROS_IMPORT_ERROR",
    "DiagnosticArray",
    "DiagnosticStatus",
    "Float32",
    "Float32MultiArray",
    "Float64",
    "Joy",
    "KeyValue",
    "MultiArrayDimension",
    "PoseStamped",
    "RosUnavailableError",
    "String",
    "TransformStamped",
    "Twist",
    "TwistStamped",
    "WrenchStamped",
    "require_ros",
    "rosgraph",
    "rospy",
    "stamp_seconds",
    "tf2_ros",
]

ROS_IMPORT_ERROR: ImportError | None = None

try:
    import rosgraph
    import rospy
    import tf2_ros
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import (
        PoseStamped,
        TransformStamped,
        Twist,
        TwistStamped,
        WrenchStamped,
    )
    from sensor_msgs.msg import Joy
    from std_msgs.msg import Float32, Float32MultiArray, Float64, MultiArrayDimension, String
except ImportError as err:  # pragma: no cover - exercised only on machines without ROS
    ROS_IMPORT_ERROR = err
    rosgraph = rospy = tf2_ros = PoseStamped = TwistStamped = WrenchStamped = Joy = None
    Twist = TransformStamped = Float32 = Float64 = String = None
    Float32MultiArray = MultiArrayDimension = None
    DiagnosticArray = DiagnosticStatus = KeyValue = None


def require_ros() -> None:
    """Raise :class:`RosUnavailableError` with the fix if ROS 1 cannot be imported."""
    if ROS_IMPORT_ERROR is not None:
        raise RosUnavailableError(
            f"ROS 1 is not importable ({ROS_IMPORT_ERROR}): install the Debian packages "
            "(apt-get install ros-core python3-rospy python3-rostopic python3-geometry-msgs "
            "python3-sensor-msgs python3-std-msgs python3-tf2-ros python3-diagnostic-msgs) and "
            "re-run `make setup`, which links /usr/lib/python3/dist-packages into the venv"
        )


def stamp_seconds(header: Any, received: float) -> float:
    """A header's stamp in s, or ``received`` (s) if the publisher left it zero (unstamped)."""
    stamp = header.stamp
    if stamp.secs == 0 and stamp.nsecs == 0:
        return received
    return float(stamp.to_sec())
