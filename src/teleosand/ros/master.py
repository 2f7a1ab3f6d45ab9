"""Re-registration with a restarted ROS master.

rospy registers a node's topics with the master once, at start-up. A master that dies and
comes back has forgotten them: connections already made keep working (they are peer to
peer), but no new subscriber finds the node, and the node learns of no new publisher.
:class:`MasterWatch` asks the master for its PID every ``period`` s on a thread of its own;
when the PID changes, or the master answers again after an outage, it registers the node's
publications and subscriptions anew and hands each subscription's publisher list to the
node's own slave API (``publisherUpdate``), as the master would. It uses the public XML-RPC
APIs of the master and of the node only, with a timeout, so a hung master cannot stall it
for long, and it never touches the control loop's thread.

The node's logger services (``~get_loggers``, ``~set_logger_level``) are not re-registered:
the slave API does not list services.
"""

from __future__ import annotations

import http.client
import threading
import xmlrpc.client
from typing import Any

from ._ros1 import require_ros, rosgraph, rospy

__all__ = ["MasterWatch"]


class _TimeoutTransport(xmlrpc.client.Transport):
    def __init__(self, timeout: float) -> None:
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host: Any) -> http.client.HTTPConnection:
        conn = super().make_connection(host)
        conn.timeout = self._timeout
        return conn


def _call(uri: str, timeout: float, method: str, *args: Any) -> Any:
    """One XML-RPC call, its connection closed after it; ROS answers ``[code, msg, value]``."""
    transport = _TimeoutTransport(timeout)
    with xmlrpc.client.ServerProxy(uri, transport=transport, allow_none=True) as proxy:
        return getattr(proxy, method)(*args)


class MasterWatch:
    """Watch the master from a daemon thread; re-register the node when it is new.

    Parameters
    ----------
    period : float
        Time between checks, s.
    timeout : float
        XML-RPC timeout, s.

    Attributes
    ----------
    registrations : int
        How many times the node re-registered.
    outages : int
        How many times the master stopped answering.
    """

    def __init__(self, period: float = 0.5, timeout: float = 1.0) -> None:
        require_ros()
        self.period = float(period)
        self.timeout = float(timeout)
        self.registrations = 0
        self.outages = 0
        self._caller_id = rospy.get_name()
        self._master_uri = rosgraph.get_master_uri()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="master-watch", daemon=True)

    def start(self) -> MasterWatch:
        """Start watching."""
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop watching (does not wait for a check in progress)."""
        self._stop.set()

    def _pid(self) -> int | None:
        try:
            code, _, pid = _call(self._master_uri, self.timeout, "getPid", self._caller_id)
        except (OSError, xmlrpc.client.Error, http.client.HTTPException):
            return None
        return int(pid) if code == 1 else None

    def _run(self) -> None:
        known: int | None = self._pid()
        reachable = known is not None
        while not self._stop.wait(self.period) and not rospy.is_shutdown():
            pid = self._pid()
            if pid is None:
                if reachable:
                    self.outages += 1
                    rospy.logwarn("ROS master %s is not answering", self._master_uri)
                reachable = False
                continue
            if not reachable or pid != known:
                # Idempotent on the master: registering again what it knows does no harm.
                try:
                    self.register()
                except (OSError, xmlrpc.client.Error, http.client.HTTPException) as err:
                    rospy.logwarn("re-registration with the ROS master failed: %s", err)
                    continue  # try again at the next check
                rospy.loginfo(
                    "ROS master %s (pid %d) is back: re-registered", self._master_uri, pid
                )
            known, reachable = pid, True

    def register(self) -> None:
        """Register every publication and subscription of this node with the master."""
        node = rospy.core.get_node_uri()
        master, wait, me = self._master_uri, self.timeout, self._caller_id
        _, _, publications = _call(node, wait, "getPublications", me)
        _, _, subscriptions = _call(node, wait, "getSubscriptions", me)
        for topic, msg_type in publications:
            _call(master, wait, "registerPublisher", me, topic, msg_type, node)
        for topic, msg_type in subscriptions:
            code, _, publishers = _call(
                master, wait, "registerSubscriber", me, topic, msg_type, node
            )
            if code == 1:
                _call(node, wait, "publisherUpdate", "/master", topic, publishers)
        self.registrations += 1
