"""The controller node with ``~wear/...`` parameters: the sheet it tracks, in its record, is
the sheet a fresh controller tracks from the recorded inputs, and it wears."""

from __future__ import annotations

import json
import math

import pytest

from teleosand.control import TeleopController
from teleosand.ros import controller_config_from_params

from .conftest import Ros
from .test_loop import joy, read_record, start_loop, to_inputs

pytestmark = pytest.mark.ros

WEAR = {"floor": 0.4, "volume_scale": "0.05cm^3", "used": "0.01cm^3"}


def test_the_node_tracks_the_sheet_of_its_wear_parameters(ros: Ros) -> None:
    record = start_loop(ros, *(f"_wear/{k}:={v}" for k, v in WEAR.items()))
    script = [[0.0, *joy(trigger=0.0)], [0.5, *joy(stick=1.0, trigger=1.0)],
              [1.6, *joy(stick=-1.0, trigger=1.0)]]  # fmt: skip
    probe, out = ros.probe(
        {
            "duration": 3.0,
            "joy": {"topic": "joy", "rate": 50, "script": script},
            "record": {"force_setpoint": "WrenchStamped"},
            "wait_for": ["force_setpoint"],
        }
    )
    ros.wait_line(probe, "started")
    ros.wait_exit(probe, 30.0)
    ros.stop(ros.procs[2])  # the controller: its shutdown hook closes the record
    assert json.loads(out.read_text(encoding="utf-8"))["records"]["force_setpoint"]
    rows = read_record(record)
    config = controller_config_from_params({"wear": WEAR})
    ctl = TeleopController(config)
    start = 0.4 + 0.6 * math.exp(-0.01 / 0.05)
    assert ctl.efficiency == pytest.approx(start, rel=1e-12)
    for row in rows:
        cmd = ctl.step(row["t"], to_inputs(row["inputs"]))
        assert cmd.force == pytest.approx(row["force"], rel=1e-12, abs=1e-12)
        assert row["paper_used"] == pytest.approx(ctl.paper_used, rel=1e-12)
        assert row["efficiency"] == pytest.approx(ctl.efficiency, rel=1e-12)
    assert rows[-1]["paper_used"] > 0.01e-6
    assert rows[-1]["efficiency"] < start - 0.01  # depth control wore the sheet
    worn = [r for r in rows if r["reason"] == "depth-control"]
    assert len(worn) > 100
