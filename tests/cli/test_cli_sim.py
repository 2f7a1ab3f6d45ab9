"""`teleosand validate` and `teleosand simulate`, run as a person would run them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from teleosand.cli import main
from teleosand.sim import SimulationResult

SCENARIO = """\
name = "mine"
preset = "thesis-curved"
grid = "0.5mm"

[part]
kind = "constant"
length = "250mm"
width = "60mm"
kx = "1.328/m"
ky = "0.855/m"

[trajectory]
kind = "sinusoid"
amplitude = "85mm"
period = "4s"
periods = 1
sample_rate = "500Hz"

[strategy]
kind = "depth"
depth = "12um"
"""


def test_validate_reproduces_table_4_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out_dir, json_file = tmp_path / "figs", tmp_path / "v.json"
    code = main(["validate", "--out", str(out_dir), "--json", str(json_file)])
    captured = capsys.readouterr()
    assert code == 0, captured.out
    assert "8 of 8 cells within 3 % of the thesis." in captured.out
    assert "Contact cases under depth control as sec. 4.2-4.4 describe them." in captured.out
    assert "Table 4.1" not in captured.err  # no progress bars where stderr is no terminal
    records = json.loads(json_file.read_text())
    assert len(records) == 8
    for rec in records:
        for key in ("part", "strategy", "rms", "rms_eq41", "minmax", "cases_visited"):
            assert key in rec
        assert abs(rec["diff_percent"]) <= 3.0
    full = next(r for r in records if (r["part"], r["strategy"]) == ("full", "depth"))
    assert full["cases_visited"] == [
        "unconstrained",
        "partially_constrained",
        "fully_constrained",
    ]
    pngs = sorted(p.name for p in out_dir.glob("*.png"))
    assert len(pngs) == 16
    assert "partial-force.png" in pngs
    assert "flat-centreline.png" in pngs


def test_simulate_a_file_saves_result_figures_and_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "mine.toml"
    scenario.write_text(SCENARIO)
    npz, figs, js = tmp_path / "r.npz", tmp_path / "figs", tmp_path / "r.json"
    code = main(
        [
            "simulate",
            str(scenario),
            "--out",
            str(npz),
            "--figures",
            str(figs),
            "--json",
            str(js),
            "--no-progress",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "span-less-radius" in out
    assert "partially_constrained" in out
    r = SimulationResult.load(npz)
    assert r.depth.shape == (121, 501)
    assert r.info["scenario"] == "mine"
    assert len(list(figs.glob("mine-*.png"))) == 4
    rec = json.loads(js.read_text())
    assert rec["regions"]["span"]["centreline"]["rms"] == pytest.approx(rec["rms"])
    assert rec["depth_promised_m"] == pytest.approx(24e-6)


def test_simulate_a_builtin_with_overrides(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(
        [
            "simulate",
            "table41-unconstrained-force",
            "--grid",
            "1mm",
            "--set",
            "strategy.force=20N",
            "--no-progress",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "constant force 20 N" in out
    assert "thesis Table 4.1" in out


def test_engines_agree_through_the_cli(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    paths = []
    for engine in ("fast", "reference"):
        p = tmp_path / f"{engine}.npz"
        assert (
            main(
                [
                    "simulate",
                    "table41-full-depth",
                    "--grid",
                    "2mm",
                    "--set",
                    "trajectory.sample_rate=50Hz",
                    "--engine",
                    engine,
                    "--out",
                    str(p),
                    "--no-progress",
                ]
            )
            == 0
        )
        paths.append(p)
    capsys.readouterr()
    a, b = (SimulationResult.load(p) for p in paths)
    np.testing.assert_array_equal(a.depth, b.depth)


def test_a_bad_scenario_exits_2_naming_the_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "bad.toml"
    scenario.write_text(SCENARIO.replace('amplitude = "85mm"', 'amplitude = "85"'))
    assert main(["simulate", str(scenario)]) == 2
    err = capsys.readouterr().err
    assert "trajectory.amplitude" in err
    assert "bad.toml" in err
    assert "unit is missing" in err


def test_progress_bars_draw_on_a_terminal(tmp_path: Path) -> None:
    """A person at a terminal sees the bars; a log file or CI (no terminal) does not."""
    import fcntl
    import os
    import pty
    import struct
    import subprocess
    import sys
    import termios

    leader, follower = pty.openpty()
    # an 80-column terminal: tqdm sizes its bar to the terminal, and a new pty has 0 columns
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    chunks = []
    try:
        proc = subprocess.Popen(
            [sys.executable, "-m", "teleosand", "simulate", "table41-flat-force", "--grid", "1mm"],
            stdout=subprocess.DEVNULL,
            stderr=follower,
        )
        os.close(follower)
        while True:  # read while it runs: a closed terminal may drop what was not read
            try:
                data = os.read(leader, 65536)
            except OSError:  # the other side is closed and everything has been read
                break
            if not data:
                break
            chunks.append(data)
        assert proc.wait(timeout=120) == 0
    finally:
        os.close(leader)
    drawn = b"".join(chunks).decode("utf-8", "replace")
    assert "table41-flat-force" in drawn
    assert "sample" in drawn


def test_simulate_with_a_wear_table_shows_the_sheet_and_chains_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "worn.toml"
    coarse = SCENARIO.replace('grid = "0.5mm"', 'grid = "2mm"').replace("500Hz", "100Hz")
    scenario.write_text(coarse + '[wear]\nfloor = 0.4\nvolume_scale = "0.1cm^3"\n'
                        'used = "0.05cm^3"\n')  # fmt: skip
    js = tmp_path / "r.json"
    assert main(["simulate", str(scenario), "--json", str(js), "--no-progress"]) == 0
    out = capsys.readouterr().out
    wear = json.loads(js.read_text())["wear"]
    eta = [0.4 + 0.6 * np.exp(-u / 0.1e-6) for u in (0.05e-6, wear["used_end"])]
    assert wear["used_start"] == pytest.approx(0.05e-6)
    assert wear["efficiency_first"] == pytest.approx(eta[0], rel=1e-3)  # over the first sample
    assert wear["efficiency_last"] == pytest.approx(eta[1], rel=1e-3)
    line = next(x for x in out.splitlines() if x.startswith("sheet"))
    assert "wear to 0.4 over 0.1 cm^3 removed" in line
    shown = line.split("efficiency ")[1].split(",")[0].split(" to ")
    assert [float(x) for x in shown] == pytest.approx(eta, rel=1e-3)
    end = f"{wear['used_end'] * 1e6:.6g}"
    assert f"used 0.05 to {end} cm^3" in line
    # the next run, from the printed state, starts where this one ended
    again = ["--set", f"wear.used={end}cm^3", "--json", str(js), "--no-progress"]
    assert main(["simulate", str(scenario), *again]) == 0
    assert json.loads(js.read_text())["wear"]["efficiency_first"] == pytest.approx(
        wear["efficiency_last"], rel=2e-3
    )
