"""Rate and jitter of the controller node's loop through ROS, against a plain sleep loop.

A real roscore on loopback, the simulated plant (200 Hz) and the controller node at each
rate (100 Hz and 500 Hz by default), driven by a Joy publisher in this process (trigger
pulled, stick swept left and right: depth control, the removal law every tick). This process
subscribes to the force setpoint for ``--seconds`` per rate and reports, from the messages'
header stamps (the tick times, taken right after the loop's sleep) and from their arrival
times here: mean period, its standard deviation, the 99th percentile of |period - 1/rate|,
and the ticks late by more than half a period; and the latency from stamp to arrival.

The baseline, measured in the same run under the same background (roscore and the plant
running, the controller stopped), is a plain loop in a fresh Python process that sleeps with
``time.sleep`` to the same absolute deadlines and does nothing else.

    .venv/bin/python benchmarks/bench_ros.py [--rates 100 500] [--seconds 10] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import xmlrpc.client
from pathlib import Path
from typing import Any

import numpy as np

from _report import add_json_option, write_json

BASELINE = r"""
import json, sys, time
rate, seconds = float(sys.argv[1]), float(sys.argv[2])
period, stamps = 1.0 / rate, []
t0 = time.monotonic()
k = 0
while True:
    now = time.monotonic()
    stamps.append(now)
    if now - t0 >= seconds:
        break
    k += 1
    deadline = t0 + k * period
    if deadline > now:
        time.sleep(deadline - now)
print(json.dumps(stamps))
"""


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def stats(times: np.ndarray, rate: float) -> dict[str, float]:
    """Period statistics of a series of tick times, s."""
    d = np.diff(np.sort(times))
    err = np.abs(d - 1.0 / rate)
    return {
        "ticks": int(times.size),
        "achieved_rate_hz": float(1.0 / d.mean()),
        "period_mean_ms": float(d.mean() * 1e3),
        "period_std_ms": float(d.std() * 1e3),
        "period_error_p99_ms": float(np.percentile(err, 99) * 1e3),
        "period_error_max_ms": float(err.max() * 1e3),
        "late_ticks": int(np.sum(d > 1.5 / rate)),
    }


class World:
    """roscore and the nodes, each a process group stopped by its PID."""

    def __init__(self, tmp: Path) -> None:
        self.port = free_port()
        self.tmp = tmp
        self.env = dict(os.environ)
        self.env.update(
            ROS_MASTER_URI=f"http://127.0.0.1:{self.port}",
            ROS_IP="127.0.0.1",
            ROS_HOSTNAME="127.0.0.1",
            ROS_HOME=str(tmp / "ros_home"),
            ROS_LOG_DIR=str(tmp / "ros_log"),
        )
        self.procs: list[subprocess.Popen[bytes]] = []

    def start(self, name: str, argv: list[str]) -> subprocess.Popen[bytes]:
        with (self.tmp / f"{name}.log").open("wb") as log:
            p = subprocess.Popen(
                argv, stdout=log, stderr=subprocess.STDOUT, env=self.env, start_new_session=True
            )
        self.procs.append(p)
        return p

    def stop(self, p: subprocess.Popen[bytes]) -> None:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
            try:
                p.wait(8.0)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(5.0)

    def stop_all(self) -> None:
        for p in reversed(self.procs):
            self.stop(p)

    def wait_master(self) -> None:
        uri = self.env["ROS_MASTER_URI"]
        for _ in range(200):
            try:
                with xmlrpc.client.ServerProxy(uri) as m:
                    m.getPid("/bench")
                return
            except OSError:
                time.sleep(0.05)
        raise RuntimeError("roscore did not start")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", type=float, nargs="+", default=[100.0, 500.0])
    parser.add_argument("--seconds", type=float, default=10.0, help="per rate (default 10)")
    add_json_option(parser)
    args = parser.parse_args()

    tmp = Path(tempfile.mkdtemp(prefix="bench_ros_"))
    world = World(tmp)
    os.environ.update({k: world.env[k] for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME")})
    py = sys.executable
    results: dict[str, Any] = {
        "machine": platform.platform(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "seconds_per_rate": args.seconds,
        "rates": {},
    }
    try:
        world.start("roscore", ["roscore", "-p", str(world.port)])
        world.wait_master()
        import rospy  # after ROS_MASTER_URI is set: rospy reads it at init
        from sensor_msgs.msg import Joy

        rospy.init_node("bench_ros", disable_signals=True)
        world.start("plant", [py, "-m", "teleosand", "ros-plant", "_rate:=200Hz"])
        received: list[tuple[float, float]] = []
        lock = threading.Lock()

        def on_force(msg: Any) -> None:
            arrival = time.time()
            with lock:
                received.append((msg.header.stamp.to_sec(), arrival))

        from geometry_msgs.msg import WrenchStamped

        rospy.Subscriber("force_setpoint", WrenchStamped, on_force, queue_size=100000)
        joy = rospy.Publisher("joy", Joy, queue_size=10)
        stop_joy = threading.Event()

        def publish_joy() -> None:
            t0 = time.monotonic()
            while not stop_joy.is_set():
                t = time.monotonic() - t0
                msg = Joy()
                msg.header.stamp = rospy.Time.now()
                stick = 1.0 if int(t) % 2 == 0 else -1.0  # joy_node: +1 is left
                msg.axes, msg.buttons = [stick, 0.0, 1.0, 0.0, 0.0, -1.0], [0, 0, 0, 0]
                joy.publish(msg)
                time.sleep(0.02)

        threading.Thread(target=publish_joy, daemon=True).start()
        for rate in args.rates:
            node = world.start(
                f"controller-{rate:g}",
                [py, "-m", "teleosand", "ros-node", f"_rate:={rate:g}Hz"],
            )
            deadline = time.monotonic() + 60.0
            while time.monotonic() < deadline:  # its first setpoints: it runs
                with lock:
                    if len(received) > rate:
                        break
                time.sleep(0.1)
            time.sleep(1.0)  # past start-up
            with lock:
                received.clear()
            load0 = os.getloadavg()[0]
            time.sleep(args.seconds)
            with lock:
                got = np.array(received)
            load1 = os.getloadavg()[0]
            world.stop(node)
            world.procs.remove(node)
            stamps, arrivals = got[:, 0], got[:, 1]
            base = subprocess.run(
                [py, "-c", BASELINE, str(rate), str(args.seconds)],
                capture_output=True,
                text=True,
                check=True,
            )
            baseline = np.array(json.loads(base.stdout))
            latency = (arrivals - stamps) * 1e3
            ros_stats = stats(stamps, rate)
            base_stats = stats(baseline, rate)
            results["rates"][f"{rate:g}"] = {
                "ros_stamps": ros_stats,
                "ros_arrivals": stats(arrivals, rate),
                "latency_ms": {
                    "mean": float(latency.mean()),
                    "p99": float(np.percentile(latency, 99)),
                    "max": float(latency.max()),
                },
                "baseline_sleep_loop": base_stats,
                "std_ratio_ros_to_baseline": ros_stats["period_std_ms"]
                / base_stats["period_std_ms"],
                "p99_ratio_ros_to_baseline": ros_stats["period_error_p99_ms"]
                / base_stats["period_error_p99_ms"],
                "load_average": [load0, load1],
            }
        stop_joy.set()
        rospy.signal_shutdown("done")
    finally:
        world.stop_all()

    if args.json:
        write_json(results, args.json)
        if args.json == "-":
            return
    print(f"{results['machine']}, {results['cpus']} CPUs, Python {results['python']}")
    head = "rate   source            ticks   rate Hz  mean ms  std ms  p99|err| ms  late"
    print(head)
    for rate, r in results["rates"].items():
        for name in ("ros_stamps", "ros_arrivals", "baseline_sleep_loop"):
            s = r[name]
            print(
                f"{rate:>5}  {name:<16} {s['ticks']:>6} {s['achieved_rate_hz']:>9.2f} "
                f"{s['period_mean_ms']:>8.3f} {s['period_std_ms']:>7.3f} "
                f"{s['period_error_p99_ms']:>11.3f} {s['late_ticks']:>5}"
            )
        lat = r["latency_ms"]
        print(
            f"{rate:>5}  stamp->arrival latency: mean {lat['mean']:.3f} ms, p99 {lat['p99']:.3f} ms"
            f"; std ratio ROS/baseline {r['std_ratio_ros_to_baseline']:.1f}"
        )


if __name__ == "__main__":
    main()
