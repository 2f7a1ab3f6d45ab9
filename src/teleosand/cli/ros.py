"""``teleosand ros-node``, ``ros-plant`` and ``ros-relay``: the ROS 1 nodes (needs rospy).

The options here are conveniences for the most used private parameters; a parameter on the
parameter server (from a launch file, ``rosparam`` or ``_name:=value`` on this command line)
wins over them. Trailing ``NAME:=VALUE`` items are ROS's own: remappings
(``joy:=/gamepad``), the node's name (``__name:=sander``) and private parameters
(``_limits/max_force:=40N``). rospy is imported only when a node starts.
"""

from __future__ import annotations

import argparse
from typing import Any

from ..teleop.plants import PLANTS
from ._options import command, quantity

__all__ = ["add_parsers"]


def _ros_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "ros_args",
        nargs="*",
        metavar="NAME:=VALUE",
        help="ROS remappings (joy:=/gamepad), __name:=..., private parameters (_rate:=500Hz)",
    )


def add_parsers(sub: Any) -> None:
    """Add ``ros-node``, ``ros-plant`` and ``ros-relay`` to an ``argparse`` subparsers object."""
    p = command(sub, "ros-node", _cmd_ros_node)
    p.add_argument("--config", metavar="TOML", help="controller configuration file (~config)")
    p.add_argument(
        "--part",
        metavar="PART",
        help="built-in scenario name or TOML with a [part] table (~part; default "
        "table41-unconstrained-depth)",
    )
    quantity(p, "--rate", "Hz", help="loop rate, e.g. 500Hz (~rate)")
    p.add_argument("--record", metavar="FILE.jsonl", help="log every tick's inputs (~record)")
    p.add_argument("--name", default="teleosand_controller", help="node name")
    _ros_args(p)

    p = command(sub, "ros-plant", _cmd_ros_plant)
    p.add_argument(
        "--plant",
        choices=tuple(PLANTS),
        help="non-idealities (~plant; default lag+delay)",
    )
    quantity(p, "--rate", "Hz", help="measurement rate, e.g. 200Hz (~rate)")
    p.add_argument("--name", default="teleosand_plant", help="node name")
    _ros_args(p)

    p = command(sub, "ros-relay", _cmd_ros_relay)
    quantity(p, "--timeout", "s", help="zero force after setpoints this old, e.g. 150ms (~timeout)")
    quantity(p, "--rate", "Hz", help="age checks and zeros per second, e.g. 200Hz (~rate)")
    p.add_argument("--name", default="teleosand_relay", help="node name")
    _ros_args(p)


def _defaults(args: argparse.Namespace, keys: tuple[str, ...]) -> dict[str, Any]:
    return {k: getattr(args, k) for k in keys if getattr(args, k, None) is not None}


def _run_ros(args: argparse.Namespace, which: str, keys: tuple[str, ...]) -> int:
    from ..ros._ros1 import require_ros

    require_ros()
    if which == "node":
        from ..ros.node import run_controller_node as run
    elif which == "relay":
        from ..ros.relay import run_relay_node as run
    else:
        from ..ros.plant import run_plant_node as run
    defaults = _defaults(args, keys)
    # A parameter's quantity carries its unit.
    for key, unit in (("rate", "Hz"), ("timeout", "s")):
        if key in defaults:
            defaults[key] = f"{defaults[key]!r}{unit}"
    return run(args.name, args.ros_args, defaults)


def _cmd_ros_node(args: argparse.Namespace) -> int:
    """The teleoperation controller as a ROS 1 node.

    Run the teleoperation loop as a rospy node: sensor_msgs/Joy and the measured
    geometry_msgs/TwistStamped (+ PoseStamped, optional std_msgs/Float64 orbital speed) in; the
    force setpoint as geometry_msgs/WrenchStamped and std_msgs/Float32, the commanded
    TwistStamped and a JSON status (std_msgs/String) out. Private parameters carry the
    controller configuration file's keys (~limits/max_force, ~watchdog/max_input_age, ...) and
    the node's (~rate, ~part, ~topics/..., ~joy/...); see the README's 'ROS integration'.
    """
    return _run_ros(args, "node", ("config", "part", "rate", "record"))


def _cmd_ros_plant(args: argparse.Namespace) -> int:
    """Simulated robot and force unit as a ROS 1 node.

    Run the simulated robot and force unit (SimRobot, SimForceUnit) as a rospy node: the
    commanded TwistStamped and Float32 force in; the measured TwistStamped, PoseStamped and
    WrenchStamped force out.
    """
    return _run_ros(args, "plant", ("plant", "rate"))


def _cmd_ros_relay(args: argparse.Namespace) -> int:
    """Force-setpoint watchdog next to a driver that holds the last force (ROS 1 node).

    Forward the controller's force setpoints (geometry_msgs/WrenchStamped on force_setpoint,
    optionally std_msgs/Float32) to the driver's topics (force_command, force_command_scalar;
    remap them to the driver's) and publish zero force at ~rate while the newest setpoint is
    older than ~timeout (or ~topics/heartbeat older than ~heartbeat_timeout), or is NaN or
    negative. Run it beside the driver, so that a killed or hung controller cannot leave the
    pad pressing; see docs/ros.md, 'Force-setpoint relay'.
    """
    return _run_ros(args, "relay", ("timeout", "rate"))
