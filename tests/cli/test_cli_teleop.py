"""``teleosand teleop --sim`` and ``teleosand fit-stationary`` (via cli_teleop.main)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from teleosand.cli import main
from teleosand.control import StationaryDetector
from teleosand.control.recording import synthetic_operator_recording
from teleosand.sim import SimulationResult


def test_teleop_sim_writes_map_series_and_figure(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    code = main(["teleop", "--sim", "--duration", "1.5s", "--grid", "1mm", "--out", str(out),
                 "--json"])  # fmt: skip
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["reasons"]["depth-control"] > 1000
    for name in ("removal.npz", "series.npz", "series.csv", "teleop.png"):
        assert (out / name).stat().st_size > 0
    result = SimulationResult.load(out / "removal.npz")
    assert result.depth.max() > 0.0
    series = np.load(out / "series.npz")
    assert series["t"].size == summary["ticks"] == 1501
    header = (out / "series.csv").read_text().splitlines()[0].split(",")
    assert "force_on_part" in header
    assert "reason" in header


def test_teleop_strokes_with_a_config_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    toml = tmp_path / "ctl.toml"
    toml.write_text('[limits]\nslew_rate = "300N/s"\nmin_force = "1N"\n', encoding="utf-8")
    code = main(["teleop", "--sim", "--operator", "strokes", "--part", "variable", "--profile",
                 "ch7", "--duration", "4s", "--grid", "1mm", "--config", str(toml),
                 "--targets", "ch6-variable", "--out", str(tmp_path / "o")])  # fmt: skip
    assert code == 0
    # No pause in 4 s: the ch. 7 reversal, slow through zero, is not rest (the thesis's
    # detector took it for rest, sec. 5.2's limit at 0.12 m/s^2).
    out = capsys.readouterr().out
    assert "depth-control" in out
    assert "stationary" not in out


def test_teleop_recorded_operator(tmp_path: Path) -> None:
    rec = tmp_path / "op.csv"
    t = np.arange(0.0, 2.0, 0.01)
    rows = ["t,stick,trigger"] + [f"{x:.3f},{np.sin(2 * x):.4f},0.8" for x in t]
    rec.write_text("\n".join(rows), encoding="utf-8")
    code = main(["teleop", "--sim", "--recording", str(rec), "--duration", "2s", "--grid", "1mm",
                 "--out", str(tmp_path / "o")])  # fmt: skip
    assert code == 0


def test_fit_stationary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    r = synthetic_operator_recording(60.0, seed=2)
    csv = tmp_path / "speeds.csv"
    lines = ["vx,vy"] + [f"{a * 1e3:.5f},{b * 1e3:.5f}" for a, b in zip(r.vx[::10], r.vy[::10],
                                                                         strict=True)]  # fmt: skip
    csv.write_text("\n".join(lines), encoding="utf-8")
    out = tmp_path / "det.json"
    assert main(["fit-stationary", str(csv), "--unit", "mm/s", "--out", str(out)]) == 0
    d = StationaryDetector.from_json(out.read_text())
    assert d.probability(0.0) > 0.9
    assert d.probability(0.05) < 0.01
    assert "posterior 0.5 at" in capsys.readouterr().out


def test_fit_stationary_bad_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("speed\n0.1\nnan\n", encoding="utf-8")
    assert main(["fit-stationary", str(bad), "--out", str(tmp_path / "x.json")]) == 2
    assert "bad.csv:3" in capsys.readouterr().err


def test_teleop_without_matplotlib_writes_the_data_and_skips_the_figure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    for name in ("matplotlib.figure", "matplotlib.backends.backend_agg"):
        monkeypatch.setitem(sys.modules, name, None)  # as if [plots] were not installed
    out = tmp_path / "run"
    code = main(["teleop", "--sim", "--duration", "1s", "--grid", "1mm", "--out", str(out)])
    printed = capsys.readouterr().out
    assert code == 0
    assert "figure skipped" in printed
    assert "teleosand[plots]" in printed
    assert sorted(p.name for p in out.iterdir()) == ["removal.npz", "series.csv", "series.npz"]


PARTS = ["flat", "unconstrained", "partial", "full", "variable"]
PLANT_NAMES = ["ideal", "lag", "delay", "lag+delay", "full"]


@pytest.mark.parametrize("plant", PLANT_NAMES)
@pytest.mark.parametrize("part", PARTS)
def test_teleop_sim_runs_every_part_on_every_plant(
    part: str, plant: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Long enough for the sinusoid to reach both ends (3.06 s with the robot's delay); the
    # tick rate and grid are coarse to keep it quick. The modes take turns.
    mode = ("depth", "force")[(PARTS.index(part) + PLANT_NAMES.index(plant)) % 2]
    code = main(["teleop", "--sim", "--part", part, "--plant", plant, "--mode", mode,
                 "--duration", "3.5s", "--rate", "200Hz", "--grid", "2mm",
                 "--out", str(tmp_path), "--json"])  # fmt: skip
    out, err = capsys.readouterr()
    assert code == 0, err
    summary = json.loads(out)
    assert summary["ticks"] == 701
    assert summary["reasons"].get(f"{mode}-control" if mode == "depth" else "constant-force")


def test_teleop_with_a_wear_table_sands_and_shows_the_configured_sheet(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    toml = tmp_path / "ctl.toml"
    toml.write_text('[wear]\nfloor = 0.4\nvolume_scale = "0.05cm^3"\nused = "0.01cm^3"\n')
    args = ["teleop", "--sim", "--duration", "2s", "--grid", "2mm", "--config", str(toml),
            "--out", str(tmp_path / "o")]  # fmt: skip
    assert main([*args, "--json"]) == 0
    wear = json.loads(capsys.readouterr().out)["wear"]
    result = SimulationResult.load(tmp_path / "o" / "removal.npz")
    assert result.paper_used == pytest.approx(wear["used_end"], rel=1e-12)
    assert wear["used_end"] > wear["used_start"] == pytest.approx(0.01e-6)
    eta = [0.4 + 0.6 * np.exp(-u / 0.05e-6) for u in (wear["used_start"], wear["used_end"])]
    assert [wear["efficiency_first"], wear["efficiency_last"]] == pytest.approx(eta, rel=1e-3)
    assert main(args) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("sheet"))
    assert f"used 0.01 to {wear['used_end'] * 1e6:.6g} cm^3" in line
