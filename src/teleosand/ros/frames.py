"""The part's pose in the robot's base frame, and the rotations between the two (plain Python).

A ROS arm driver states the tool in its base frame; the controller works in the part frame
(its x along the part, z along the part's normal at the origin). :class:`PartPose` is the
rigid transform ``base <- part``: a translation (m) and roll, pitch, yaw (rad) in ROS's
convention (REP 103: fixed axes x, then y, then z, so ``R = Rz(yaw) Ry(pitch) Rx(roll)``).
Quaternions are ROS's ``(x, y, z, w)``.

Examples
--------
>>> import math
>>> pose = PartPose((0.5, 0.0, 0.1), (0.0, 0.0, math.pi / 2))
>>> [round(c, 12) + 0.0 for c in pose.to_base((1.0, 0.0, 0.0))]   # part x is base y
[0.0, 1.0, 0.0]
>>> [round(c, 12) + 0.0 for c in pose.point_to_base((0.2, 0.0, 0.0))]
[0.5, 0.2, 0.1]
>>> [round(c, 12) + 0.0 for c in pose.to_part(pose.to_base((0.3, -0.2, 0.1)))]
[0.3, -0.2, 0.1]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..errors import InvalidParameterError

__all__ = ["PartPose", "Quaternion", "Vector", "quaternion_from_rpy", "rotate", "unit_quaternion"]

Vector = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]

# How far from unit length a received quaternion may be before it is refused, not normalised:
# float32 round-off in a driver is ~1e-7; a quaternion off by 1e-3 is a bug upstream.
_UNIT_TOL = 1e-3


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> Quaternion:
    """The unit quaternion ``(x, y, z, w)`` of ROS roll, pitch, yaw (rad, fixed axes x-y-z).

    Examples
    --------
    >>> [round(c, 12) + 0.0 for c in quaternion_from_rpy(0.0, 0.0, math.pi)]
    [0.0, 0.0, 1.0, 0.0]
    """
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    # q = q_z(yaw) * q_y(pitch) * q_x(roll)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def unit_quaternion(q: Sequence[float], name: str = "quaternion") -> Quaternion:
    """``q`` ``(x, y, z, w)`` made exactly unit, if it is finite and within 1e-3 of unit length.

    Raises
    ------
    InvalidParameterError
        A quaternion that is not finite or not of unit length (a zero quaternion, as an
        unset ``geometry_msgs/Quaternion`` is, included): it is no rotation.
    """
    x, y, z, w = (float(c) for c in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not (math.isfinite(n) and abs(n - 1.0) <= _UNIT_TOL):
        raise InvalidParameterError(
            name, [x, y, z, w], "a finite unit quaternion (x, y, z, w), |q| = 1 within 1e-3"
        )
    return (x / n, y / n, z / n, w / n)


def rotate(q: Quaternion, v: Sequence[float]) -> Vector:
    """The vector ``v`` rotated by the unit quaternion ``q`` ``(x, y, z, w)``.

    Notes
    -----
    ``v' = v + 2 w (u x v) + 2 u x (u x v)`` with ``u = (x, y, z)``: the rotation of
    ``q v q*`` without building the matrix.
    """
    qx, qy, qz, qw = q
    vx, vy, vz = (float(c) for c in v)
    # t = 2 (u x v)
    tx = 2.0 * (qy * vz - qz * vy)
    ty = 2.0 * (qz * vx - qx * vz)
    tz = 2.0 * (qx * vy - qy * vx)
    return (
        vx + qw * tx + (qy * tz - qz * ty),
        vy + qw * ty + (qz * tx - qx * tz),
        vz + qw * tz + (qx * ty - qy * tx),
    )


def _conjugate(q: Quaternion) -> Quaternion:
    return (-q[0], -q[1], -q[2], q[3])


@dataclass(frozen=True, slots=True)
class PartPose:
    """The part frame in the robot's base frame (the transform ``base <- part``).

    Attributes
    ----------
    xyz : tuple of float
        The part frame's origin in the base frame, m.
    rpy : tuple of float
        Its orientation: roll, pitch, yaw, rad (ROS's fixed axes x, y, z).
    """

    xyz: Vector = (0.0, 0.0, 0.0)
    rpy: Vector = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name, value, unit in (("xyz", self.xyz, "m"), ("rpy", self.rpy, "rad")):
            if len(value) != 3 or not all(math.isfinite(float(c)) for c in value):
                raise InvalidParameterError(
                    f"part_pose/{name}", list(value), f"three finite numbers, {unit}"
                )
            object.__setattr__(self, name, tuple(float(c) for c in value))

    @property
    def quaternion(self) -> Quaternion:
        """The rotation ``base <- part`` as ``(x, y, z, w)``."""
        return quaternion_from_rpy(*self.rpy)

    def to_base(self, v: Sequence[float]) -> Vector:
        """A free vector (a velocity, m/s) given in the part frame, in the base frame."""
        return rotate(self.quaternion, v)

    def to_part(self, v: Sequence[float]) -> Vector:
        """A free vector given in the base frame, in the part frame."""
        return rotate(_conjugate(self.quaternion), v)

    def point_to_base(self, p: Sequence[float]) -> Vector:
        """A point (m) given in the part frame, in the base frame."""
        r = self.to_base(p)
        return (r[0] + self.xyz[0], r[1] + self.xyz[1], r[2] + self.xyz[2])
