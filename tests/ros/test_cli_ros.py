"""``teleosand ros-node`` / ``ros-plant``: argument parsing and the message without ROS."""

from __future__ import annotations

import argparse

import pytest

from teleosand.cli import main
from teleosand.cli import ros as cli_ros
from teleosand.ros import _ros1


def parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="teleosand")
    cli_ros.add_parsers(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def test_options_become_parameter_defaults_and_ros_items_pass_through() -> None:
    args = parse(
        ["ros-node", "--rate", "0.5kHz", "--part", "flat.toml", "__name:=c", "_mode:=force"]
    )
    assert args.ros_args == ["__name:=c", "_mode:=force"]
    assert cli_ros._defaults(args, ("config", "part", "rate", "record")) == {
        "part": "flat.toml",
        "rate": 500.0,
    }
    args = parse(["ros-plant", "--plant", "full", "joy:=/gamepad"])
    assert (args.plant, args.ros_args, args.name) == ("full", ["joy:=/gamepad"], "teleosand_plant")


def test_the_main_cli_has_the_ros_commands() -> None:
    from teleosand.cli import build_parser

    try:
        args = build_parser().parse_args(["ros-node", "--rate", "200Hz"])
    except SystemExit:
        pytest.fail("teleosand.cli does not wire cli_ros: add `cli_ros.add_parsers(sub)`")
    assert args.rate == 200.0


def test_without_ros_the_command_says_what_to_install(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(_ros1, "ROS_IMPORT_ERROR", ImportError("No module named 'rospy'"))
    assert main(["ros-node"]) == 3  # an environment problem, not bad input
    err = capsys.readouterr().err
    assert "apt-get install ros-core python3-rospy" in err
    assert "make setup" in err


def test_the_rate_option_reaches_the_node_as_a_quantity_with_its_unit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from teleosand.ros import ControllerNodeSettings, PlantNodeSettings, node, plant

    got: dict[str, object] = {}

    def controller(name: str, ros_args: list[str], defaults: dict[str, object]) -> int:
        got["controller"] = ControllerNodeSettings.from_params(defaults).rate
        return 0

    def plant_node(name: str, ros_args: list[str], defaults: dict[str, object]) -> int:
        got["plant"] = PlantNodeSettings.from_params(defaults).rate
        return 0

    monkeypatch.setattr(_ros1, "require_ros", lambda: None)
    monkeypatch.setattr(node, "run_controller_node", controller)
    monkeypatch.setattr(plant, "run_plant_node", plant_node)
    args = parse(["ros-node", "--rate", "0.5kHz"])
    assert args.run(args) == 0
    args = parse(["ros-plant", "--rate", "250Hz"])
    assert args.run(args) == 0
    assert got == {"controller": 500.0, "plant": 250.0}
