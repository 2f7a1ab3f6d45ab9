"""A scripted ROS node for the tests: publishes Joy (and injected messages), records topics.

Run as its own process, ``python probe.py CONFIG.json``: rospy allows one ``init_node`` per
process, so the pytest process itself never becomes a node. CONFIG holds::

    {"name": "probe", "duration": 6.0, "out": "probe.json",
     "joy": {"topic": "joy", "rate": 50, "script": [[t_from, axes, buttons], ...],
             "until": 6.0},
     "inject": [{"topic": "tool_twist", "from": 2.0, "until": 2.2, "rate": 400,
                 "twist": [NaN, 0.0]},
                {"topic": "pad_wrench", "from": 0.0, "until": 6.0, "rate": 200,
                 "wrench": [[fx, fy, fz], [mx, my, mz]], "frame": "tool"}],
     "record": {"force_setpoint": "WrenchStamped", "status": "String", ...},
     "wait_for": ["force_setpoint"],
     "clock": {"rate": 200, "start": 1000.0,
               "script": [[t_from, step], [t_from, "jump", to], ...]}}

``clock`` publishes ``rosgraph_msgs/Clock`` on ``/clock`` at ``rate`` (wall Hz) from when the
probe starts: each message advances ROS time by the ``step`` (s) of the script entry in force
(0: a paused clock, the same time again); a ``jump`` entry sets it to ``to`` once; before the
first entry nothing is published.

Times are seconds since the probe printed ``started`` (after its publishers and the
subscriptions in ``wait_for`` are connected). The output JSON holds every published Joy
``[stamp, axes, buttons]`` and, per recorded topic, ``[arrival, stamp, values...]`` rows.
"""

from __future__ import annotations

import json
import math
import sys
import time
from typing import Any


def values(kind: str, msg: Any) -> list[Any]:
    if kind == "WrenchStamped":
        f = msg.wrench.force
        return [msg.header.stamp.to_sec(), f.x, f.y, f.z, msg.header.frame_id]
    if kind == "TwistStamped":
        v = msg.twist.linear
        return [msg.header.stamp.to_sec(), v.x, v.y, v.z]
    if kind == "Twist":  # unstamped, as a UR twist_controller takes it
        v, w = msg.linear, msg.angular
        return [None, v.x, v.y, v.z, w.x, w.y, w.z]
    if kind == "TwistStampedFrame":
        v = msg.twist.linear
        return [msg.header.stamp.to_sec(), v.x, v.y, v.z, msg.header.frame_id]
    if kind == "PoseStamped":
        p = msg.pose.position
        return [msg.header.stamp.to_sec(), p.x, p.y]
    if kind == "Float32":
        return [None, msg.data]
    if kind == "Float32MultiArray":
        return [None, [d.label for d in msg.layout.dim], list(msg.data)]
    if kind == "DiagnosticArray":
        return [
            msg.header.stamp.to_sec(),
            [
                [s.level, s.name, s.message, {kv.key: kv.value for kv in s.values}]
                for s in msg.status
            ],
        ]
    return [None, msg.data]


def main() -> None:
    # Imported here, not at the top: pytest's doctest collection imports every module of
    # tests/, also where ROS is not installed.
    import rospy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, Twist, TwistStamped, WrenchStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Joy
    from std_msgs.msg import Float32, Float32MultiArray, String

    types = {
        "WrenchStamped": WrenchStamped,
        "TwistStamped": TwistStamped,
        "TwistStampedFrame": TwistStamped,
        "Twist": Twist,
        "PoseStamped": PoseStamped,
        "Float32": Float32,
        "String": String,
        "Float32MultiArray": Float32MultiArray,
        "DiagnosticArray": DiagnosticArray,
    }
    with open(sys.argv[1], encoding="utf-8") as fh:
        cfg = json.load(fh)
    rospy.init_node(cfg.get("name", "probe"))
    records: dict[str, list[list[Any]]] = {topic: [] for topic in cfg.get("record", {})}
    subs = []
    for topic, kind in cfg.get("record", {}).items():

        def callback(msg: Any, topic: str = topic, kind: str = kind) -> None:
            records[topic].append([rospy.get_time(), *values(kind, msg)])

        subs.append(rospy.Subscriber(topic, types[kind], callback, queue_size=100000))
    joy = cfg.get("joy")
    joy_pub = rospy.Publisher(joy["topic"], Joy, queue_size=100) if joy else None
    injects = [
        (
            spec,
            rospy.Publisher(
                spec["topic"], WrenchStamped if "wrench" in spec else TwistStamped, queue_size=100
            ),
        )
        for spec in cfg.get("inject", [])
    ]

    clock = cfg.get("clock")
    clock_pub = rospy.Publisher("/clock", Clock, queue_size=100) if clock else None
    clock_now = float(clock["start"]) if clock else 0.0
    clock_sent: list[float] = []
    jumped: set[int] = set()

    deadline = time.monotonic() + 20.0
    waiting = [s for s in subs if s.name.lstrip("/") in cfg.get("wait_for", [])]
    while time.monotonic() < deadline and not rospy.is_shutdown():
        ready = joy_pub is None or joy_pub.get_num_connections() > 0
        ready = ready and all(p.get_num_connections() > 0 for _, p in injects)
        if ready and all(s.get_num_connections() > 0 for s in waiting):
            break
        time.sleep(0.02)
    else:
        print("probe: timed out waiting for connections", flush=True)
    print("started", flush=True)

    published: list[list[Any]] = []
    t0 = time.monotonic()
    period = 1.0 / joy["rate"] if joy else 0.01
    rates = [1.0 / spec["rate"] for spec, _ in injects]
    next_joy = 0.0
    next_clock = 0.0
    next_inject = [spec["from"] for spec, _ in injects]
    duration = float(cfg["duration"])
    while not rospy.is_shutdown():
        t = time.monotonic() - t0
        if t >= duration:
            break
        if clock_pub is not None and t >= next_clock:
            next_clock += 1.0 / clock["rate"]
            entries = [(k, e) for k, e in enumerate(clock["script"]) if e[0] <= t]
            if entries:
                k, entry = entries[-1]
                if entry[1] == "jump":
                    if k not in jumped:
                        jumped.add(k)
                        clock_now = float(entry[2])
                else:
                    clock_now += float(entry[1])
                msg = Clock()
                msg.clock = rospy.Time.from_sec(round(clock_now, 9))
                clock_pub.publish(msg)
                clock_sent.append(msg.clock.to_sec())
        if joy_pub is not None and t >= next_joy:
            next_joy += period
            if t < joy.get("until", math.inf):
                entry = [e for e in joy["script"] if e[0] <= t][-1]
                msg = Joy()
                msg.header.stamp = rospy.Time.now()
                msg.axes, msg.buttons = entry[1], entry[2]
                joy_pub.publish(msg)
                published.append([msg.header.stamp.to_sec(), list(entry[1]), list(entry[2])])
        for k, (spec, pub) in enumerate(injects):
            if spec["from"] <= t < spec["until"] and t >= next_inject[k]:
                next_inject[k] += rates[k]
                if "wrench" in spec:
                    w = WrenchStamped()
                    w.header.stamp = rospy.Time.now()
                    w.header.frame_id = spec.get("frame", "tool")
                    (fx, fy, fz), (mx, my, mz) = spec["wrench"]
                    w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = fx, fy, fz
                    w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = mx, my, mz
                    pub.publish(w)
                    continue
                msg = TwistStamped()
                msg.header.stamp = rospy.Time.now()
                msg.header.frame_id = "part"
                msg.twist.linear.x, msg.twist.linear.y = spec["twist"]
                pub.publish(msg)
        time.sleep(0.001)
    time.sleep(0.2)  # the last messages in flight
    with open(cfg["out"], "w", encoding="utf-8") as fh:
        json.dump({"joy": published, "records": records, "clock": clock_sent}, fh)
    print("done", flush=True)


if __name__ == "__main__":
    main()
