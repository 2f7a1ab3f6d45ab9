"""A restarted ROS master: the loop keeps its safety behaviour through it, then re-registers.

roscore is stopped by its PID (rosmaster and rosout with it) and started again on the same
port. While it is gone, connections already made keep the loop running. Once it is back,
the controller and plant must be known to the new master again — a fresh ``rostopic echo``
gets the setpoint, and a Joy publisher that appears only after the restart reaches the
controller.
"""

from __future__ import annotations

import json
import subprocess
import time

import numpy as np
import pytest

from .conftest import Ros
from .test_loop import joy, read_record

pytestmark = pytest.mark.ros


def test_the_nodes_survive_a_master_restart(ros: Ros) -> None:
    record = ros.tmp / "record.jsonl"
    core = ros.roscore()
    ros.plant("_rate:=200Hz")
    ros.controller("_rate:=200Hz", "_mode:=force", f"_record:={record}")
    before, out_before = ros.probe(
        {
            "duration": 9.0,
            "joy": {"topic": "joy", "rate": 50, "script": [[0.0, *joy(trigger=1.0)]], "until": 5.0},
            "record": {"force_setpoint": "WrenchStamped"},
            "wait_for": ["force_setpoint"],
        },
        name="probe_before",
    )
    ros.wait_line(before, "started")
    time.sleep(1.0)
    pid_before = ros.master_pid()
    ros.stop(core)
    down = time.time()
    assert ros.master_pid() is None
    time.sleep(1.0)
    ros.roscore()
    up = time.time()
    pid_after = ros.master_pid()
    assert pid_after is not None
    assert pid_after != pid_before

    def registered() -> bool:
        s = ros.system_state()
        pubs, subs = s["publishers"], s["subscribers"]
        return (
            "/teleosand_controller" in pubs.get("/force_setpoint", [])
            and "/teleosand_controller" in subs.get("/joy", [])
            and "/teleosand_controller" in subs.get("/tool_twist", [])
            and "/teleosand_plant" in pubs.get("/tool_twist", [])
        )

    took = ros.wait(registered, 10.0, "the nodes to re-register")
    print(f"master down {up - down:.2f} s; nodes re-registered {took:.2f} s after it was back")
    echo = subprocess.run(
        ["rostopic", "echo", "-n", "3", "/force_setpoint/wrench/force/z"],
        env=ros.env,
        capture_output=True,
        text=True,
        timeout=20,
    )
    assert echo.returncode == 0, echo.stderr
    assert echo.stdout.count("---") == 3, echo.stdout

    ros.wait_exit(before, 30.0)  # its Joy stopped at 5 s: the controller went stale
    after, out_after = ros.probe(
        {
            "duration": 3.0,
            "joy": {"topic": "joy", "rate": 50, "script": [[0.0, *joy(trigger=0.6)]]},
            "record": {"force_setpoint": "WrenchStamped"},
            "wait_for": ["force_setpoint"],
        },
        name="probe_after",
    )
    ros.wait_exit(after, 40.0)
    ros.stop(ros.procs[2])

    wire = json.loads(out_before.read_text(encoding="utf-8"))["records"]["force_setpoint"]
    f = np.array([[w[0], w[4]] for w in wire])
    outage = f[(f[:, 0] > down) & (f[:, 0] < up), 1]
    print(f"{outage.size} setpoints arrived while the master was down")
    assert outage.size > 100, "the loop ran on"
    assert np.all(outage == pytest.approx(18.5)), "with its inputs fresh: full force"
    later = json.loads(out_after.read_text(encoding="utf-8"))["records"]["force_setpoint"]
    assert later, "a subscriber that appeared after the restart gets the setpoint"
    # Only the new probe's Joy (trigger 0.6) can have given 0.6 x 18.5 N.
    assert any(abs(w[4] - 0.6 * 18.5) < 1e-4 for w in later)
    rows = read_record(record)
    assert any(r["reason"] == "stale-input" for r in rows), "between the two probes"
    assert rows[-1]["reason"] == "stale-input"  # and after the second: no one drives it
