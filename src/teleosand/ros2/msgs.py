"""The ROS 2 message types teleosand speaks, as Cyclone DDS IDL structs.

Each class is the DDS type that ``rosidl`` generates for the ROS 2 interface of the same
name: the ROS 2 type ``pkg/msg/Type`` is the DDS type ``pkg::msg::dds_::Type_``, its fields
in the ``.msg`` file's order, serialised as XCDR1 (plain CDR), which is what
``rmw_cyclonedds_cpp`` and ``rmw_fastrtps_cpp`` put on the wire. A ``.msg`` ``T[]`` is an
unbounded sequence, ``string`` an unbounded string, ``byte`` an octet; a message field is the
nested struct. The test suite checks every class here against the ``.msg`` definitions field
by field (``tests/ros2/test_msgs.py``).

Examples
--------
>>> msg = WrenchStamped(Header(Time(12, 500_000_000), "tool"))
>>> msg.wrench.force.z = 8.5
>>> type(msg).__idl_typename__
'geometry_msgs::msg::dds_::WrenchStamped_'
>>> WrenchStamped.deserialize(msg.serialize()) == msg
True
>>> msg.serialize()[:4].hex()  # the CDR little-endian encapsulation header
'00010000'
"""

# No `from __future__ import annotations`: cyclonedds reads the field types at run time.

from dataclasses import dataclass, field

from ..extras import optional_imports

with optional_imports("ros2"):
    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl.types import byte, float32, float64, int32, sequence, uint32

__all__ = [
    "ERROR",
    "MESSAGE_TYPES",
    "OK",
    "STALE",
    "WARN",
    "DiagnosticArray",
    "DiagnosticStatus",
    "Duration",
    "Float32",
    "Float64",
    "Header",
    "Joy",
    "KeyValue",
    "Point",
    "Pose",
    "PoseStamped",
    "Quaternion",
    "String",
    "Time",
    "Twist",
    "TwistStamped",
    "Vector3",
    "Wrench",
    "WrenchStamped",
    "ros_type_name",
]


def _dds(ros_name: str) -> str:
    pkg, _, name = ros_name.rpartition("/")
    return f"{pkg.replace('/', '::')}::dds_::{name}_"


# The `typename=` of each class is the DDS type name; ROS 2 tools read it back as pkg/msg/T.


@dataclass
class Time(IdlStruct, typename=_dds("builtin_interfaces/msg/Time")):
    """``builtin_interfaces/msg/Time``: seconds and nanoseconds since the epoch."""

    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Duration(IdlStruct, typename=_dds("builtin_interfaces/msg/Duration")):
    """``builtin_interfaces/msg/Duration``."""

    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename=_dds("std_msgs/msg/Header")):
    """``std_msgs/msg/Header`` (ROS 2: no ``seq``)."""

    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Float32(IdlStruct, typename=_dds("std_msgs/msg/Float32")):
    """``std_msgs/msg/Float32``."""

    data: float32 = 0.0


@dataclass
class Float64(IdlStruct, typename=_dds("std_msgs/msg/Float64")):
    """``std_msgs/msg/Float64``."""

    data: float64 = 0.0


@dataclass
class String(IdlStruct, typename=_dds("std_msgs/msg/String")):
    """``std_msgs/msg/String``."""

    data: str = ""


@dataclass
class Vector3(IdlStruct, typename=_dds("geometry_msgs/msg/Vector3")):
    """``geometry_msgs/msg/Vector3``."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point(IdlStruct, typename=_dds("geometry_msgs/msg/Point")):
    """``geometry_msgs/msg/Point``."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename=_dds("geometry_msgs/msg/Quaternion")):
    """``geometry_msgs/msg/Quaternion`` (the identity by default, as in the ``.msg``)."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename=_dds("geometry_msgs/msg/Pose")):
    """``geometry_msgs/msg/Pose``."""

    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseStamped(IdlStruct, typename=_dds("geometry_msgs/msg/PoseStamped")):
    """``geometry_msgs/msg/PoseStamped``."""

    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
class Twist(IdlStruct, typename=_dds("geometry_msgs/msg/Twist")):
    """``geometry_msgs/msg/Twist``."""

    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistStamped(IdlStruct, typename=_dds("geometry_msgs/msg/TwistStamped")):
    """``geometry_msgs/msg/TwistStamped``."""

    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


@dataclass
class Wrench(IdlStruct, typename=_dds("geometry_msgs/msg/Wrench")):
    """``geometry_msgs/msg/Wrench``."""

    force: Vector3 = field(default_factory=Vector3)
    torque: Vector3 = field(default_factory=Vector3)


@dataclass
class WrenchStamped(IdlStruct, typename=_dds("geometry_msgs/msg/WrenchStamped")):
    """``geometry_msgs/msg/WrenchStamped``."""

    header: Header = field(default_factory=Header)
    wrench: Wrench = field(default_factory=Wrench)


@dataclass
class Joy(IdlStruct, typename=_dds("sensor_msgs/msg/Joy")):
    """``sensor_msgs/msg/Joy``: axes in float32, buttons in int32."""

    header: Header = field(default_factory=Header)
    axes: sequence[float32] = field(default_factory=list)
    buttons: sequence[int32] = field(default_factory=list)


@dataclass
class KeyValue(IdlStruct, typename=_dds("diagnostic_msgs/msg/KeyValue")):
    """``diagnostic_msgs/msg/KeyValue``."""

    key: str = ""
    value: str = ""


@dataclass
class DiagnosticStatus(IdlStruct, typename=_dds("diagnostic_msgs/msg/DiagnosticStatus")):
    """``diagnostic_msgs/msg/DiagnosticStatus``; ``level`` is one of the constants below.

    The ``.msg`` constants (``OK``, ``WARN``, ``ERROR``, ``STALE``) are no fields: rosidl puts
    them in a module of their own, and they are not on the wire.
    """

    level: byte = 0
    name: str = ""
    message: str = ""
    hardware_id: str = ""
    values: sequence[KeyValue] = field(default_factory=list)


#: ``DiagnosticStatus.level`` values, the ``.msg`` file's constants.
OK, WARN, ERROR, STALE = 0, 1, 2, 3


@dataclass
class DiagnosticArray(IdlStruct, typename=_dds("diagnostic_msgs/msg/DiagnosticArray")):
    """``diagnostic_msgs/msg/DiagnosticArray``."""

    header: Header = field(default_factory=Header)
    status: sequence[DiagnosticStatus] = field(default_factory=list)


#: Every message type here by its ROS 2 name (``pkg/msg/Type``).
MESSAGE_TYPES: dict[str, type[IdlStruct]] = {
    "builtin_interfaces/msg/Time": Time,
    "builtin_interfaces/msg/Duration": Duration,
    "std_msgs/msg/Header": Header,
    "std_msgs/msg/Float32": Float32,
    "std_msgs/msg/Float64": Float64,
    "std_msgs/msg/String": String,
    "geometry_msgs/msg/Vector3": Vector3,
    "geometry_msgs/msg/Point": Point,
    "geometry_msgs/msg/Quaternion": Quaternion,
    "geometry_msgs/msg/Pose": Pose,
    "geometry_msgs/msg/PoseStamped": PoseStamped,
    "geometry_msgs/msg/Twist": Twist,
    "geometry_msgs/msg/TwistStamped": TwistStamped,
    "geometry_msgs/msg/Wrench": Wrench,
    "geometry_msgs/msg/WrenchStamped": WrenchStamped,
    "sensor_msgs/msg/Joy": Joy,
    "diagnostic_msgs/msg/KeyValue": KeyValue,
    "diagnostic_msgs/msg/DiagnosticStatus": DiagnosticStatus,
    "diagnostic_msgs/msg/DiagnosticArray": DiagnosticArray,
}


def ros_type_name(dds_name: str) -> str:
    """The ROS 2 name of a DDS type name, as ``ros2 topic list -t`` shows it.

    Examples
    --------
    >>> ros_type_name("sensor_msgs::msg::dds_::Joy_")
    'sensor_msgs/msg/Joy'
    >>> ros_type_name("SomeOtherType")
    'SomeOtherType'
    """
    parts = dds_name.split("::")
    if len(parts) < 3 or parts[-2] != "dds_" or not parts[-1].endswith("_"):
        return dds_name
    return "/".join([*parts[:-2], parts[-1][:-1]])
