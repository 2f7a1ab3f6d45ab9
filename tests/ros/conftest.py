"""The ROS test harness: a real roscore on loopback, one subprocess per node, stopped by PID.

Nothing here imports rospy: the pytest process talks to the master over its XML-RPC API,
and every node (controller, plant, the scripted probe) is a process of its own, started in
its own session so that stopping it by its PID reaches what it started (roscore's rosmaster
and rosout). Teardown stops every process, newest first, whatever the test's outcome; on a
failure it prints the tail of each process's log.

Without ROS 1 the tests skip with the reason; with ``TELEOSAND_REQUIRE_ROS=1`` (CI) they fail
instead, so that a broken installation cannot pass as a skip.
"""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import xmlrpc.client
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
LAUNCH = ROOT / "launch"


def _missing_ros() -> str:
    if importlib.util.find_spec("rospy") is None:
        return (
            "rospy is not importable from the venv: apt-get install ros-core python3-rospy "
            "python3-rostopic python3-geometry-msgs python3-sensor-msgs python3-std-msgs "
            "python3-diagnostic-msgs python3-rosbag, then "
            "make setup"
        )
    if shutil.which("roscore") is None:
        return "roscore is not on PATH (apt-get install ros-core)"
    return ""


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Iterator[None]:
    outcome = yield
    rep = outcome.get_result()  # type: ignore[attr-defined]
    setattr(item, f"rep_{rep.when}", rep)


class _TimeoutTransport(xmlrpc.client.Transport):
    """XML-RPC with a 2 s timeout: a master that hangs fails the test instead of blocking it."""

    def make_connection(self, host: Any) -> Any:
        conn = super().make_connection(host)
        conn.timeout = 2.0
        return conn


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class Proc:
    """One started process, its log file, and what it was."""

    name: str
    popen: subprocess.Popen[bytes]
    log: Path

    @property
    def pid(self) -> int:
        return self.popen.pid

    def text(self) -> str:
        return self.log.read_text(encoding="utf-8", errors="replace")

    def running(self) -> bool:
        return self.popen.poll() is None


@dataclass
class Ros:
    """A ROS world on one loopback port, for one test."""

    tmp: Path
    port: int = field(default_factory=free_port)
    procs: list[Proc] = field(default_factory=list)

    @property
    def master_uri(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    @property
    def env(self) -> dict[str, str]:
        env = dict(os.environ)
        env.update(
            ROS_MASTER_URI=self.master_uri,
            ROS_IP="127.0.0.1",
            ROS_HOSTNAME="127.0.0.1",
            ROS_HOME=str(self.tmp / "ros_home"),
            ROS_LOG_DIR=str(self.tmp / "ros_log"),
            ROS_PACKAGE_PATH=str(LAUNCH),
            PYTHONUNBUFFERED="1",
        )
        return env

    # -------------------------------------------------------------- processes

    def start(self, name: str, argv: list[str]) -> Proc:
        log = self.tmp / f"{name}.log"
        fh = log.open("wb")
        popen = subprocess.Popen(
            argv,
            stdout=fh,
            stderr=subprocess.STDOUT,
            env=self.env,
            cwd=self.tmp,
            start_new_session=True,  # its own group: its PID reaches its children too
        )
        fh.close()
        proc = Proc(name, popen, log)
        self.procs.append(proc)
        return proc

    def stop(self, proc: Proc, sig: int = signal.SIGINT, timeout: float = 8.0) -> None:
        """Signal ``proc``'s group by its PID; SIGKILL the group if it outlives ``timeout``."""
        if proc.running():
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.popen.wait(timeout)
        # Whatever is left of the group (roscore's children after a SIGKILL).
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.popen.wait(5.0)

    def stop_all(self) -> None:
        for proc in reversed(self.procs):
            self.stop(proc)

    def roscore(self) -> Proc:
        proc = self.start("roscore", ["roscore", "-p", str(self.port)])
        self.wait(lambda: self.master_pid() is not None, 15.0, "roscore to answer", proc)
        return proc

    def controller(self, *args: str, name: str = "controller") -> Proc:
        cmd = [sys.executable, "-m", "teleosand", "ros-node", *args]
        return self.start(name, cmd)

    def plant(self, *args: str, name: str = "plant") -> Proc:
        return self.start(name, [sys.executable, "-m", "teleosand", "ros-plant", *args])

    def probe(self, config: dict[str, Any], name: str = "probe") -> tuple[Proc, Path]:
        out = self.tmp / f"{name}.json"
        path = self.tmp / f"{name}-config.json"
        path.write_text(json.dumps({"name": name, "out": str(out), **config}), encoding="utf-8")
        return self.start(name, [sys.executable, str(HERE / "probe.py"), str(path)]), out

    # -------------------------------------------------------------- master

    def _call(self, method: str, *args: Any) -> Any:
        """One call of the master's XML-RPC API; the connection is closed after it."""
        with xmlrpc.client.ServerProxy(self.master_uri, transport=_TimeoutTransport()) as m:
            return getattr(m, method)(*args)

    def master_pid(self) -> int | None:
        try:
            code, _, pid = self._call("getPid", "/pytest")
        except OSError:
            return None
        return int(pid) if code == 1 else None

    def system_state(self) -> dict[str, dict[str, list[str]]]:
        """``{"publishers": {topic: nodes}, "subscribers": {...}}`` from the master."""
        _, _, (pubs, subs, _) = self._call("getSystemState", "/pytest")
        return {
            "publishers": {t: list(n) for t, n in pubs},
            "subscribers": {t: list(n) for t, n in subs},
        }

    def set_param(self, name: str, value: Any) -> None:
        code, msg, _ = self._call("setParam", "/pytest", name, value)
        assert code == 1, msg

    def has_param(self, name: str) -> bool:
        code, msg, value = self._call("hasParam", "/pytest", name)
        assert code == 1, msg
        return bool(value)

    def publishes(self, node: str, topic: str) -> bool:
        try:
            return node in self.system_state()["publishers"].get(topic, [])
        except OSError:
            return False

    def wait(
        self,
        predicate: Callable[[], bool],
        timeout: float,
        what: str,
        proc: Proc | None = None,
    ) -> float:
        """Poll ``predicate`` until true; return the seconds it took, fail after ``timeout``."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if predicate():
                return time.monotonic() - t0
            if proc is not None and not proc.running():
                pytest.fail(f"{proc.name} exited while waiting for {what}:\n{proc.text()[-3000:]}")
            time.sleep(0.05)
        pytest.fail(f"timed out after {timeout:g} s waiting for {what}")

    def wait_line(self, proc: Proc, line: str, timeout: float = 30.0) -> float:
        return self.wait(
            lambda: line in proc.text(), timeout, f"{proc.name} to print {line!r}", proc
        )

    def wait_exit(self, proc: Proc, timeout: float) -> None:
        try:
            proc.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            pytest.fail(f"{proc.name} did not finish within {timeout:g} s")

    def logs(self) -> str:
        return "\n".join(f"----- {p.name} (pid {p.pid})\n{p.text()[-2500:]}" for p in self.procs)


@pytest.fixture
def ros(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Ros]:
    """A fresh ROS world on a free loopback port; every process stopped at the end."""
    missing = _missing_ros()
    if missing:
        if os.environ.get("TELEOSAND_REQUIRE_ROS") == "1":
            pytest.fail(f"TELEOSAND_REQUIRE_ROS=1 but {missing}")
        pytest.skip(missing)
    world = Ros(tmp_path)
    try:
        yield world
    finally:
        world.stop_all()
        rep = getattr(request.node, "rep_call", None)
        if rep is not None and rep.failed:
            print(world.logs())
