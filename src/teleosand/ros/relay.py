"""The force-setpoint relay: a watchdog of its own, next to a driver that holds the last force.

Some force-unit drivers (the FerRobotics ACF's, ROS 1 and ROS 2) keep applying the last force
they were sent and have no command timeout: a controller that is SIGKILLed or hangs leaves
the pad pressing with its last setpoint. The relay runs as a separate process beside the
driver, forwards every setpoint the controller publishes to the driver's topic as it arrives,
and publishes zero force instead, at a steady ``~rate``, while the newest setpoint is older
than ``~timeout`` (or, with ``~topics/heartbeat`` set, while that topic is older than
``~heartbeat_timeout``), or is not a force the pad can take (NaN, infinite, negative). It
forwards again from the first fresh setpoint. On shutdown it publishes zero.

Ages are measured on the monotonic clock from each message's arrival, not from its stamp:
a controller whose clock is wrong, or a paused ``/clock``, cannot keep the setpoint fresh.
:class:`SetpointGate` is the decision, plain Python; :class:`RelayNode` puts it behind topics.

Examples
--------
>>> gate = SetpointGate(timeout=0.15)
>>> gate.decide(0.0).reason
'no-setpoint'
>>> gate.setpoint(12.0, 1.0).force
12.0
>>> gate.decide(1.1).force, gate.decide(1.2).reason
(12.0, 'stale-setpoint')
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import ParameterOutOfRangeError
from ..files.reader import Fields
from ._ros1 import Float32, WrenchStamped, require_ros, rospy
from .master import MasterWatch
from .node import private_params, run_node
from .pacing import Pacer
from .settings import ROS_SOURCE

__all__ = [
    "RelayDecision",
    "RelayNode",
    "RelayNodeSettings",
    "RelayTopics",
    "SetpointGate",
    "run_relay_node",
]

_QUEUE = 10

FORWARD = "forward"
NO_SETPOINT = "no-setpoint"
STALE_SETPOINT = "stale-setpoint"
STALE_HEARTBEAT = "stale-heartbeat"
INVALID_SETPOINT = "invalid-setpoint"


@dataclass(frozen=True, slots=True)
class RelayDecision:
    """What goes to the driver now.

    Attributes
    ----------
    force : float
        N, >= 0; 0 whenever ``reason`` is not ``"forward"``.
    reason : str
        ``forward``, ``no-setpoint``, ``stale-setpoint``, ``stale-heartbeat`` or
        ``invalid-setpoint``.
    """

    force: float
    reason: str

    @property
    def forwarding(self) -> bool:
        """Whether the controller's setpoint goes through."""
        return self.reason == FORWARD


class SetpointGate:
    """The relay's decision: the controller's setpoint while it is fresh and valid, else zero.

    Parameters
    ----------
    timeout : float
        Oldest setpoint that is still forwarded, s (> 0).
    heartbeat_timeout : float, optional
        Oldest heartbeat with which setpoints are still forwarded, s (> 0); None when the
        setpoints are the only heartbeat.

    Notes
    -----
    Times are seconds on one monotonic clock, the arrival of each message.
    """

    def __init__(self, timeout: float, heartbeat_timeout: float | None = None) -> None:
        for name, value in (("timeout", timeout), ("heartbeat_timeout", heartbeat_timeout)):
            if value is not None and not (math.isfinite(value) and value > 0.0):
                raise ParameterOutOfRangeError(name, value, "finite and > 0 s")
        self.timeout = float(timeout)
        self.heartbeat_timeout = heartbeat_timeout
        self._setpoint: tuple[float, float] | None = None
        self._heartbeat: float | None = None

    def heartbeat(self, t: float) -> None:
        """A heartbeat arrived at ``t`` (s)."""
        self._heartbeat = t

    def setpoint(self, force: float, t: float) -> RelayDecision:
        """A setpoint of ``force`` (N) arrived at ``t`` (s); return what to send for it now."""
        self._setpoint = (float(force), t)
        return self.decide(t)

    def decide(self, t: float) -> RelayDecision:
        """What the driver should have at ``t`` (s)."""
        if self._setpoint is None:
            return RelayDecision(0.0, NO_SETPOINT)
        force, at = self._setpoint
        if not (math.isfinite(force) and force >= 0.0):
            return RelayDecision(0.0, INVALID_SETPOINT)
        if t - at > self.timeout:
            return RelayDecision(0.0, STALE_SETPOINT)
        if self.heartbeat_timeout is not None and (
            self._heartbeat is None or t - self._heartbeat > self.heartbeat_timeout
        ):
            return RelayDecision(0.0, STALE_HEARTBEAT)
        return RelayDecision(force, FORWARD)


@dataclass(frozen=True, slots=True)
class RelayTopics:
    """Topic names of the relay (``~topics/<field>``); "" leaves one out.

    Attributes
    ----------
    setpoint : str
        In, ``geometry_msgs/WrenchStamped``: the controller's setpoint, ``wrench.force.z``, N.
    setpoint_scalar : str
        In, ``std_msgs/Float32``: the controller's scalar setpoint, N (off by default).
    heartbeat : str
        In, any type: the controller's heartbeat, e.g. its ``status`` (off by default: the
        setpoints are the heartbeat).
    command : str
        Out, ``geometry_msgs/WrenchStamped``: to the driver, ``wrench.force.z``, N.
    command_scalar : str
        Out, ``std_msgs/Float32``: to the driver, N (the ACF drivers take a scalar force).
    """

    setpoint: str = "force_setpoint"
    setpoint_scalar: str = ""
    heartbeat: str = ""
    command: str = "force_command"
    command_scalar: str = "force_command_scalar"


@dataclass(frozen=True, slots=True)
class RelayNodeSettings:
    """The relay's parameters.

    Attributes
    ----------
    timeout : float
        Setpoints older than this give way to zero force, s (``~timeout``, 150 ms).
    heartbeat_timeout : float
        Without a heartbeat this long, zero force, s (``~heartbeat_timeout``, 300 ms; used
        only with ``~topics/heartbeat``).
    rate : float
        How often the relay checks the ages and publishes zero while the controller is
        gone, Hz (``~rate``, 200 Hz).
    tool_frame : str
        ``frame_id`` of the wrench it publishes (``~tool_frame``, ``tool``).
    topics : RelayTopics
    master_check_period : float
        s, as for the controller node.

    Examples
    --------
    >>> s = RelayNodeSettings.from_params({"timeout": "100ms", "topics": {"heartbeat": "status"}})
    >>> s.timeout, s.topics.heartbeat, s.topics.command_scalar
    (0.1, 'status', 'force_command_scalar')
    """

    timeout: float = 0.15
    heartbeat_timeout: float = 0.3
    rate: float = 200.0
    tool_frame: str = "tool"
    topics: RelayTopics = field(default_factory=RelayTopics)
    master_check_period: float = 0.5

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> RelayNodeSettings:
        """Read the relay's private parameters (units written out, as for the other nodes)."""
        p = Fields(params, source=ROS_SOURCE, style="ros")
        d = cls()
        topics = p.sub("topics", {})
        t = RelayTopics(
            **{name: topics.text(name, getattr(d.topics, name)) for name in RelayTopics.__slots__}
        )
        topics.finish()
        if not (t.setpoint or t.setpoint_scalar):
            raise topics.error("setpoint", "", "a topic: ~topics/setpoint or setpoint_scalar")
        if not (t.command or t.command_scalar):
            raise topics.error("command", "", "a topic: ~topics/command or command_scalar")
        settings = cls(
            timeout=p.quantity("timeout", "s", d.timeout, low=0.0, strict=True),
            heartbeat_timeout=p.quantity(
                "heartbeat_timeout", "s", d.heartbeat_timeout, low=0.0, strict=True
            ),
            rate=p.quantity("rate", "Hz", d.rate, low=0.0, strict=True),
            tool_frame=p.text("tool_frame", d.tool_frame),
            topics=t,
            master_check_period=p.quantity(
                "master_check_period", "s", d.master_check_period, low=0.0, strict=True
            ),
        )
        p.finish()
        return settings


class RelayNode:
    """The relay behind topics; call :meth:`spin`.

    Parameters
    ----------
    settings : RelayNodeSettings

    Notes
    -----
    ``rospy.init_node`` must have been called. Setpoints are forwarded on rospy's thread as
    they arrive; the zeros come from a thread of their own at ``~rate``. Both publish under
    one lock, so that a zero and a forwarded setpoint cannot overtake each other.
    """

    def __init__(self, settings: RelayNodeSettings) -> None:
        require_ros()
        s = settings
        self.settings = s
        t = s.topics
        self.gate = SetpointGate(s.timeout, s.heartbeat_timeout if t.heartbeat else None)
        self._lock = threading.Lock()
        self._stopping = False
        self._last: RelayDecision | None = None
        self.forwarded = 0
        self.zeros = 0
        self._wrench = (
            rospy.Publisher(t.command, WrenchStamped, queue_size=_QUEUE) if t.command else None
        )
        self._scalar = (
            rospy.Publisher(t.command_scalar, Float32, queue_size=_QUEUE)
            if t.command_scalar
            else None
        )
        self._subscribers = []
        if t.setpoint:
            self._subscribers.append(
                rospy.Subscriber(t.setpoint, WrenchStamped, self._on_wrench, queue_size=1)
            )
        if t.setpoint_scalar:
            self._subscribers.append(
                rospy.Subscriber(t.setpoint_scalar, Float32, self._on_scalar, queue_size=1)
            )
        if t.heartbeat:
            self._subscribers.append(
                rospy.Subscriber(t.heartbeat, rospy.AnyMsg, self._on_heartbeat, queue_size=1)
            )
        self.pacer = Pacer(s.rate)
        self.master_watch = MasterWatch(s.master_check_period)
        self._thread = threading.Thread(target=self._run, name="relay", daemon=True)

    def _on_wrench(self, msg: Any) -> None:
        self._on_setpoint(float(msg.wrench.force.z))

    def _on_scalar(self, msg: Any) -> None:
        self._on_setpoint(float(msg.data))

    def _on_heartbeat(self, msg: Any) -> None:
        with self._lock:
            self.gate.heartbeat(time.monotonic())

    def _on_setpoint(self, force: float) -> None:
        with self._lock:
            if self._stopping:
                return
            decision = self.gate.setpoint(force, time.monotonic())
            self._report(decision)
            self._publish(decision.force)
            if decision.forwarding:
                self.forwarded += 1
            else:
                self.zeros += 1

    def _report(self, decision: RelayDecision) -> None:
        last = self._last
        self._last = decision
        if last is None or last.reason != decision.reason:
            if decision.forwarding:
                rospy.loginfo("relay: forwarding the controller's force setpoints")
            else:
                rospy.logwarn("relay: zero force (%s)", decision.reason)

    def _publish(self, force: float) -> None:
        if self._wrench is not None:
            msg = WrenchStamped()
            msg.header.stamp = rospy.Time.now()
            msg.header.frame_id = self.settings.tool_frame
            msg.wrench.force.z = force
            self._wrench.publish(msg)
        if self._scalar is not None:
            self._scalar.publish(Float32(force))

    def tick(self) -> None:
        """Publish zero if the controller's setpoint may not stand now."""
        with self._lock:
            if self._stopping:
                return
            decision = self.gate.decide(time.monotonic())
            self._report(decision)
            if not decision.forwarding:
                self._publish(0.0)
                self.zeros += 1

    def _run(self) -> None:
        try:
            while not rospy.is_shutdown():
                self.pacer.wait()
                self.tick()
        except Exception as err:  # a bug: without this thread no zero comes, so stop loudly
            rospy.logfatal("relay failed: %r", err)
            rospy.signal_shutdown(f"relay failed: {err!r}")
            raise

    def _shutdown(self) -> None:
        with self._lock:
            self._stopping = True
            self._publish(0.0)
        time.sleep(0.1)  # the publishers' threads send the zero before rospy closes them
        self.master_watch.stop()

    def spin(self) -> None:
        """Run until shutdown: the zeros on their thread, rospy on this one."""
        rospy.on_shutdown(self._shutdown)
        self.master_watch.start()
        self._thread.start()
        s, t = self.settings, self.settings.topics
        rospy.loginfo(
            "teleosand relay: %s -> %s, zero after %.0f ms, checked at %g Hz",
            " + ".join(x for x in (t.setpoint, t.setpoint_scalar) if x),
            " + ".join(x for x in (t.command, t.command_scalar) if x),
            s.timeout * 1e3,
            s.rate,
        )
        rospy.spin()
        self._thread.join(timeout=1.0)


def run_relay_node(name: str, ros_args: Sequence[str], defaults: Mapping[str, Any]) -> int:
    """Start the relay and spin until shutdown; 0 on a clean exit (see
    :func:`teleosand.ros.node.run_controller_node` for the arguments)."""
    return run_node(
        name, ros_args, lambda: RelayNode(RelayNodeSettings.from_params(private_params(defaults)))
    )
