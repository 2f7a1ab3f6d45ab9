"""Sessions as ROS 2 and ROS 1 bags without ROS, and their replay through the controller.

:class:`BagRecorder` writes, with the ``rosbags`` library (the ``bags`` extra), what the
controller took and sent in each tick: the input messages under their topics with the tick's
time as the log time, the outputs likewise, and one ``std_msgs/String`` on
``/teleosand/session`` with the node's parameters and the topic of each port. A path ending
in ``.bag`` is a ROS 1 bag (``rosbag play``, ``rqt_bag``); any other is a ROS 2 bag folder
(``ros2 bag play``) in MCAP or sqlite3 storage.

:func:`replay` reads either kind and feeds the session, tick by tick, through a fresh
:class:`~teleosand.ros2.ports.ControllerCore` built from the recorded parameters: the inputs
each tick took, at the tick's time. It reports how the replayed force setpoints and velocity
commands differ from the recorded ones; on a bag the node wrote itself, they do not.
"""

from __future__ import annotations

import json
import math
import queue
import threading
from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import __version__
from ..errors import FileFormatError
from ..extras import optional_imports
from ..ros.settings import ControllerNodeSettings, controller_config_from_params, load_part
from .ports import INPUTS, ControllerCore

with optional_imports("bags"):
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag1 import Writer as Ros1Writer
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Ros2Writer
    from rosbags.typesys import Stores, get_typestore

__all__ = ["SESSION_TOPIC", "BagRecorder", "Replay", "replay", "session_record"]

#: The topic of the session's description in a bag.
SESSION_TOPIC = "/teleosand/session"
_STRING = "std_msgs/msg/String"
_STORAGE = {"mcap": "MCAP", "sqlite3": "SQLITE3"}


def session_record(node: str, params: Mapping[str, Any], topics: Mapping[str, str]) -> str:
    """The JSON of a session's description: node, parameters, topic of each port."""
    return json.dumps(
        {"node": node, "teleosand": __version__, "params": dict(params), "topics": dict(topics)},
        sort_keys=True,
    )


def _ros_type(msg_type: type) -> str:
    """``pkg/msg/Type`` of an IDL class of :mod:`.msgs`."""
    from .msgs import ros_type_name

    return ros_type_name(str(msg_type.__idl_typename__))  # type: ignore[attr-defined]


class BagRecorder:
    """Write a session into a bag on a thread of its own, so that the loop never waits on disk.

    Parameters
    ----------
    path : str or Path
        ``*.bag``: a ROS 1 bag; otherwise a ROS 2 bag folder (which must not exist yet).
    session : str
        The session's JSON (:func:`session_record`), written first.
    storage : str
        ``mcap`` or ``sqlite3``, for a ROS 2 bag.
    """

    def __init__(self, path: str | Path, session: str, *, storage: str = "mcap") -> None:
        self.path = Path(path)
        self.ros1 = self.path.suffix == ".bag"
        if storage not in _STORAGE:
            raise FileFormatError(f"bag storage {storage!r}: mcap or sqlite3")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.typestore = get_typestore(Stores.ROS2_HUMBLE)
        # A ROS 1 bag's connections carry the ROS 1 definitions (std_msgs/Header with seq).
        self._defs = get_typestore(Stores.ROS1_NOETIC) if self.ros1 else self.typestore
        self._storage = storage
        self._writer: Any = None
        self._connections: dict[str, Any] = {}
        self._queue: queue.Queue[tuple[str, str, int, bytes] | None] = queue.Queue()
        self._session = session
        self._first = True
        self.count = 0
        self.error: BaseException | None = None
        # sqlite3 objects belong to the thread that made them: the writer lives on its own.
        self._opened = threading.Event()
        self._thread = threading.Thread(target=self._drain, name="bag", daemon=True)
        self._thread.start()
        self._opened.wait()
        if self.error is not None:
            raise self.error

    def write(self, topic: str, msg_type: type, t_ns: int, msg: Any) -> None:
        """Queue one message (an IDL object of :mod:`.msgs`) at log time ``t_ns``."""
        if self._first:
            self._first = False
            self._queue.put((SESSION_TOPIC, _STRING, t_ns, self._string(self._session)))
        self._queue.put((topic, _ros_type(msg_type), t_ns, msg.serialize()))

    def _string(self, text: str) -> bytes:
        from .msgs import String

        return bytes(String(text).serialize())

    def _open(self) -> Any:
        if self.ros1:
            return Ros1Writer(self.path)
        plugin = getattr(StoragePlugin, _STORAGE[self._storage])
        return Ros2Writer(self.path, version=9, storage_plugin=plugin)

    def _drain(self) -> None:
        try:
            self._writer = self._open()
            self._writer.open()
        except Exception as err:  # the path exists, a folder cannot be made, ...
            self.error = err
            return
        finally:
            self._opened.set()
        try:
            while (item := self._queue.get()) is not None:
                topic, msgtype, t_ns, cdr = item
                conn = self._connections.get(topic)
                if conn is None:
                    conn = self._connections[topic] = self._writer.add_connection(
                        topic, msgtype, typestore=self._defs
                    )
                data = self.typestore.cdr_to_ros1(cdr, msgtype) if self.ros1 else cdr
                self._writer.write(conn, t_ns, data)
                self.count += 1
        except Exception as err:  # kept for close(): the loop must not stop for a bag
            self.error = err
        finally:
            self._writer.close()

    def close(self) -> None:
        """Write what is queued and close the bag; raise what went wrong in writing it."""
        self._queue.put(None)
        self._thread.join()
        if self.error is not None:
            raise self.error


@dataclass
class Replay:
    """The differences between a recorded session and its replay through the controller.

    Attributes
    ----------
    ticks : int
        Ticks replayed (one per recorded force setpoint).
    force_max_difference : float
        Largest |replayed - recorded| force setpoint, N.
    force_differences : int
        Ticks whose force setpoint differs at all.
    velocity_max_difference : float
        Largest difference of the velocity command's components, m/s.
    velocity_differences : int
    inputs : dict of int
        Input messages fed, per port.
    reasons : dict of int
        Ticks per command reason of the replay.
    """

    ticks: int = 0
    force_max_difference: float = 0.0
    force_differences: int = 0
    velocity_max_difference: float = 0.0
    velocity_differences: int = 0
    inputs: dict[str, int] = field(default_factory=dict)
    reasons: dict[str, int] = field(default_factory=dict)

    @property
    def identical(self) -> bool:
        """Whether every replayed output equals the recorded one."""
        return self.force_differences == 0 and self.velocity_differences == 0


def replay(path: str | Path) -> Replay:
    """Feed a recorded session through the controller offline; see :class:`Replay`.

    Parameters
    ----------
    path : str or Path
        A ROS 1 bag (``*.bag``) or a ROS 2 bag folder that a teleosand node recorded.

    Raises
    ------
    FileFormatError
        Not a bag, or a bag without a teleosand session.
    """
    path = Path(path)
    try:
        reader = AnyReader([path])
        reader.open()
    except Exception as err:  # rosbags raises its own errors for every kind of bad file
        raise FileFormatError(f"{path}: not a ROS 1 or ROS 2 bag ({err})") from err
    try:
        return _replay(reader, path)
    finally:
        reader.close()


def _replay(reader: Any, path: Path) -> Replay:
    sessions = [c for c in reader.connections if c.topic == SESSION_TOPIC]
    if not sessions:
        raise FileFormatError(f"{path}: no {SESSION_TOPIC}: not a session teleosand recorded")
    session: dict[str, Any] | None = None
    for conn, _, raw in reader.messages(connections=sessions):
        session = json.loads(reader.deserialize(raw, conn.msgtype).data)
        break
    assert session is not None
    params, topics = session["params"], session["topics"]
    settings = ControllerNodeSettings.from_params(params)
    config = controller_config_from_params(params, settings.config or None)
    port_of = {topic: port for port, topic in topics.items()}

    # One tick per recorded force setpoint; the inputs of a tick share its log time.
    ticks: dict[int, dict[str, Any]] = defaultdict(dict)
    inputs: dict[int, list[tuple[str, Any]]] = defaultdict(list)
    counts: dict[str, int] = defaultdict(int)
    for conn, t_ns, raw in reader.messages():
        port = port_of.get(conn.topic)
        if port is None:
            continue
        msg = reader.deserialize(raw, conn.msgtype)
        if port in INPUTS:
            inputs[t_ns].append((port, msg))
            counts[port] += 1
        elif port == "force_setpoint":
            on_axis = float(getattr(msg.wrench.force, settings.force_axis))
            ticks[t_ns].setdefault("force", settings.force_sign * on_axis)
        elif port == "twist_command":
            v = msg.twist.linear
            ticks[t_ns].setdefault("velocity", (float(v.x), float(v.y)))

    got: dict[str, Any] = {}

    def sink(port: str, t_ns: int, value: Any) -> None:
        got.setdefault(port, value)

    core = ControllerCore(settings, config, load_part(settings.part), topics, sink)
    result = Replay(inputs=dict(counts))
    reasons: dict[str, int] = defaultdict(int)
    for t_ns in sorted(ticks):
        for port, msg in inputs.get(t_ns, ()):
            core.put(port, msg, t_ns)
        got.clear()
        cmd = core.tick(t_ns)
        reasons[cmd.reason.value] += 1
        result.ticks += 1
        want = ticks[t_ns]
        if "force" in want:
            d = abs(float(got["force_setpoint"]) - want["force"])
            if d != 0.0 or math.isnan(d):
                result.force_differences += 1
                result.force_max_difference = max(result.force_max_difference, d)
        if "velocity" in want:
            v = got["twist_command"]
            d = max(abs(v[0] - want["velocity"][0]), abs(v[1] - want["velocity"][1]))
            if d != 0.0 or math.isnan(d):
                result.velocity_differences += 1
                result.velocity_max_difference = max(result.velocity_max_difference, d)
    result.reasons = dict(reasons)
    return result
