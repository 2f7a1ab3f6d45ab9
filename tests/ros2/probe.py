"""A scripted ROS 2 participant for the tests: publishes Joy over DDS, records topics.

Run as its own process, ``python probe.py CONFIG.json``, with ``ROS_DOMAIN_ID`` and
``CYCLONEDDS_URI`` in its environment. CONFIG holds::

    {"duration": 6.0, "out": "probe.json",
     "joy": {"topic": "/joy", "rate": 50, "script": [[t_from, axes, buttons], ...]},
     "record": {"/force_setpoint": "WrenchStamped", "/status": "String", ...},
     "wait_for": ["/force_setpoint"]}

Times are seconds since the probe printed ``started`` (once its Joy writer is matched and
every topic in ``wait_for`` has delivered a sample). The output JSON holds every published
Joy ``[stamp_ns, axes, buttons]``, per recorded topic ``[arrival_ns, stamp_ns, values...]``
rows, ``created_ns`` (before its participant was made) and ``started_ns``.
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any


def values(kind: str, msg: Any) -> list[Any]:
    def ns(header: Any) -> int:
        return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)

    if kind == "WrenchStamped":
        f = msg.wrench.force
        return [ns(msg.header), f.x, f.y, f.z, msg.header.frame_id]
    if kind == "TwistStamped":
        v = msg.twist.linear
        return [ns(msg.header), v.x, v.y, v.z, msg.header.frame_id]
    if kind == "PoseStamped":
        p = msg.pose.position
        return [ns(msg.header), p.x, p.y]
    return [None, msg.data]


def main() -> None:
    from teleosand.ros2 import msgs
    from teleosand.ros2.dds import Participant

    with open(sys.argv[1], encoding="utf-8") as fh:
        cfg = json.load(fh)
    created = time.time_ns()
    p = Participant()
    readers = {
        topic: (kind, p.reader(topic, getattr(msgs, kind), cfg.get("profile", "sensor_data")))
        for topic, kind in cfg.get("record", {}).items()
    }
    records: dict[str, list[list[Any]]] = {topic: [] for topic in readers}
    joy = cfg.get("joy")
    joy_writer = p.writer(joy["topic"], msgs.Joy, "default") if joy else None

    def poll() -> None:
        now = time.time_ns()
        for topic, (kind, reader) in readers.items():
            for sample in reader.take(N=256):
                if isinstance(sample, getattr(msgs, kind)):
                    records[topic].append([now, *values(kind, sample)])

    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        poll()
        ready = joy_writer is None or len(joy_writer.get_matched_subscriptions()) > 0
        if ready and all(records[t] for t in cfg.get("wait_for", [])):
            break
        time.sleep(0.005)
    else:
        print("probe: timed out waiting for the other nodes", flush=True)
    started = time.time_ns()
    print("started", flush=True)

    published: list[list[Any]] = []
    t0 = time.monotonic()
    period = 1.0 / joy["rate"] if joy else 0.01
    next_joy = 0.0
    duration = float(cfg["duration"])
    while (t := time.monotonic() - t0) < duration:
        if joy_writer is not None and t >= next_joy:
            next_joy += period
            entry = [e for e in joy["script"] if e[0] <= t][-1]
            stamp = time.time_ns()
            sec, nanosec = divmod(stamp, 1_000_000_000)
            msg = msgs.Joy(msgs.Header(msgs.Time(sec, nanosec), ""), entry[1], entry[2])
            joy_writer.write(msg)
            published.append([stamp, list(entry[1]), list(entry[2])])
        poll()
        time.sleep(0.001)
    end = time.monotonic() + 0.2  # the last messages in flight
    while time.monotonic() < end:
        poll()
        time.sleep(0.005)
    with open(cfg["out"], "w", encoding="utf-8") as fh:
        result = {"joy": published, "records": records, "started_ns": started}
        json.dump({**result, "created_ns": created}, fh)
    print("done", flush=True)


if __name__ == "__main__":
    main()
