"""``teleosand ros2-node``, ``ros2-plant``, ``dds-topics`` and ``replay``: ROS 2 over DDS, bags.

The nodes take ROS 2's command-line arguments after ``--ros-args``: ``-r from:=to``
remappings, ``-r __ns:=/cell1`` and ``-r __node:=name``, ``-p name:=value`` parameters
(those of the ROS 1 nodes, dots for namespaces: ``-p limits.max_force:=40N``). The options
before ``--ros-args`` are conveniences for the most used parameters; ``-p`` wins over them.
cyclonedds and rosbags are imported only when a command needs them.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..teleop.plants import PLANTS
from ._options import command, quantity

__all__ = ["add_parsers"]


def _ros_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--ros-args",
        dest="ros_args",
        nargs=argparse.REMAINDER,
        default=[],
        help="ROS 2 arguments, to the end: -r joy:=/gamepad -r __ns:=/cell1 -p rate:=500Hz",
    )


def add_parsers(sub: Any) -> None:
    """Add the ROS 2 and bag commands to an ``argparse`` subparsers object."""
    p = command(sub, "ros2-node", _cmd_ros2_node)
    p.add_argument("--config", metavar="TOML", help="controller configuration file (config)")
    p.add_argument("--part", metavar="PART", help="built-in scenario or TOML with a [part] (part)")
    quantity(p, "--rate", "Hz", help="loop rate, e.g. 500Hz (rate)")
    p.add_argument(
        "--bag",
        action="append",
        metavar="PATH",
        help="record the session: PATH.bag a ROS 1 bag, else a ROS 2 bag folder (repeatable)",
    )
    p.add_argument(
        "--bag-storage",
        choices=("mcap", "sqlite3"),
        help="storage of ROS 2 bags (bag_storage; default mcap)",
    )
    _ros_args(p)

    p = command(sub, "ros2-plant", _cmd_ros2_plant)
    p.add_argument("--plant", choices=tuple(PLANTS), help="non-idealities (plant; lag+delay)")
    quantity(p, "--rate", "Hz", help="measurement rate, e.g. 200Hz (rate)")
    _ros_args(p)

    p = command(sub, "dds-topics", _cmd_dds_topics)
    quantity(p, "--wait", "s", default=1.0, help="how long to listen to discovery (default 1s)")
    p.add_argument("--all", action="store_true", help="also topics outside ROS 2's rt/ prefix")
    p.add_argument("--json", action="store_true", help="print JSON")

    p = command(sub, "replay", _cmd_replay)
    p.add_argument("bag", metavar="BAG", help="a ROS 1 bag or ROS 2 bag folder of a session")
    p.add_argument("--json", action="store_true", help="print the differences as JSON")


def _defaults(args: argparse.Namespace, keys: tuple[str, ...]) -> dict[str, Any]:
    out = {k: getattr(args, k) for k in keys if getattr(args, k, None) is not None}
    if "rate" in out:  # a parameter's quantity carries its unit
        out["rate"] = f"{out['rate']!r}Hz"
    return out


def _cmd_ros2_node(args: argparse.Namespace) -> int:
    """The teleoperation controller as a ROS 2 node over Cyclone DDS.

    Run the teleoperation loop as a ROS 2 node without rclpy: sensor_msgs/Joy and the measured
    geometry_msgs/TwistStamped (+ PoseStamped, optional std_msgs/Float64 orbital speed) in; the
    force setpoint as geometry_msgs/WrenchStamped and std_msgs/Float32, the commanded
    TwistStamped and a JSON status (std_msgs/String) out, on DDS domain ROS_DOMAIN_ID. See
    docs/ros2.md.
    """
    from ..ros2.node import run_controller_node

    defaults = _defaults(args, ("config", "part", "rate", "bag_storage"))
    if args.bag:
        defaults["bag"] = list(args.bag)
    return run_controller_node(args.ros_args, defaults)


def _cmd_ros2_plant(args: argparse.Namespace) -> int:
    """Simulated robot and force unit as a ROS 2 node over Cyclone DDS.

    Run SimRobot and SimForceUnit as a ROS 2 node without rclpy: the commanded TwistStamped and
    Float32 force in; the measured TwistStamped, PoseStamped and WrenchStamped out.
    """
    from ..ros2.node import run_plant_node

    return run_plant_node(args.ros_args, _defaults(args, ("plant", "rate")))


def _cmd_dds_topics(args: argparse.Namespace) -> int:
    """List the DDS writers and readers on the domain, with their types and QoS.

    Read DDS's builtin topics (DCPSPublication, DCPSSubscription) on ROS_DOMAIN_ID for --wait
    and print every endpoint: ROS 2 topics (rt/...) with their ROS 2 type, reliability,
    durability and history.
    """
    from ..ros2.dds import Participant, endpoints

    found = endpoints(Participant(), wait=args.wait)
    if not args.all:
        found = [e for e in found if e.ros_topic]
    if args.json:
        print(json.dumps([_asdict(e) for e in found]))
    else:
        for e in found:
            print(e.line())
    return 0


def _asdict(e: Any) -> dict[str, Any]:
    return {name: getattr(e, name) for name in e.__slots__}


def _cmd_replay(args: argparse.Namespace) -> int:
    """Replay a recorded session through the controller offline and report the differences.

    Read a ROS 1 bag or a ROS 2 bag (MCAP or sqlite3) that ros2-node recorded (--bag), feed
    each tick's inputs through a fresh controller built from the recorded parameters, and
    compare its force setpoints and velocity commands with the recorded ones. Exit 1 if any
    differs.
    """
    from ..ros2.bags import replay

    r = replay(args.bag)
    summary = {
        "bag": args.bag,
        "ticks": r.ticks,
        "force_differences": r.force_differences,
        "force_max_difference_N": r.force_max_difference,
        "velocity_differences": r.velocity_differences,
        "velocity_max_difference_m_s": r.velocity_max_difference,
        "inputs": r.inputs,
        "reasons": r.reasons,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{args.bag}: {r.ticks} ticks replayed")
        print("inputs       " + ", ".join(f"{k} {v}" for k, v in sorted(r.inputs.items())))
        print("reasons      " + ", ".join(f"{k} {v}" for k, v in sorted(r.reasons.items())))
        print(
            f"force        {r.force_differences} ticks differ (max {r.force_max_difference:.3g} N)"
        )
        print(
            f"velocity     {r.velocity_differences} ticks differ "
            f"(max {r.velocity_max_difference:.3g} m/s)"
        )
    return 0 if r.identical else 1
