"""Every command: a user's mistake is one line on stderr and an exit code by cause.

2 is bad input (the command line, a file, a value), 3 a problem of the machine (an unwritable
folder, a missing optional part, a taken port, a database that is not one), 4 a bug. The
subprocess tests run ``python -m teleosand`` as a user would and check that no traceback
reaches the terminal.
"""

from __future__ import annotations

import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from teleosand.cli import EXIT_BAD_INPUT, EXIT_BUG, EXIT_ENVIRONMENT, exit_code, main
from teleosand.errors import (
    DeviceError,
    FieldError,
    MissingExtraError,
    SolverError,
    StorageError,
    TeleosandError,
)

_CLI = [sys.executable, "-m", "teleosand"]


def _run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*_CLI, *args], capture_output=True, text=True, check=False, cwd=cwd, timeout=120
    )


def _one_line(stderr: str, command: str) -> str:
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    assert lines[0].startswith(f"teleosand {command}: "), lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with a file of each wrong kind a user may hand a command."""
    folder = tmp_path_factory.mktemp("inputs")
    (folder / "not-a-db.sqlite").write_text("these are notes, not a database\n")
    (folder / "speeds.csv").write_text("speed\n0.1\nfast\n")
    (folder / "short.csv").write_text("t,stick\n0,0.5\n0.1\n")
    (folder / "bad.toml").write_text(
        'name = "x"\npreset = "thesis-curved"\n[part]\nkind = "saddle"\n'
    )
    return folder


#: One mistake per command, with the words its message must contain.
BAD_INPUT = {
    "force": (
        ["force", "--depth", "10um", "--speed", "0.1m/s", "--k1", "1/m", "--k2", "2/m"],
        "k1",
    ),
    "depth": (["depth", "--force=-5N", "--speed", "0.1m/s"], "force"),
    "validate": (["validate", "--no-figures", "--set", "grid=fine"], "grid"),
    "simulate": (["simulate", "no-such-scenario"], "table41-flat-depth"),
    "simulate-file": (["simulate", "{files}/bad.toml"], "part.kind"),
    "teleop": (["teleop", "--sim", "--recording", "{files}/missing.csv"], "--recording"),
    "fit-stationary": (["fit-stationary", "{files}/speeds.csv", "--out", "{out}/d.json"], "finite"),
    "curvature": (["curvature", "{files}/missing.ply", "--at", "0mm,0mm"], "no such file"),
    "virtual": (
        ["virtual", "--protocol", "no-such-protocol", "--db", "{out}/e.sqlite"],
        "ch7-virtual",
    ),
    "export": (["export", "{files}/missing.sqlite"], "existing experiment database"),
    "analyze": (["analyze", "{files}/missing.sqlite"], "existing experiment database"),
    "argparse": (["force", "--speed", "0.1m/s"], "--depth"),
    "port": (["virtual", "--port", "70000"], "1..65535"),
    "recording-row": (
        ["teleop", "--sim", "--recording", "{files}/short.csv", "--out", "{out}/run"],
        "every row",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUT))
def test_bad_input_is_one_line_and_exit_2(case: str, files: Path, tmp_path: Path) -> None:
    argv, words = BAD_INPUT[case]
    args = [a.format(files=files, out=tmp_path) for a in argv]
    out = _run(*args, cwd=tmp_path)
    assert out.returncode == EXIT_BAD_INPUT, out.stderr
    line = _one_line(out.stderr, argv[0])
    assert words in line


def test_an_unwritable_output_folder_is_exit_3(tmp_path: Path) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("in the way\n")
    out = _run("simulate", "table41-flat-force", "--no-progress", "--json", f"{blocker}/r.json")
    assert out.returncode == EXIT_ENVIRONMENT, out.stderr
    _one_line(out.stderr, "simulate")


def test_a_file_that_is_not_a_database_is_exit_3(files: Path, tmp_path: Path) -> None:
    out = _run("export", str(files / "not-a-db.sqlite"), "--out", str(tmp_path / "csv"))
    assert out.returncode == EXIT_ENVIRONMENT, out.stderr
    assert "SQLite" in _one_line(out.stderr, "export")


@pytest.fixture
def taken_port() -> Iterator[int]:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        yield int(s.getsockname()[1])


def test_a_taken_port_is_exit_3(taken_port: int, tmp_path: Path) -> None:
    out = _run("virtual", "--port", str(taken_port), "--db", str(tmp_path / "e.sqlite"))
    assert out.returncode == EXIT_ENVIRONMENT, out.stderr
    line = [x for x in out.stderr.splitlines() if x.startswith("teleosand virtual: ")]
    assert line, out.stderr
    assert f"127.0.0.1:{taken_port}" in line[0]
    assert "in use" in line[0]
    assert "Traceback" not in out.stderr


def test_a_solver_failure_is_a_bug_exit_4(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import teleosand.cli.law as cli

    def fail(*args: object, **kwargs: object) -> None:
        raise SolverError("brentq did not converge for these inputs")

    monkeypatch.setattr(cli, "tool_force_for_depth", fail)
    assert main(["force", "--depth", "10um", "--speed", "0.1m/s"]) == EXIT_BUG
    err = capsys.readouterr().err
    assert err.strip() == "teleosand force: brentq did not converge for these inputs"


@pytest.mark.parametrize(
    ("error", "code"),
    [
        (FieldError("part.length", "104", "a length with its unit"), EXIT_BAD_INPUT),
        (MissingExtraError("virtual", "fastapi"), EXIT_ENVIRONMENT),
        (StorageError("database", "x.sqlite", "an SQLite file"), EXIT_ENVIRONMENT),
        (DeviceError("the force unit stopped answering"), EXIT_ENVIRONMENT),
        (PermissionError("out/"), EXIT_ENVIRONMENT),
        (SolverError("no root"), EXIT_BUG),
        (TeleosandError("something else"), EXIT_BUG),
    ],
)
def test_each_cause_has_its_exit_code(error: BaseException, code: int) -> None:
    assert exit_code(error) == code


def test_python_m_teleosand_help_lists_every_command() -> None:
    out = _run("--help")
    assert out.returncode == 0, out.stderr
    for command in ("force", "validate", "simulate", "teleop", "ros-node", "virtual", "analyze"):
        assert command in out.stdout
