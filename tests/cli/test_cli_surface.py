"""``teleosand excess``, ``teleosand dwell`` and ``teleop --mode surface``, run as a user runs
them: the CLI's main with argv, on the files ``teleosand excess --demo`` writes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from teleosand.cli import main
from teleosand.files.excess import read_excess
from teleosand.parts.filler import filled_excess
from teleosand.sim import SimulationResult
from teleosand.study.excess import DEMO_PATCHES, demo_pose


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The demo's files and the map `teleosand excess` makes of them (2 mm)."""
    d = tmp_path_factory.mktemp("surface-demo")
    assert main(["excess", "--demo", str(d)]) == 0
    code = main(["excess", "--nominal", str(d / "part.toml"), "--scan", str(d / "scan.toml"),
                 "--spacing", "2mm", "--out", str(d / "map.npz"),
                 "--figure", str(d / "map.png")])  # fmt: skip
    assert code == 0
    return d


def _scan_table(d: Path, registration: str) -> Path:
    path = d / f"scan-{abs(hash(registration))}.toml"
    path.write_text(
        '[part]\nkind = "scan"\nfile = "scan.ply"\nunit = "mm"\nlength = "250mm"\n'
        f'width = "100mm"\nfixture = false\n{registration}',
        encoding="utf-8",
    )
    return path


def _mm(point: np.ndarray) -> str:
    return ", ".join(f'"{float(v) * 1e3!r}mm"' for v in point)


def test_the_demo_prints_the_commands_to_run_on_its_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["excess", "--demo", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for cmd in ("teleosand excess --nominal", "teleosand dwell", "teleop --sim"):
        assert cmd in out
    for name in ("part.toml", "scan.toml", "scan.ply", "controller.toml", "truth.npz"):
        assert (tmp_path / name).stat().st_size > 0


def test_the_map_of_the_demo_scan_recovers_its_filler(demo: Path) -> None:
    m = read_excess(demo / "map.npz")
    truth = filled_excess(0.25, 0.1, DEMO_PATCHES, 2e-3)  # the patches summed, no scan
    assert np.array_equal(m.x, truth.x)
    assert np.array_equal(m.y, truth.y)
    assert m.sigma is not None
    known = m.known
    z = (m.thickness - truth.thickness)[known] / m.sigma[known]
    assert known.mean() > 0.95
    assert np.abs(z).max() < 5.0
    assert 0.85 < z.std() < 1.15
    # the net volume against the patches' closed-form volumes (pi a b h / 3)
    volume = float(np.nansum(m.thickness)) * 4e-6
    expected = sum(p.volume for p in DEMO_PATCHES)
    assert volume == pytest.approx(expected, rel=0.05)
    assert (demo / "map.png").stat().st_size > 10_000


def test_excess_prints_the_summary(demo: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out_map = demo / "again.npz"
    argv = ["excess", "--nominal", str(demo / "part.toml"), "--scan", str(demo / "scan.toml"),
            "--spacing", "4mm", "--out", str(out_map)]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    m = read_excess(out_map)
    assert "given transform" in out
    assert f"grid          {m.x.size} x {m.y.size} at 4 mm" in out
    volume = float(np.nansum(m.thickness)) * 16e-6 * 1e9
    assert f"filler        {volume:.4g} mm^3" in out
    holes = int((~m.known).sum())
    assert f"holes         {holes} of {m.thickness.size} grid points" in out
    assert m.sigma is not None
    assert f"sigma         {float(np.median(m.sigma[m.known])) * 1e6:.3g} um" in out


def test_a_poor_registration_is_refused_with_the_scan_error(
    demo: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    part = np.array([[-0.1, -0.04, 0.0], [0.1, -0.04, 0.0], [0.1, 0.04, 0.0],
                     [-0.1, 0.04, 0.0], [0.0, 0.0, 0.01]])  # fmt: skip
    scan = demo_pose().inverse().apply(part)
    scan += np.array([[3, 0, 0], [0, -3, 0], [-3, 0, 2], [0, 3, 0], [0, 0, -3]]) * 1e-3
    rows = "".join(
        f"[[part.fiducials]]\nscan = [{_mm(s)}]\npart = [{_mm(p)}]\n"
        for s, p in zip(scan, part, strict=True)
    )
    table = _scan_table(demo, rows)
    code = main(["excess", "--nominal", str(demo / "part.toml"), "--scan", str(table),
                 "--out", str(demo / "poor.npz")])  # fmt: skip
    assert code == 2
    err = capsys.readouterr().err
    assert "mm RMS residual" in err
    assert "register the scan again" in err
    assert not (demo / "poor.npz").exists()


@pytest.mark.parametrize(
    ("registration", "says"),
    [
        ("", "not in the part frame"),  # left in the scanner's frame
        ('[part.transform]\nrotation = ["180deg", "0deg", "30deg"]\n'
         'translation = ["120mm", "-50mm", "580mm"]\n', "not in the part frame"),
    ],
)  # fmt: skip
def test_a_scan_not_in_the_part_frame_is_refused(
    demo: Path, capsys: pytest.CaptureFixture[str], registration: str, says: str
) -> None:
    table = _scan_table(demo, registration)
    code = main(["excess", "--nominal", str(demo / "part.toml"), "--scan", str(table),
                 "--out", str(demo / "off.npz")])  # fmt: skip
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("teleosand excess: ")
    assert says in err


def test_excess_needs_its_files_or_the_demo(demo: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["excess", "--nominal", str(demo / "part.toml"), "--out", "m.npz"]) == 2
    assert "--scan" in capsys.readouterr().err
    assert main(["excess", "--demo", str(demo / "x"), "--scan", "s.toml"]) == 2
    assert "absent with --demo" in capsys.readouterr().err
    assert main(["excess", "--nominal", "nowhere", "--scan", str(demo / "scan.toml"),
                 "--out", "m.npz"]) == 2  # fmt: skip
    assert "a built-in scenario" in capsys.readouterr().err


def _numbers(line: str) -> list[float]:
    return [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?", line)]


def test_dwell_plans_the_bound_and_the_simulator_agrees(
    demo: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    figure = demo / "dwell.png"
    code = main(["dwell", str(demo / "map.npz"), "--part", str(demo / "part.toml"),
                 "--force", "10N", "--raster", "6mm", "--figure", str(figure)])  # fmt: skip
    assert code == 0
    out = capsys.readouterr().out
    lines = {ln.split()[0]: ln for ln in out.splitlines() if ln.strip()}
    planned, simulated = _numbers(lines["planned"]), _numbers(lines["simulated"])
    # residual RMS, over-sanded area, (tolerance), deepest
    np.testing.assert_allclose(simulated, planned, rtol=0.02, atol=0.02)
    m = read_excess(demo / "map.npz")
    filled = m.known & (np.nan_to_num(m.thickness) > 0.0)
    excess_rms = float(np.sqrt(np.mean(m.thickness[filled] ** 2))) * 1e6
    assert planned[0] < 0.5 * excess_rms  # the plan takes most of the filler off
    total, dwelling, travelling = _numbers(lines["time"])[:3]
    assert total == pytest.approx(dwelling + travelling, rel=2e-3)
    assert figure.stat().st_size > 10_000


def test_dwell_refuses_a_file_that_is_not_a_map(
    demo: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["dwell", str(demo / "scan.ply"), "--part", str(demo / "part.toml"),
                 "--force", "10N"])  # fmt: skip
    assert code == 2
    assert "not an excess map" in capsys.readouterr().err


def _teleop(demo: Path, out: Path, *extra: str) -> list[str]:
    return ["teleop", "--sim", "--part", str(demo / "part.toml"), "--mode", "surface",
            "--plant", "ideal", "--rate", "250Hz", "--grid", "1mm", "--json",
            "--out", str(out), *extra]  # fmt: skip


def test_teleop_sands_the_demo_map_and_never_below_the_tolerance(
    demo: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = demo / "run"
    argv = _teleop(demo, out, "--config", str(demo / "controller.toml"), "--duration", "6s")
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["mode"] == "surface"
    assert summary["reasons"]["to-surface"] > 100
    assert summary["reasons"]["surface-reached"] > 100
    m = read_excess(demo / "map.npz")
    removal = SimulationResult.load(out / "removal.npz")
    # the 1 mm removal grid holds the 2 mm map's nodes: compare there, no interpolation
    ix = np.searchsorted(np.round(removal.x, 9), np.round(m.x, 9))
    iy = np.searchsorted(np.round(removal.y, 9), np.round(m.y, 9))
    assert np.allclose(removal.x[ix], m.x)
    assert np.allclose(removal.y[iy], m.y)
    cut = removal.depth[np.ix_(iy, ix)]
    below = np.nanmax(cut - m.thickness)
    assert cut.max() > 5e-6  # it sanded
    assert below <= 10e-6 * 1.02  # the configuration's tolerance
    surface = summary["surface"]
    assert surface["max_over_sanding_m"] == pytest.approx(max(0.0, below), abs=1e-9)
    assert surface["tolerance_m"] == 10e-6


def test_teleop_takes_the_map_from_the_command_line(
    demo: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = _teleop(demo, demo / "run2", "--excess", str(demo / "map.npz"), "--tolerance", "4um",
                   "--duration", "1s")  # fmt: skip
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["surface"]["tolerance_m"] == 4e-6
    assert "to-surface" in summary["reasons"]


@pytest.mark.parametrize(
    ("extra", "says"),
    [
        ((), "a --config file with a [surface] table, or --excess"),
        (("--excess", "map.npz"), "--tolerance = 'missing'"),
    ],
)
def test_surface_mode_without_a_map_is_an_error(
    demo: Path, capsys: pytest.CaptureFixture[str], extra: tuple[str, ...], says: str
) -> None:
    argv = _teleop(demo, demo / "never", "--duration", "1s",
                   *(("--excess", str(demo / "map.npz")) if extra else ()))  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert says in err
    assert not (demo / "never").exists()


def test_a_map_outside_surface_mode_is_an_error(
    demo: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["teleop", "--sim", "--mode", "depth", "--excess", str(demo / "map.npz"),
            "--tolerance", "4um", "--duration", "1s"]  # fmt: skip
    assert main(argv) == 2
    assert "given with --mode surface only" in capsys.readouterr().err


def test_a_cad_mesh_of_the_part_gives_the_same_map(
    demo: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import trimesh

    from teleosand.geometry.synthetic import surface_of
    from teleosand.parts import ConstantCurvaturePart

    part = ConstantCurvaturePart(0.25, 0.1, kx=2.0, ky=1.33)
    x, y = np.linspace(-0.125, 0.125, 126), np.linspace(-0.05, 0.05, 51)
    X, Y = np.meshgrid(x, y)
    Z = surface_of(part, extent=0.15).derivatives(X, Y)[0]
    vertices = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()]) * 1e3  # mm
    k = np.arange((y.size - 1) * x.size).reshape(y.size - 1, x.size)[:, :-1].ravel()
    faces = np.vstack([np.column_stack([k, k + 1, k + x.size + 1]),
                       np.column_stack([k, k + x.size + 1, k + x.size])])  # fmt: skip
    stl = demo / "nominal.stl"
    trimesh.Trimesh(vertices, faces, process=False).export(stl)
    argv = ["excess", "--nominal", str(stl), "--nominal-unit", "mm", "--scan",
            str(demo / "scan.toml"), "--out", str(demo / "from-mesh.npz")]  # fmt: skip
    assert main(argv) == 0
    assert "mesh nominal.stl" in capsys.readouterr().out
    a, b = read_excess(demo / "map.npz"), read_excess(demo / "from-mesh.npz")
    assert np.array_equal(a.x, b.x)
    assert np.array_equal(a.y, b.y)
    both = a.known & b.known
    assert both.mean() > 0.95
    # linear over 2 mm triangles: within h^2 k / 8 = 1 um of the exact surface
    assert np.abs(a.thickness - b.thickness)[both].max() < 1.5e-6


def test_the_map_is_written_without_matplotlib(
    demo: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import sys

    for name in [n for n in sys.modules if n.partition(".")[0] == "matplotlib"] + ["matplotlib"]:
        monkeypatch.setitem(sys.modules, name, None)
    argv = ["excess", "--nominal", str(demo / "part.toml"), "--scan", str(demo / "scan.toml"),
            "--spacing", "5mm", "--out", str(demo / "plain.npz"),
            "--figure", str(demo / "plain.png")]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "figure skipped" in out
    assert "teleosand[plots]" in out
    assert read_excess(demo / "plain.npz").spacing == pytest.approx((5e-3, 5e-3))
    assert not (demo / "plain.png").exists()
