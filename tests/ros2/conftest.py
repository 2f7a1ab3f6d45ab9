"""The ROS 2 test harness: DDS on loopback only, one process per node, stopped by PID.

Each test gets a random DDS domain and a Cyclone DDS configuration that keeps every
participant on ``lo`` with multicast off and the peers on 127.0.0.1, so that nothing leaves
the machine and parallel runs on other domains do not meet. The controller, the plant and
the scripted probes are processes of their own (``teleosand ros2-node``, ``ros2-plant``,
``probe.py``); teardown stops them newest first and prints their logs on a failure.

Without cyclonedds the tests skip with the reason; with ``TELEOSAND_REQUIRE_ROS2=1`` (CI)
they fail instead.
"""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

HERE = Path(__file__).resolve().parent

#: Loopback only: no multicast, the peers on 127.0.0.1, participant indices for unicast
#: discovery (one per process on the machine and domain).
CYCLONE_LOOPBACK = (
    "<CycloneDDS><Domain>"
    '<General><Interfaces><NetworkInterface name="lo"/></Interfaces>'
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
    '<Peers><Peer address="127.0.0.1"/></Peers></Discovery>'
    "</Domain></CycloneDDS>"
)


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Iterator[None]:
    outcome = yield
    rep = outcome.get_result()  # type: ignore[attr-defined]
    setattr(item, f"rep_{rep.when}", rep)


@dataclass
class Proc:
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
class Dds:
    """A DDS world on one random domain, loopback only, for one test."""

    tmp: Path
    domain: int = field(default_factory=lambda: random.randint(1, 200))
    procs: list[Proc] = field(default_factory=list)

    @property
    def env(self) -> dict[str, str]:
        env = dict(os.environ)
        src = str(HERE.parents[1] / "src")
        env.update(
            ROS_DOMAIN_ID=str(self.domain),
            CYCLONEDDS_URI=CYCLONE_LOOPBACK,
            PYTHONUNBUFFERED="1",
            PYTHONPATH=os.pathsep.join([src, env.get("PYTHONPATH", "")]).rstrip(os.pathsep),
        )
        return env

    def start(self, name: str, argv: list[str]) -> Proc:
        log = self.tmp / f"{name}.log"
        with log.open("wb") as fh:
            popen = subprocess.Popen(
                argv, stdout=fh, stderr=subprocess.STDOUT, env=self.env, cwd=self.tmp,
                start_new_session=True,
            )  # fmt: skip
        proc = Proc(name, popen, log)
        self.procs.append(proc)
        return proc

    def stop(self, proc: Proc, sig: int = signal.SIGINT, timeout: float = 8.0) -> None:
        """Signal ``proc``'s group by its PID; SIGKILL it if it outlives ``timeout``."""
        if proc.running():
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.popen.wait(timeout)
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.popen.wait(5.0)

    def stop_all(self) -> None:
        for proc in reversed(self.procs):
            self.stop(proc)

    def teleosand(self, name: str, *args: str) -> Proc:
        return self.start(name, [sys.executable, "-m", "teleosand", *args])

    def probe(self, config: dict[str, Any], name: str = "probe") -> tuple[Proc, Path]:
        out = self.tmp / f"{name}.json"
        path = self.tmp / f"{name}-config.json"
        path.write_text(json.dumps({"out": str(out), **config}), encoding="utf-8")
        return self.start(name, [sys.executable, str(HERE / "probe.py"), str(path)]), out

    def run(self, *args: str, timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
        """``teleosand ARGS`` to completion, in this world's environment."""
        return subprocess.run(
            [sys.executable, "-m", "teleosand", *args],
            env=self.env, cwd=self.tmp, capture_output=True, text=True, timeout=timeout,
        )  # fmt: skip

    def wait(self, predicate: Callable[[], bool], timeout: float, what: str) -> float:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if predicate():
                return time.monotonic() - t0
            time.sleep(0.02)
        pytest.fail(f"timed out after {timeout:g} s waiting for {what}")

    def wait_line(self, proc: Proc, line: str, timeout: float = 60.0) -> float:
        def seen() -> bool:
            if not proc.running() and line not in proc.text():
                pytest.fail(f"{proc.name} exited:\n{proc.text()[-3000:]}")
            return line in proc.text()

        return self.wait(seen, timeout, f"{proc.name} to print {line!r}")

    def wait_exit(self, proc: Proc, timeout: float) -> None:
        try:
            proc.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            pytest.fail(f"{proc.name} did not finish within {timeout:g} s")

    def logs(self) -> str:
        return "\n".join(f"----- {p.name} (pid {p.pid})\n{p.text()[-2500:]}" for p in self.procs)


@pytest.fixture
def dds(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Dds]:
    """A fresh DDS world on a random domain, loopback only; every process stopped after."""
    missing = [m for m in ("cyclonedds", "rosbags") if importlib.util.find_spec(m) is None]
    if missing:
        reason = f"{', '.join(missing)} not installed: pip install 'teleosand[ros2,bags]'"
        if os.environ.get("TELEOSAND_REQUIRE_ROS2") == "1":
            pytest.fail(f"TELEOSAND_REQUIRE_ROS2=1 but {reason}")
        pytest.skip(reason)
    world = Dds(tmp_path)
    try:
        yield world
    finally:
        world.stop_all()
        rep = getattr(request.node, "rep_call", None)
        if rep is not None and rep.failed:
            print(world.logs())
