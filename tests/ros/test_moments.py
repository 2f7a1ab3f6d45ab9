"""The controller node reads the moments on the pad from the measured wrench's torque.

A probe publishes a ``WrenchStamped`` from a sensor 80 mm above the pad face: zero moments
about the face for the first half, then a moment that lifts part of the pad. The node must
move the torque to the face (checked with the lever arm's cross product written here), ask
the tilted pad's force, and publish it; the force is checked against the spring grid of
``tests/removal/test_tilt.py`` (the depth Preston's law gives at that force and those moments
must be the target), and against the level law, which it must differ from.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from teleosand.control import ControlInputs, Mode, TeleopController
from teleosand.removal import Sander
from teleosand.ros import controller_config_from_params
from tests.control.test_tilt import grid_width
from tests.removal.test_tilt import reference_plane

from .conftest import Ros
from .test_loop import RATE, by_stamp, joy, read_record

pytestmark = pytest.mark.ros

FLAT = Sander(0.044, 0.0047, 350.0, 672e3, 0.009)  # the thesis-flat preset
R_PAD = np.array([0.0, 0.0, -0.08])  # m: the pad face from the sensor, z out of the part
FORCE = np.array([2.0, 1.0, 30.0])  # N: the wrench's force (its shear has a lever arm)
PAD_MOMENTS = np.array([0.25, -0.15, 0.0])  # N m about the face, the second half


def to_inputs(d: dict) -> ControlInputs:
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
        moments=None if d["moments"] is None else tuple(d["moments"]),
    )


def test_a_measured_moment_changes_the_setpoint_as_the_tilted_law_says(ros: Ros) -> None:
    # the sensor's torque is the face's plus the lever arm's: M_s = M_pad + r x F
    level_torque = np.cross(R_PAD, FORCE)
    tilted_torque = PAD_MOMENTS + level_torque
    record = ros.tmp / "record.jsonl"
    ros.roscore()
    ros.plant("_rate:=200Hz")
    # a slew rate that lets each tick reach its request: a torque measured while the pad
    # touches down lightly would tip it over, and the pad would stay lifted (the safe state)
    params = ["_preset:=thesis-flat", "_moments:=measured", "_limits/slew_rate:=20kN/s"]
    ros.controller(
        f"_rate:={RATE:g}Hz",
        "_part:=table41-flat-depth",
        f"_record:={record}",
        *params,
        "_topics/force_measured:=pad_wrench",
        "_sensor_to_pad:=['0mm', '0mm', '-80mm']",
    )
    half = 3.0
    probe, out = ros.probe(
        {
            "duration": 2 * half,
            "joy": {
                "topic": "joy",
                "rate": 50,
                # back and forth, reversing before the end of the travel
                "script": [[k * 0.8, *joy(stick=0.6 * (-1) ** k, trigger=1.0)] for k in range(8)],
            },
            "inject": [
                {
                    "topic": "pad_wrench",
                    "from": 0.0,
                    "until": half,
                    "rate": 200,
                    "wrench": [FORCE.tolist(), level_torque.tolist()],
                },
                {
                    "topic": "pad_wrench",
                    "from": half,
                    "until": 2 * half,
                    "rate": 200,
                    "wrench": [FORCE.tolist(), tilted_torque.tolist()],
                },
            ],
            "record": {"force_setpoint": "WrenchStamped"},
            "wait_for": ["force_setpoint"],
        }
    )
    ros.wait_line(probe, "started")
    # the start-up line says where the required moments come from
    ros.wait_line(ros.procs[2], "moments from the torque of /pad_wrench", 60.0)
    ros.wait_exit(probe, 40.0)
    ros.stop(ros.procs[2])
    data = json.loads(out.read_text(encoding="utf-8"))
    rows = read_record(record)
    wrench = data["records"]["force_setpoint"]
    ticks = by_stamp(rows, [w[1] for w in wrench])
    for w, row in zip(wrench, ticks, strict=True):
        assert w[4] == row["force"]  # the published setpoint is the record's

    limits = {"slew_rate": "20kN/s"}
    config = controller_config_from_params(
        {"preset": "thesis-flat", "moments": "measured", "limits": limits}
    )
    level_cfg = controller_config_from_params({"preset": "thesis-flat", "limits": limits})
    moving = [
        r for r in rows
        if r["inputs"] is not None and r["inputs"]["moments"] is not None
        and r["reason"] == "depth-control" and math.hypot(*r["inputs"]["velocity"]) > 0.02
    ]  # fmt: skip
    zero = [r for r in moving if np.allclose(r["inputs"]["moments"], 0.0, atol=1e-12)]
    tilted = [r for r in moving if np.allclose(r["inputs"]["moments"], PAD_MOMENTS[:2])]
    assert len(zero) > 50, len(zero)
    assert len(tilted) > 50, len(tilted)
    # the level half: the level law, not the tilted one
    assert not any(r["tilted"] for r in zero)
    # at the slowest ticks the target is below the least depth at these moments: the level
    # law serves there, flagged; elsewhere the tilted law
    fallback = [r for r in tilted if not r["tilted"]]
    assert all("least average depth" in r["detail"] for r in fallback)
    assert all("the level law" in r["detail"] for r in fallback)
    tilted = [r for r in tilted if r["tilted"]]
    assert len(tilted) > 50, len(tilted)

    # offline, the record's inputs through a fresh controller give the node's commands; a
    # level controller beside it asks a different force where the pad has lifted
    fresh, level = TeleopController(config), TeleopController(level_cfg)
    asked = {}
    for row in rows:
        u = None if row["inputs"] is None else to_inputs(row["inputs"])
        a = fresh.step(row["t"], u)
        b = level.step(row["t"], u)
        assert a.force == pytest.approx(row["force"], rel=1e-12, abs=1e-12)
        assert a.reason.value == row["reason"]
        asked[row["t"]] = b.requested
    # (where the whole face still touches, the width and so the force are the level pad's)
    lifted = [r for r in tilted if abs(r["requested"] - asked[r["t"]]) > 1e-3 * asked[r["t"]]]
    assert len(lifted) > 50, (len(lifted), len(tilted))
    checked = [r for r in lifted if r["force"] == r["requested"]]
    assert len(checked) >= 3, "no tick followed its request without the slew limit"
    checked = checked[:: max(1, len(checked) // 3)][:3]

    # the physics: at that force and those moments, the spring grid's contact removes the
    # target depth (full trigger, 10 um) in one pass at the tick's speed
    for row in checked:
        u = row["inputs"]
        F = row["force"]
        ex, ey = u["k2_direction"]
        mx, my = PAD_MOMENTS[:2]
        m_k2 = (ex * mx + ey * my, -ey * mx + ex * my)  # about the principal axes
        plane = reference_plane(F, *m_k2, sander=FLAT, rectangle=None)
        vx, vy = u["velocity"]
        v = math.hypot(vx, vy)
        tx, ty = ex * vx + ey * vy, -ey * vx + ex * vy  # the travel in the principal frame
        lateral = np.array([-ty / v, tx / v])
        w = grid_width(plane, lateral, R=FLAT.pad_radius, rect=None)
        depth = 1.362e-9 * FLAT.eccentricity * FLAT.orbital_speed * F / (v * w)
        assert depth == pytest.approx(u["trigger"] * 10e-6, rel=5e-4)


def test_a_broken_wrench_lifts_the_pad_and_the_log_names_its_component(ros: Ros) -> None:
    record = ros.tmp / "record.jsonl"
    ros.roscore()
    ros.plant("_rate:=200Hz")
    node = ros.controller(
        f"_rate:={RATE:g}Hz",
        "_part:=table41-flat-depth",
        f"_record:={record}",
        "_preset:=thesis-flat",
        "_moments:=measured",
        "_topics/force_measured:=pad_wrench",
    )
    probe, _ = ros.probe(
        {
            "duration": 2.0,
            "joy": {"topic": "joy", "rate": 50, "script": [[0.0, *joy(stick=0.6, trigger=1.0)]]},
            "inject": [
                {
                    "topic": "pad_wrench",
                    "from": 0.0,
                    "until": 2.0,
                    "rate": 100,
                    "wrench": [[0.0, 0.0, 20.0], [0.0, math.nan, 0.0]],
                }
            ],
            "wait_for": ["force_setpoint"],
        }
    )
    ros.wait_exit(probe, 60.0)
    ros.wait_line(node, "the wrench on /pad_wrench: torque[1] = nan", 10.0)
    ros.stop(node)
    rows = [r for r in read_record(record) if r["inputs"] is not None]
    assert rows
    assert all(r["force"] == 0.0 for r in rows)
    # while the broken wrench is fresh, the status says the moments are not finite
    assert any(r["detail"] == "moments: not finite (nan, nan) N m" for r in rows)
