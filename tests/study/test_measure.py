"""A measured coupon beside its simulation: metrics checked by independent quadrature, the
Preston coefficient recovered from a coupon sanded with another, and ``teleosand measure``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import trapezoid

from teleosand.cli import main
from teleosand.errors import InvalidParameterError
from teleosand.files.scenario import Scenario, load_builtin
from teleosand.sim import SimulationResult
from teleosand.sim.measured import MeasuredProfile
from teleosand.study.measure import compare, lowpass, plot_comparison, simulated_at

KP = 1.362e-9  # thesis ch. 4, m s^2/kg
INCH = 0.0254
NAME = "table41-flat-force"
Run = tuple[Scenario, SimulationResult]


@pytest.fixture(scope="module")
def flat_force() -> tuple[Scenario, SimulationResult]:
    scenario = load_builtin(NAME)
    return scenario, scenario.run(centreline_only=True)


def _rms_about_max(x: np.ndarray, h: np.ndarray) -> float:
    """Table 4.1's RMS, by scipy's trapezoid: an integral over the positions' span."""
    n = h / h.max()
    return float(np.sqrt(trapezoid((n - 1.0) ** 2, x) / (x[-1] - x[0])))


def _rms_about_mean(x: np.ndarray, h: np.ndarray) -> float:
    mean = trapezoid(h, x) / (x[-1] - x[0])
    return float(np.sqrt(trapezoid((h - mean) ** 2, x) / (x[-1] - x[0])))


def test_the_metrics_are_those_of_the_positions_in_the_region(flat_force: Run) -> None:
    scenario, result = flat_force
    rng = np.random.default_rng(2)
    x = np.sort(rng.uniform(-0.145, 0.145, 70))  # uneven, as read off a ruler
    depth = simulated_at(result, x) * rng.uniform(0.95, 1.05, x.size)
    c = compare(scenario, MeasuredProfile(x, depth), result=result)
    inside = np.abs(x) <= 0.104
    assert c.region.x_min == pytest.approx(-0.104)
    assert c.inside.tolist() == inside.tolist()
    xs, h = x[inside], depth[inside]
    assert c.measured.variation.rms == pytest.approx(_rms_about_max(xs, h), rel=1e-12)
    assert c.measured.variation.rms_eq41 == pytest.approx(
        _rms_about_mean(xs, h / h.max()), rel=1e-12
    )
    assert c.measured.variation.minmax == pytest.approx(1.0 - h.min() / h.max(), rel=1e-12)
    assert c.measured.spread.mean == pytest.approx(trapezoid(h, xs) / (xs[-1] - xs[0]), rel=1e-12)
    assert c.measured.spread.rms == pytest.approx(_rms_about_mean(xs, h), rel=1e-12)
    s = np.interp(xs, result.x, result.centreline)
    assert c.simulated.variation.rms == pytest.approx(_rms_about_max(xs, s), rel=1e-12)
    assert c.rms_difference == pytest.approx(
        np.sqrt(trapezoid((h - s) ** 2, xs) / (xs[-1] - xs[0])), rel=1e-12
    )
    # The simulation's own number on its grid is thesis Table 4.1's, flat, force: 0.268.
    assert c.simulated_grid.rms == pytest.approx(0.268, rel=0.025)


def test_the_ratio_of_means_recovers_a_preston_coefficient_off_by_a_factor(flat_force: Run) -> None:
    """The coupon is simulated with 1.3 times the coefficient: an independent run, not a
    scaled copy of the profile."""
    scenario, result = flat_force
    sanded = load_builtin(NAME, [f"preston={1.3 * KP!r}"]).run(centreline_only=True)
    x = np.arange(-5.5, 5.5001, 0.25) * INCH
    coupon = MeasuredProfile(x, np.interp(x, sanded.x, sanded.centreline))
    c = compare(scenario, coupon, result=result)
    assert c.mean_ratio == pytest.approx(1.3, rel=1e-9)
    assert c.measured.variation.rms == pytest.approx(c.simulated.variation.rms, rel=1e-9)


def test_the_lowpass_removes_what_lies_above_its_cutoff() -> None:
    rng = np.random.default_rng(4)
    x = np.linspace(-0.1, 0.1, 301) + rng.uniform(-0.2, 0.2, 301) * 0.2 / 300  # a ruler's
    # Shapes below the cutoff (50/m) are kept, ends included: to the resampling's error where
    # they do not bend at the ends; a bend there (the cosine's) leaks a little through the
    # odd continuation's jump in curvature, 0.5 % here.
    slow = 3e-6 + 20e-6 * x + 2e-6 * np.sin(2 * np.pi * 10 * (x + 0.1))
    assert np.abs(lowpass(x, slow, 50.0) - slow).max() < 0.001e-6
    wave = slow + 1e-6 * np.cos(2 * np.pi * 12 * x)
    assert np.abs(lowpass(x, wave, 50.0) - wave).max() < 0.006e-6
    # A ripple above it goes, but at the two readings at the ends, kept as they are.
    ripple = 0.5e-6 * np.sin(2 * np.pi * 250 * x)
    kept = lowpass(x, slow + ripple, 50.0) - slow
    assert np.abs(kept[[0, -1]] - ripple[[0, -1]]).max() < 1e-12
    middle = np.abs(x) < 0.08  # a cutoff wavelength (20 mm) from the ends
    assert np.abs(kept[middle]).max() < 0.03e-6
    assert np.sqrt(np.mean(kept**2)) < 0.2 * np.sqrt(np.mean(ripple**2))


def test_the_thesis_cutoff_as_printed_is_refused() -> None:
    x = np.linspace(-0.1, 0.1, 41)
    with pytest.raises(InvalidParameterError, match=r">= 5 1/m .*0.05 per mm is 50 1/m"):
        lowpass(x, np.ones_like(x), 0.05)


def test_positions_off_the_part_or_out_of_the_region_are_refused(flat_force: Run) -> None:
    scenario, result = flat_force
    with pytest.raises(InvalidParameterError, match=r"160 mm.*-150 to 150 mm"):
        compare(scenario, MeasuredProfile([0.0, 0.16], [1e-6, 1e-6]), result=result)
    with pytest.raises(InvalidParameterError, match=r"1 measured position\(s\) in the region"):
        compare(scenario, MeasuredProfile([0.0, 0.12], [1e-6, 1e-6]), result=result)


def test_the_figure_is_drawn(flat_force: Run, tmp_path: Path) -> None:
    scenario, result = flat_force
    x = np.linspace(-0.14, 0.14, 29)
    c = compare(scenario, MeasuredProfile(x, simulated_at(result, x)), result=result, cutoff=50.0)
    path = plot_comparison(c, tmp_path / "m.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------- the command line

SIGMA = 0.25e-6  # m, the noise added to the simulated coupon


def _noisy_coupon(result: SimulationResult, x: np.ndarray, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.interp(x, result.x, result.centreline) + rng.normal(0.0, SIGMA, x.size)


def test_measure_a_coupon_in_inches_against_its_scenario(
    flat_force: Run, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, result = flat_force
    x = np.arange(-5.5, 5.5001, 0.25)  # in, off a ruler
    depth = _noisy_coupon(result, x * INCH, 7) / INCH
    lines = ["# coupon sanded with constant force", "# resolution: 0.0001in"]
    lines += ["position (in),depth (in)"] + [
        f"{a:.2f},{d:.7f}" for a, d in zip(x, depth, strict=True)
    ]
    csv = tmp_path / "coupon-in.csv"
    csv.write_text("\n".join(lines) + "\n")
    out_json, figure = tmp_path / "m.json", tmp_path / "fig" / "m.png"
    code = main(["measure", str(csv), "--against", NAME, "--json", str(out_json),
                 "--figure", str(figure)])  # fmt: skip
    printed = capsys.readouterr().out
    assert code == 0
    assert "RMS about max (Table 4.1)" in printed
    assert "33 readings" in printed  # |x| <= 104 mm at 6.35 mm steps
    assert figure.is_file()
    rec = json.loads(out_json.read_text())
    m, s = rec["measured"], rec["simulated"]
    peak = float(result.centreline.max())
    # Within the noise: 0.25 um on a 27 um peak moves each normalised reading by ~1 %.
    assert m["rms"] == pytest.approx(s["rms"], abs=4 * SIGMA / peak)
    assert m["minmax"] == pytest.approx(s["minmax"], abs=8 * SIGMA / peak)
    assert m["mean_m"] == pytest.approx(s["mean_m"], abs=3 * SIGMA / np.sqrt(33))
    assert rec["difference"]["rms_m"] == pytest.approx(SIGMA, rel=0.35)
    assert rec["difference"]["mean_ratio"] == pytest.approx(1.0, abs=3 * SIGMA / 20e-6)
    assert rec["resolution_m"] == pytest.approx(2.54e-6)


def test_measure_a_coupon_in_mm_with_the_filter(
    flat_force: Run, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, result = flat_force
    x = np.arange(-140.0, 140.001, 2.0)  # mm, a profilometer's steps
    depth = _noisy_coupon(result, x * 1e-3, 8) * 1e6
    lines = ["x [mm],removed [um]"] + [f"{a:.1f},{d:.4f}" for a, d in zip(x, depth, strict=True)]
    csv = tmp_path / "coupon-mm.csv"
    csv.write_text("\n".join(lines) + "\n")
    out_json = tmp_path / "m.json"
    code = main(["measure", str(csv), "--against", NAME, "--filter", "0.05/mm",
                 "--json", str(out_json)])  # fmt: skip
    assert code == 0
    assert "FFT low-pass at 50 1/m" in capsys.readouterr().out
    rec = json.loads(out_json.read_text())
    assert rec["filter_cutoff_per_m"] == 50.0
    # The filter takes out most of the noise: the difference is well below it.
    assert rec["difference"]["rms_m"] < 0.6 * SIGMA
    assert rec["measured"]["rms"] == pytest.approx(rec["simulated"]["rms"], abs=2 * SIGMA / 27e-6)


def test_measure_two_scans_in_the_part_frame(
    flat_force: Run, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    trimesh = pytest.importorskip("trimesh")
    _, result = flat_force
    rng = np.random.default_rng(9)
    for name, removed, step in (("before.ply", False, 0.5), ("after.ply", True, 0.6)):
        gx, gy = np.meshgrid(np.arange(-146.0, 146.0, step), np.arange(-6.0, 6.0, step))
        x, y = gx.ravel() + rng.uniform(-0.2, 0.2, gx.size), gy.ravel()
        z = 5.0 + 0.002 * x + rng.normal(0.0, 0.5e-3, x.size)  # mm: a slightly tilted plate
        if removed:
            z -= np.interp(x * 1e-3, result.x, result.centreline) * 1e3
        trimesh.PointCloud(np.column_stack([x, y, z])).export(tmp_path / name)
    out_json = tmp_path / "m.json"
    code = main(["measure", "--before", str(tmp_path / "before.ply"), "--after",
                 str(tmp_path / "after.ply"), "--unit", "mm", "--against", NAME,
                 "--json", str(out_json)])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    rec = json.loads(out_json.read_text())
    assert rec["readings_in_region"] == 105  # every 2 mm over |x| <= 104 mm
    assert rec["difference"]["mean_ratio"] == pytest.approx(1.0, abs=0.01)
    assert rec["measured"]["rms"] == pytest.approx(rec["simulated"]["rms"], abs=0.01)


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["measure", "--against", NAME], "exactly one of FILE"),
        (["measure", "c.csv", "--scans", "s.toml", "--against", NAME], "FILE, --scans"),
        (["measure", "--before", "b.ply", "--against", NAME], "--after = None"),
        (["measure", "c.csv", "--against", "no-such-scenario"], "a scenario file or a built-in"),
        (["measure", "bad.csv", "--against", NAME], "line 2: column 'depth [um]' = 'x'"),
        (["measure", "c.csv", "--against", NAME, "--filter", "0.05"], "the unit is missing"),
        (
            ["measure", "c.csv", "--against", NAME, "--filter", "0.05/m"],
            ">= 3.571 1/m (one wave over the 280 mm profile)",
        ),
        (["measure", "far.csv", "--against", NAME], "a position on the simulated part"),
        (
            ["measure", "ruler.csv", "--against", NAME],
            "ruler.csv: x = '279.4 mm' is not allowed: x must be a position on the simulated "
            "part, -150 to 150 mm along x (the part frame is centred on the part: from "
            "positions read off a ruler from one end, subtract the reading at the part's "
            "centre)",
        ),
        (["measure", "--scans", "none.toml", "--against", NAME], "coupon file = 'none.toml'"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
    argv: list[str], says: str,
) -> None:  # fmt: skip
    monkeypatch.chdir(tmp_path)
    Path("c.csv").write_text("x [mm],depth [um]\n-140,1\n0,2\n140,1\n")
    Path("bad.csv").write_text("x [mm],depth [um]\n0,x\n")
    Path("far.csv").write_text("x [mm],depth [um]\n0,1\n200,1\n")
    Path("ruler.csv").write_text("x [in],depth [in]\n0,0.0004\n5.5,0.0003\n11,0.0004\n")
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse refuses a malformed option itself
        code = int(exit_.code or 0)
    assert code == 2
    err = capsys.readouterr().err
    assert says in err
    assert len(err.strip().splitlines()) == 1
