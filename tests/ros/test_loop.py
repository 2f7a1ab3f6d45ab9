"""The controller and plant nodes in a closed loop over a real roscore, against offline runs.

Each test starts its own master on a free loopback port, the plant, the controller (with
``~record``: every tick's inputs, with the stamps of the messages they came from), and a
scripted probe node that publishes the operator's Joy and records every topic. The checks
tie the three together: the inputs the node recorded are the messages that were on the wire,
the node's published setpoints are its record, and the record replayed through a fresh
``TeleopController`` (and a fresh ``StickMapping``) offline gives the same commands.
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from teleosand.control import PROFILES, ControlInputs, Mode, StickMapping, TeleopController
from teleosand.ros import controller_config_from_params, load_part

from .conftest import Ros

pytestmark = pytest.mark.ros

RATE = 200.0  # Hz, the controller's loop in these tests
# The watchdog trips in the first tick after the age; allow that tick to be one period late
# and 5 ms more of scheduling on a busy 2-core machine.
TRIP = 2.0 / RATE + 0.005
PART = "variable-curvature-depth"  # curvature varies along x: the pose matters
REST, FULL = 1.0, -1.0  # joy_node's trigger axis: released, fully pulled


def joy(stick: float = 0.0, trigger: float = 0.0, mode: bool = False) -> list[Any]:
    """Axes and buttons as joy_node sends them for a stick (+ right) and a trigger 0..1."""
    raw = REST + trigger * (FULL - REST)
    return [[-stick, 0.0, 1.0, 0.0, 0.0, raw], [0, 0, int(mode), 0]]


def expected_trigger(axes: list[float]) -> float:
    """The trigger 0..1 of axes as sent, in float32 as on the wire (sensor_msgs/Joy)."""
    share = (float(np.float32(axes[5])) - REST) / (FULL - REST)
    return min(1.0, max(0.0, share)) if math.isfinite(share) else math.nan


def read_record(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


def to_inputs(d: dict[str, Any] | None) -> ControlInputs | None:
    if d is None:
        return None
    k2d = d["k2_direction"]
    return ControlInputs(
        (d["velocity"][0], d["velocity"][1]),
        d["k1"],
        d["k2"],
        k2d if isinstance(k2d, float | int) else (k2d[0], k2d[1]),
        d["trigger"],
        Mode(d["mode"]),
        d["stamp"],
        d["orbital_speed"],
        d["stick"],
        tuple((name, stamp) for name, stamp in d["stamps"]),
        None if d["commanded_velocity"] is None else tuple(d["commanded_velocity"]),
        d["command_stamp"],
    )


def by_stamp(rows: list[dict[str, Any]], stamps: list[float]) -> list[dict[str, Any]]:
    """The record row of each published stamp (the tick's time), to 1 us."""
    t = np.array([r["t"] for r in rows])
    out = []
    for s in stamps:
        k = int(np.argmin(np.abs(t - s)))
        assert abs(t[k] - s) < 1e-6, f"published stamp {s!r} is no tick of the record"
        out.append(rows[k])
    return out


def aligned_fraction(a: np.ndarray, b: np.ndarray) -> float:
    """The largest share of equal elements of ``a`` and ``b`` over shifts of up to 3."""
    shares = []
    for k in range(-3, 4):
        x, y = (a[k:], b) if k >= 0 else (a, b[-k:])
        n = min(len(x), len(y))
        shares.append(float(np.mean(x[:n] == y[:n])))
    return max(shares)


def start_loop(ros: Ros, *controller_args: str, plant_args: tuple[str, ...] = ()) -> Path:
    record = ros.tmp / "record.jsonl"
    ros.roscore()
    ros.plant("_rate:=200Hz", *plant_args)
    ros.controller(f"_rate:={RATE:g}Hz", f"_part:={PART}", f"_record:={record}", *controller_args)
    return record


ALL_TOPICS = {
    "force_setpoint": "WrenchStamped",
    "force_setpoint_scalar": "Float32",
    "tool_twist_cmd": "TwistStamped",
    "tool_twist": "TwistStamped",
    "tool_pose": "PoseStamped",
    "teleosand_controller/status": "String",
}


def test_closed_loop_matches_the_controller_offline(ros: Ros) -> None:
    record = start_loop(ros)
    script = [
        [0.0, *joy(trigger=0.0)],  # hover
        [0.5, *joy(stick=1.0, trigger=1.0)],  # depth control along +x to the end of travel
        [1.6, *joy(stick=-1.0, trigger=1.0)],  # and back
        [2.6, *joy(trigger=1.0, mode=True)],  # mode button: constant force
        [2.8, *joy(trigger=0.5)],
        [3.8, *joy(trigger=0.7, mode=True)],  # and back to depth control
        [4.0, *joy(stick=0.6, trigger=0.7)],
        [5.0, *joy(stick=-0.6, trigger=0.7)],
    ]
    probe, out = ros.probe(
        {
            "duration": 6.0,
            "joy": {"topic": "joy", "rate": 50, "script": script},
            "record": ALL_TOPICS,
            "wait_for": list(ALL_TOPICS),
        }
    )
    ros.wait_line(probe, "started")
    time.sleep(1.0)
    # What a ROS user sees: rostopic echo on the setpoint topics, captured for the README.
    echo = subprocess.run(
        ["rostopic", "echo", "-n", "1", "/force_setpoint"],
        env=ros.env,
        capture_output=True,
        text=True,
        timeout=20,
    )
    scalar = subprocess.run(
        ["rostopic", "echo", "-n", "1", "/force_setpoint_scalar"],
        env=ros.env,
        capture_output=True,
        text=True,
        timeout=20,
    )
    (ros.tmp / "rostopic-echo.txt").write_text(echo.stdout + scalar.stdout, encoding="utf-8")
    ros.wait_exit(probe, 30.0)
    ros.stop(ros.procs[2])  # the controller: its shutdown hook closes the record
    data = json.loads(out.read_text(encoding="utf-8"))
    rows = read_record(record)
    wire = data["records"]

    # rostopic echo shows a stamped wrench in the tool frame, the force on z, in N.
    assert echo.returncode == 0, echo.stderr
    for line in ("header:", "stamp:", "secs:", 'frame_id: "tool"', "wrench:", "force:", "z:"):
        assert line in echo.stdout, echo.stdout
    assert scalar.stdout.startswith("data: "), scalar.stdout

    # 1. The published setpoints are the node's record, tick by tick.
    wrench = wire["force_setpoint"]
    assert len(wrench) > 0.9 * RATE * 6.0, len(wrench)
    ticks = by_stamp(rows, [w[1] for w in wrench])
    for w, row in zip(wrench, ticks, strict=True):
        assert (w[2], w[3], w[4], w[5]) == (0.0, 0.0, row["force"], "tool")
    # std_msgs/Float32 has no stamp: the scalar stream is the wrench stream in float32,
    # up to where each subscription started and stopped.
    forces32 = np.float32([w[4] for w in wrench])
    scalars = np.float32([s[2] for s in wire["force_setpoint_scalar"]])
    assert aligned_fraction(forces32, scalars) > 0.99
    commands = wire["tool_twist_cmd"]
    for c, row in zip(commands, by_stamp(rows, [c[1] for c in commands]), strict=True):
        assert [c[2], c[3]] == row["velocity_command"]

    # 2. The inputs the node used are the messages on the wire.
    joys = {j[0]: j for j in data["joy"]}
    twists = {t[1]: t for t in wire["tool_twist"]}
    poses = {p[1]: p for p in wire["tool_pose"]}
    part = load_part(PART)
    max_age = controller_config_from_params({}).max_input_age
    # the probe's two subscriptions start and stop apart: a message either side of both is
    # one the probe may not have seen
    recorded_from = max(wire["tool_twist"][0][1], wire["tool_pose"][0][1])
    recorded_until = min(wire["tool_twist"][-1][1], wire["tool_pose"][-1][1])
    checked = 0
    for row in rows:
        used, u = row["used"], row["inputs"]
        if u is None or used["joy"] not in joys:
            continue
        stamps = (used["twist"], used["pose"])
        if min(stamps) < recorded_from or max(stamps) > recorded_until:
            continue
        assert used["twist"] in twists, used
        assert used["pose"] in poses, used
        axes = joys[used["joy"]][1]
        assert u["trigger"] == expected_trigger(axes)
        if row["t"] - used["joy"] <= max_age:
            assert row["stick"] == -float(np.float32(axes[0])) + 0.0
        else:  # a stale operator input is a released stick
            assert row["stick"] is None
        tw, pose = twists[used["twist"]], poses[used["pose"]]
        assert u["velocity"] == [tw[2], tw[3]]
        c = part.curvature(pose[2], pose[3])
        assert (u["k1"], u["k2"]) == (float(c.k1), float(c.k2))
        assert u["k2_direction"] == [float(c.k2_direction[0]), float(c.k2_direction[1])]
        assert u["stamp"] == min(used["joy"], used["twist"], used["pose"])
        checked += 1
    assert checked > 0.8 * RATE * 5.5, checked

    # 3. Offline, the same inputs through a fresh controller and stick mapping.
    config = controller_config_from_params({})
    ctl = TeleopController(config)
    travel = 0.5 * part.length - config.sander.pad_radius - 10e-3
    mapping = StickMapping(PROFILES["ch5"], (-travel, travel), 0.0)
    for row in rows:
        cmd = ctl.step(row["t"], to_inputs(row["inputs"]))
        assert cmd.force == pytest.approx(row["force"], rel=1e-12, abs=1e-12)
        assert cmd.reason.value == row["reason"]
        stick = row["stick"] if row["stick"] is not None else 0.0
        assert mapping.update(row["t"], stick).velocity == row["velocity_command"][0]
    reasons = {r["reason"] for r in rows}
    assert {"hover", "depth-control", "stationary", "constant-force"} <= reasons
    assert {r["inputs"]["mode"] for r in rows if r["inputs"]} == {"depth", "force"}
    statuses = [json.loads(s[2]) for s in wire["teleosand_controller/status"]]
    assert {"depth-control", "constant-force", "hover"} <= {s["reason"] for s in statuses}
    assert any(s["case"] for s in statuses if s["reason"] == "depth-control")


def test_a_silent_velocity_topic_lifts_the_pad_within_the_watchdog_age(ros: Ros) -> None:
    record = start_loop(ros, "_mode:=force")  # constant force: the level does not move
    probe, out = ros.probe(
        {
            "duration": 8.0,
            "joy": {"topic": "joy", "rate": 50, "script": [[0.0, *joy(trigger=1.0)]]},
            "record": {"force_setpoint": "WrenchStamped", "tool_twist": "TwistStamped"},
            "wait_for": ["force_setpoint", "tool_twist"],
        }
    )
    ros.wait_line(probe, "started")
    time.sleep(2.0)
    ros.stop(ros.procs[1], signal.SIGKILL)  # the plant dies: its twist topic falls silent
    time.sleep(1.0)
    ros.plant("_rate:=200Hz", name="plant-again")  # and comes back
    ros.wait_exit(probe, 30.0)
    ros.stop(ros.procs[2])
    data = json.loads(out.read_text(encoding="utf-8"))
    wire = data["records"]
    rows = read_record(record)
    max_age = controller_config_from_params({}).max_input_age

    twist_stamps = np.array([t[1] for t in wire["tool_twist"]])
    gap = int(np.argmax(np.diff(twist_stamps)))
    t_last, t_back = twist_stamps[gap], twist_stamps[gap + 1]
    wrench = np.array([[w[1], w[4]] for w in wire["force_setpoint"]])
    before = wrench[(wrench[:, 0] > t_last - 1.0) & (wrench[:, 0] <= t_last)]
    assert np.all(before[:, 1] == pytest.approx(18.5)), "full force in force mode before"
    after = wrench[wrench[:, 0] > t_last]
    t_zero = after[after[:, 1] == 0.0][0, 0]
    # The watchdog ages the robot state the controller last used, which is as old as the
    # older of its twist and pose (the plant stamps them apart, so the pose can lag the twist
    # by a fraction of a millisecond). Under load the node's queue of one may drop the final
    # message or two on the wire, so measure from what it used, and check that this was no
    # older than a few of the plant's periods.
    used = [
        min(r["used"]["twist"], r["used"]["pose"])
        for r in rows
        if r["t"] < t_zero and r["used"]["twist"] is not None
    ]
    t_used = max(used)
    assert t_last - 0.05 <= t_used <= t_last
    reaction = t_zero - t_used
    print(
        f"last robot state used -> zero force: {reaction * 1e3:.2f} ms "
        f"(watchdog age {max_age * 1e3:g}; "
        f"last twist on the wire {(t_last - t_used) * 1e3:.1f} ms later)"
    )
    assert max_age < reaction <= max_age + TRIP
    row = by_stamp(rows, [t_zero])[0]
    assert row["reason"] == "stale-input"
    silent = wrench[(wrench[:, 0] >= t_zero) & (wrench[:, 0] < t_back)]
    assert np.all(silent[:, 1] == 0.0), "zero until the twist is back"
    last_joy = data["joy"][-1][0]
    back = wrench[(wrench[:, 0] > t_back + 0.2) & (wrench[:, 0] <= last_joy)]
    assert len(back) > 0.5 * RATE
    assert np.all(back[:, 1] == pytest.approx(18.5)), "and full force again once it is back"


def test_malformed_messages_keep_the_safety_behaviour_and_recover(ros: Ros) -> None:
    # The probe, not the plant, measures the velocity here: NaN twists between the plant's would
    # reach a tick only if one arrived between the plant's message and the tick, which two
    # 200 Hz timers in phase can make never happen.
    record = start_loop(ros, "_mode:=force", plant_args=("tool_twist:=plant_tool_twist",))
    good = joy(trigger=1.0)
    nan_trigger = [[0.0, 0.0, 1.0, 0.0, 0.0, math.nan], [0, 0, 0, 0]]
    script = [
        [0.0, *good],
        [1.5, [0.0], []],  # too few axes and buttons for the mapping
        [2.0, *good],
        [3.0, *nan_trigger],
        [3.3, *good],
    ]
    probe, out = ros.probe(
        {
            "duration": 5.5,
            "joy": {"topic": "joy", "rate": 50, "script": script},
            # The sander at rest, then 0.3 s of NaN velocities, then at rest again.
            "inject": [
                {"topic": "tool_twist", "from": t_from, "until": t_to, "rate": 200, "twist": v}
                for t_from, t_to, v in (
                    (0.0, 4.3, [0.0, 0.0]),
                    (4.3, 4.6, [math.nan, 0.0]),
                    (4.6, 5.5, [0.0, 0.0]),
                )
            ],
            "record": {"force_setpoint": "WrenchStamped", "teleosand_controller/status": "String"},
            "wait_for": ["force_setpoint", "teleosand_controller/status"],
        }
    )
    ros.wait_line(probe, "started")
    ros.wait_exit(probe, 30.0)
    ros.stop(ros.procs[2])
    data = json.loads(out.read_text(encoding="utf-8"))
    rows = read_record(record)
    max_age = controller_config_from_params({}).max_input_age
    sent = data["joy"]
    short = [j[0] for j in sent if len(j[1]) == 1]
    nan = {j[0] for j in sent if len(j[1]) == 6 and math.isnan(j[1][5])}
    last_good = max(j[0] for j in sent if len(j[1]) == 6 and j[0] < short[0])

    # Short Joy: the loop keeps the last good reading, which ages into the safe state.
    window = [r for r in rows if short[0] <= r["t"] <= short[-1]]
    assert all(r["used"]["joy"] == last_good for r in window)
    stale = [r for r in window if r["reason"] == "stale-input"]
    assert stale
    assert all(r["force"] == 0.0 for r in stale)
    assert stale[0]["t"] - last_good <= max_age + TRIP
    errors = [
        json.loads(s[2])["last_error"] for s in data["records"]["teleosand_controller/status"]
    ]
    assert any("axes" in e for e in errors), errors

    # NaN trigger, NaN velocity: zero force in the very tick that reads them.
    nan_rows = [r for r in rows if r["used"]["joy"] in nan]
    assert nan_rows
    assert all(r["force"] == 0.0 and r["reason"] == "invalid-input" for r in nan_rows)
    bad_v = [r for r in rows if r["inputs"] and math.isnan(r["inputs"]["velocity"][0])]
    inside = [r for r in rows if sent[0][0] + 4.35 <= r["t"] <= sent[0][0] + 4.55]
    assert inside
    assert all(r in bad_v for r in inside)  # every tick of the window read a NaN velocity
    assert all(r["force"] == 0.0 and r["reason"] == "invalid-input" for r in bad_v)

    # And back to full force after each.
    for t_from, t_to in ((2.0, 3.0), (3.3, 4.3)):
        t0 = sent[0][0]
        late = [r for r in rows if t0 + t_from + 0.2 <= r["t"] <= t0 + t_to - 0.05]
        assert late, (t_from, t_to)
        assert all(r["force"] == pytest.approx(18.5) for r in late), (t_from, t_to)
    last = [r for r in rows if r["t"] <= sent[-1][0]][-1]  # before the probe falls silent
    assert last["force"] == pytest.approx(18.5)
