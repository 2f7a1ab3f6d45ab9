"""Cyclone DDS entities with ROS 2's QoS profiles, and what a DDS monitor sees.

A ROS 2 node's publishers and subscriptions are DDS writers and readers on the topic
``rt/<name>`` of the type ``pkg::msg::dds_::Type_``, with the QoS of ``rclcpp``'s profiles:

``default``
    reliable, volatile, keep last 10 (``rclcpp::QoS(10)``, ``rmw_qos_profile_default``);
``sensor_data``
    best effort, volatile, keep last 5 (``rclcpp::SensorDataQoS()``), which drivers use for
    measurements they publish at a high rate.

A best-effort reader matches any writer, a reliable one only reliable writers; so the
controller subscribes to its inputs with ``sensor_data`` (whatever a driver publishes them
with, they arrive) and publishes its outputs with ``default`` (a reliable writer serves both
kinds of reader). Data go as XCDR1, the representation ``rmw_cyclonedds_cpp`` uses.

The domain is ``ROS_DOMAIN_ID`` (0 if unset), as for ROS 2; Cyclone DDS reads its
configuration (network interface, peers) from ``CYCLONEDDS_URI``.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Any

from ..errors import InvalidParameterError
from ..extras import optional_imports

with optional_imports("ros2"):
    from cyclonedds.builtin import (
        BuiltinDataReader,
        BuiltinTopicDcpsPublication,
        BuiltinTopicDcpsSubscription,
    )
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

from .msgs import ros_type_name
from .names import dds_topic

__all__ = [
    "PROFILES",
    "Endpoint",
    "Participant",
    "Profile",
    "domain_id",
    "endpoints",
]


@dataclass(frozen=True, slots=True)
class Profile:
    """A ROS 2 QoS profile: reliability and history depth (durability volatile).

    Attributes
    ----------
    name : str
    reliable : bool
    depth : int
        Keep last ``depth`` samples.
    """

    name: str
    reliable: bool
    depth: int

    def qos(self) -> Qos:
        """The DDS QoS of the profile."""
        reliability = (
            Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100))
            if self.reliable
            else Policy.Reliability.BestEffort
        )
        return Qos(
            reliability,
            Policy.Durability.Volatile,
            Policy.History.KeepLast(self.depth),
            Policy.DataRepresentation(use_cdrv0_representation=True),
        )


#: The profiles by name: ``default`` and ``sensor_data`` (see the module's docstring).
PROFILES = {
    "default": Profile("default", reliable=True, depth=10),
    "sensor_data": Profile("sensor_data", reliable=False, depth=5),
}


def domain_id() -> int:
    """The DDS domain: ``ROS_DOMAIN_ID``, 0 if unset."""
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return 0
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 232:
        raise InvalidParameterError("ROS_DOMAIN_ID", text, "an integer 0..232")
    return value


class Participant:
    """One DDS participant: the node's writers and readers.

    Parameters
    ----------
    domain : int, optional
        The DDS domain; :func:`domain_id` by default.
    """

    def __init__(self, domain: int | None = None) -> None:
        self.domain = domain_id() if domain is None else domain
        self.dp = DomainParticipant(self.domain)
        self._topics: dict[str, Any] = {}

    def _topic(self, name: str, msg_type: type) -> Any:
        topic = self._topics.get(name)
        if topic is None:
            topic = self._topics[name] = Topic(self.dp, dds_topic(name), msg_type)
        return topic

    def writer(self, name: str, msg_type: type, profile: str = "default") -> Any:
        """A writer of ``msg_type`` on the ROS 2 topic ``name`` (absolute)."""
        return DataWriter(self.dp, self._topic(name, msg_type), qos=PROFILES[profile].qos())

    def reader(self, name: str, msg_type: type, profile: str = "sensor_data") -> Any:
        """A reader of ``msg_type`` on the ROS 2 topic ``name`` (absolute)."""
        return DataReader(self.dp, self._topic(name, msg_type), qos=PROFILES[profile].qos())


@dataclass(frozen=True, slots=True)
class Endpoint:
    """A writer or reader that DDS discovery reports.

    Attributes
    ----------
    kind : str
        ``publisher`` or ``subscription``.
    topic : str
        The DDS topic (``rt/...``).
    ros_topic : str
        The ROS 2 name (``/...``), or "" for a topic outside ROS 2's ``rt/`` prefix.
    type_name, ros_type : str
        The DDS type name and its ROS 2 name.
    reliability, durability : str
    depth : int or None
        History depth (None: keep all).
    """

    kind: str
    topic: str
    ros_topic: str
    type_name: str
    ros_type: str
    reliability: str
    durability: str
    depth: int | None

    def line(self) -> str:
        """One line of a listing."""
        history = "keep all" if self.depth is None else f"keep last {self.depth}"
        return (
            f"{self.kind:<12} {self.topic:<40} {self.ros_type:<34} "
            f"{self.reliability}, {self.durability}, {history}"
        )


def _endpoint(kind: str, sample: Any) -> Endpoint:
    qos = sample.qos
    reliability = durability = "?"
    depth: int | None = None
    for p in qos:
        scope = p.__scope__
        name = str(p).split("(")[0].rsplit(".", 1)[-1]
        if scope == "Reliability":
            reliability = "reliable" if "Reliable" in str(p) else "best effort"
        elif scope == "Durability":
            durability = name.lower().replace("transientlocal", "transient local")
        elif scope == "History":
            depth = getattr(p, "depth", None)
    topic = str(sample.topic_name)
    return Endpoint(
        kind,
        topic,
        topic[2:] if topic.startswith("rt/") else "",
        str(sample.type_name),
        ros_type_name(str(sample.type_name)),
        reliability,
        durability,
        depth,
    )


def endpoints(participant: Participant, wait: float = 1.0) -> list[Endpoint]:
    """Every writer and reader on the participant's domain, from DDS's builtin topics.

    ``DCPSPublication`` and ``DCPSSubscription`` are what a DDS monitor reads; the
    participant's own endpoints are left out. Discovery takes a moment: the readers listen for
    ``wait`` s before the listing is taken.

    Returns
    -------
    list of Endpoint
        Sorted by topic, publishers first.
    """
    readers = [
        ("publisher", BuiltinDataReader(participant.dp, BuiltinTopicDcpsPublication)),
        ("subscription", BuiltinDataReader(participant.dp, BuiltinTopicDcpsSubscription)),
    ]
    time.sleep(wait)
    own = participant.dp.guid
    found = {}
    for kind, reader in readers:
        for sample in reader.read(N=10_000):
            if sample.participant_key == own:
                continue
            found[sample.key] = _endpoint(kind, sample)
    return sorted(found.values(), key=lambda e: (e.topic, e.kind != "publisher", e.type_name))
