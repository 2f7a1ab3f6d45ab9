"""The walkthrough's example: the scan the script writes reads as the part it was made from."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

from teleosand.files.scan import ScanPart
from teleosand.files.scenario import load_scenario
from teleosand.geometry.registration import RigidTransform

pytest.importorskip("trimesh")
SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "make_example_scan.py"


def test_the_example_scan_registers_and_sands(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(sys, "argv", [str(SCRIPT), "--out", str(tmp_path)])
    runpy.run_path(str(SCRIPT), run_name="__main__")
    assert "scan.ply" in capsys.readouterr().out
    assert (tmp_path / "scan.ply").stat().st_size < 2_000_000
    scenario = load_scenario(tmp_path / "scenario.toml")
    part = scenario.part
    assert isinstance(part, ScanPart)
    truth = RigidTransform.from_matrix(np.loadtxt(tmp_path / "pose.txt"))
    d, angle = part.scan.registration.transform.error_to(truth)
    assert d < 0.5e-3
    assert np.degrees(angle) < 0.1
    c = part.curvature(0.0, 0.0)
    assert float(c.k1) == pytest.approx(2.0, rel=0.03)
    assert float(c.k2) == pytest.approx(1.33, rel=0.03)
    result = scenario.run(centreline_only=True)
    assert np.isfinite(result.depth).all()
