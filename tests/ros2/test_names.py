"""ROS 2 names and parameters from the command line, resolved as rcl resolves them."""

from __future__ import annotations

from pathlib import Path

import pytest

from teleosand.cli import main
from teleosand.errors import InvalidParameterError
from teleosand.ros2.names import NodeNames, RosArgs, dds_topic


@pytest.mark.parametrize(
    ("namespace", "name", "resolved"),
    [
        ("/", "joy", "/joy"),
        ("/", "/joy", "/joy"),
        ("/cell1", "joy", "/cell1/joy"),
        ("/cell1", "/joy", "/joy"),
        ("/cell1/", "~/status", "/cell1/ctl/status"),
        ("cell1", "a/b", "/cell1/a/b"),
        ("/", "~", "/ctl"),
    ],
)
def test_names_resolve_under_the_namespace(namespace: str, name: str, resolved: str) -> None:
    assert NodeNames("ctl", namespace).resolve(name) == resolved


def test_a_remapping_matches_the_resolved_name_and_the_first_rule_wins() -> None:
    names = RosArgs.parse(
        ["--ros-args", "-r", "__ns:=/cell1", "-r", "/cell1/joy:=/op/joy", "-r", "joy:=other"]
    ).names("ctl")
    assert names.resolve("joy") == "/op/joy"
    assert names.resolve("/joy") == "/joy"  # another name: no rule for it
    assert names.resolve("twist") == "/cell1/twist"
    assert dds_topic(names.resolve("joy")) == "rt/op/joy"


def test_node_name_and_parameters() -> None:
    args = RosArgs.parse(
        ["-r", "__node:=sander", "-p", "joy.stick_axis:=1", "-p", "joy.invert_stick:=false",
         "-p", "operator.axis:=[0.0, 1.0]", "--param", "rate:=500Hz"]
    )  # fmt: skip
    assert args.names("ctl").fully_qualified == "/sander"
    assert args.params == {
        "joy": {"stick_axis": 1, "invert_stick": False},
        "operator": {"axis": [0.0, 1.0]},
        "rate": "500Hz",
    }


@pytest.mark.parametrize(
    "argv",
    [["-x", "a:=b"], ["-r", "joy"], ["-p"], ["-r", "bad name:=x"], ["-r", "1joy:=x"]],
)
def test_malformed_ros_args_are_refused(argv: list[str]) -> None:
    with pytest.raises(InvalidParameterError):
        RosArgs.parse(argv)


def test_the_command_line_refuses_bad_ros_args_with_exit_2(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["ros2-plant", "--ros-args", "-x"]) == 2
    assert "-r FROM:=TO or -p NAME:=VALUE" in capsys.readouterr().err


def test_replay_of_something_that_is_no_bag_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("rosbags", reason="the bags extra (rosbags) is not installed")
    path = tmp_path / "not-a-bag.bag"
    path.write_text("hello", encoding="utf-8")
    assert main(["replay", str(path)]) == 2
    assert "not a ROS 1 or ROS 2 bag" in capsys.readouterr().err
