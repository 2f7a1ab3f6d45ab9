"""The command line, run as a person would run it."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from teleosand.cli import main
from teleosand.files.units import parse_quantity


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "teleosand", *args], capture_output=True, text=True, check=False
    )


def test_force_readme_example() -> None:
    out = run(
        "force",
        "--depth",
        "10um",
        "--speed",
        "0.1m/s",
        "--k1",
        "2/m",
        "--k2",
        "1.33/m",
        "--heading",
        "90deg",
    )
    assert out.returncode == 0, out.stderr
    assert "force" in out.stdout
    assert "unconstrained" in out.stdout


def test_force_json_round_trips_through_depth(capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(
            [
                "force",
                "--depth",
                "12um",
                "--speed",
                "120mm/s",
                "--k1",
                "1.328/m",
                "--k2",
                "0.855/m",
                "--heading",
                "40deg",
                "--json",
            ]
        )
        == 0
    )
    record = json.loads(capsys.readouterr().out)
    assert record["case"] == "partially_constrained"
    assert record["thesis_case"] == 3
    assert (
        main(
            [
                "depth",
                "--force",
                f"{record['force_N']!r}N",
                "--speed",
                "0.12m/s",
                "--k1",
                "1.328/m",
                "--k2",
                "0.855/m",
                "--heading",
                "40deg",
                "--json",
            ]
        )
        == 0
    )
    back = json.loads(capsys.readouterr().out)
    assert back["depth_m"] == pytest.approx(12e-6, rel=1e-12)


def test_bad_unit_and_bad_value_say_what_is_allowed() -> None:
    out = run("force", "--depth", "10 parsecs", "--speed", "0.1m/s")
    assert out.returncode == 2
    assert "--depth" in out.stderr
    assert "um" in out.stderr
    out = run("force", "--depth", "10um", "--speed=-0.1m/s")
    assert out.returncode == 2
    assert "speed" in out.stderr
    assert ">= 0" in out.stderr
    out = run("force", "--depth", "10um", "--speed", "0.1m/s", "--k1", "1/m", "--k2", "2/m")
    assert out.returncode == 2
    assert "k1" in out.stderr


@pytest.mark.parametrize(
    ("text", "unit", "value"),
    [
        ("10um", "m", 1e-5),
        ("0.1m/s", "m/s", 0.1),
        ("100mm/s", "m/s", 0.1),
        ("2", "1/m", 2.0),
        ("180deg", "rad", 3.141592653589793),
        ("672kPa", "Pa", 672e3),
        ("6m/min", "m/s", 0.1),
    ],
)
def test_parse_quantity(text: str, unit: str, value: float) -> None:
    assert parse_quantity(text, unit) == pytest.approx(value, rel=1e-15)


def test_a_bare_number_is_refused_showing_the_unit_to_add() -> None:
    out = run("force", "--depth", "10", "--speed", "0.1m/s", "--k1", "2/m", "--k2", "1.33/m")
    assert out.returncode == 2
    assert out.stdout == ""
    assert "--depth" in out.stderr
    assert "the unit is missing: write 10 with one, e.g. '10um'" in out.stderr
    out = run("force", "--depth", "10um", "--speed", "0.1m/s", "--k1", "2", "--k2", "1.33/m")
    assert out.returncode == 2
    assert "write 2 with one, e.g. '2/m'" in out.stderr
    out = run("force", "--depth", "10um", "--speed", "0.1")
    assert out.returncode == 2
    assert "e.g. '0.1m/s'" in out.stderr


@pytest.mark.parametrize(
    "argv",
    [
        ["force", "--depth", "10mm", "--speed", "0.1m/s", "--k1", "2/m", "--k2", "1.33/m"],
        ["depth", "--force", "1e6N", "--speed", "0.1m/s", "--k1", "2/m", "--k2", "1.33/m"],
    ],
)
def test_beyond_the_pad_model_exits_2_naming_the_compression_limit(argv: list[str]) -> None:
    out = run(*argv)
    assert out.returncode == 2
    assert out.stdout == ""
    assert "at most 4.5 mm" in out.stderr
    assert "linear-elastic pad model" in out.stderr
    assert "it would need" in out.stderr
    assert out.stderr.count("\n") == 1


def test_library_callers_keep_bare_numbers() -> None:
    assert parse_quantity("10", "m") == 10.0
    assert parse_quantity(2, "1/m") == 2.0


def test_force_on_split_contact_says_several_forces_remove_the_depth(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["force", "--depth", "2.088um", "--speed", "0.2499m/s", "--k1", "5.392/m",
            "--k2=-0.654/m", "--heading", "1.340rad", "--preset", "thesis-flat"]  # fmt: skip
    assert main(argv) == 0
    assert "3 forces remove this depth; the smallest is shown" in capsys.readouterr().out
    assert main([*argv, "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["solutions"] == 3
    assert record["force_N"] == pytest.approx(12.8544, abs=1e-3)
