"""The re-scan against a wrong Preston coefficient: the raster, the scan as sanded, sessions."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from teleosand.errors import InvalidParameterError
from teleosand.parts import ConstantCurvaturePart, FlatPart
from teleosand.parts.filler import Dome, Strip
from teleosand.removal import OrbitSpeed, Preston, Sander
from teleosand.sim import ConstantForce, GivenForces, Recorded, simulate
from teleosand.study.rescan import (
    DriftSession,
    DriftSetting,
    DriftStudy,
    Raster,
    drift_session,
    drift_study,
    plot_drift,
    scan_as_sanded,
)
from tests.conftest import KP


def _path(raster: Raster, sweeps: int, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """The pad's path from the raster's velocities, summed tick by tick."""
    motion = raster.motion(sweeps)
    t = np.arange(0.0, sweeps * raster.sweep_time + 1.0, dt)
    v = np.array([motion(float(tk), None) for tk in t])  # each held until the next tick
    p = np.asarray(raster.start) + np.vstack([[0.0, 0.0], np.cumsum(v * dt, axis=0)])
    return np.concatenate([t, [t[-1] + dt]]), p


def test_raster_strokes_every_row_and_comes_back() -> None:
    r = Raster(0.05, 0.02, row_step=0.015, speed=0.05)
    t, p = _path(r, 2)
    assert r.rows.size == 4
    assert np.allclose(np.diff(r.rows), 0.04 / 3)
    assert np.allclose(p[0], (-0.05, -0.02))
    assert np.abs(p[:, 0]).max() == pytest.approx(0.05, abs=1e-4)
    assert p[:, 1].max() == pytest.approx(0.02, abs=1e-4)
    # each row is stroked end to end on the way up and on the way down
    for y in r.rows:
        on = np.abs(p[:, 1] - y) < 1e-4  # a tick of the step
        assert np.ptp(p[on, 0]) == pytest.approx(0.1, abs=1e-4)
    # two sweeps bring it back to its start, at rest from then on
    done = t >= 2 * r.sweep_time + 1e-3
    assert np.allclose(p[done], p[0], atol=1e-4)
    assert r.sweep_time == pytest.approx((4 * 0.1 + 0.04) / 0.05)


def test_raster_over_a_part_keeps_the_pad_on_it(curved_pad: Sander) -> None:
    r = Raster.over(FlatPart(0.2, 0.1), curved_pad, row_step=0.01, speed=0.04, margin=2e-3)
    assert r.half_length + curved_pad.pad_radius == pytest.approx(0.098)
    assert r.half_width + curved_pad.pad_radius == pytest.approx(0.048)
    with pytest.raises(InvalidParameterError, match="wider than the pad"):
        Raster.over(FlatPart(0.2, 0.05), curved_pad, row_step=0.01, speed=0.04)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"half_length": 0.0}, "half_length"),
        ({"half_width": -1e-3}, "half_width"),
        ({"row_step": math.nan}, "row_step"),
        ({"speed": -0.1}, "speed"),
    ],
)
def test_raster_refuses_bad_sizes(kwargs: dict[str, float], match: str) -> None:
    base = {"half_length": 0.05, "half_width": 0.01, "row_step": 0.01, "speed": 0.04}
    with pytest.raises(InvalidParameterError, match=match):
        Raster(**{**base, **kwargs})


def test_raster_refuses_no_sweeps() -> None:
    with pytest.raises(InvalidParameterError, match="sweeps"):
        Raster(0.05, 0.01, row_step=0.01, speed=0.04).motion(0)


def test_scan_as_sanded_holds_the_filler_less_prestons_volume(curved_pad: Sander) -> None:
    # a noiseless scan's heights summed over its pixels: the filler's volume (analytic) less
    # Preston's removed volume k F v T, which depends on neither the grid nor the kernel
    part = FlatPart(0.12, 0.08)
    patches = [Dome(0.0, 0.0, radius=0.035, height=0.3e-3), Strip(0.02, 0.0, 0.04, 0.01, 1e-4)]
    path = Recorded(np.linspace(0.0, 3.0, 61), np.linspace(-0.02, 0.02, 61), np.zeros(61))
    r = simulate(part, path, ConstantForce(30.0), sander=curved_pad, preston=KP, grid=0.5e-3)
    pixel = 0.25e-3
    pts = scan_as_sanded(part, patches, r, noise=0.0, rng=np.random.default_rng(3),
                         spacing=pixel)  # fmt: skip
    speed = float(OrbitSpeed().mean_speed(curved_pad, np.array([0.04 / 3.0]))[0])
    removed = KP * 30.0 * speed * 3.0
    filler = sum(p.volume for p in patches)
    volume = float(pts[:, 2].sum()) * pixel**2
    assert removed > 0.2 * filler  # the removal is a good share of what is there
    assert volume == pytest.approx(filler - removed, rel=0.01)


def test_scan_as_sanded_moves_along_the_normal_on_a_curved_part(curved_pad: Sander) -> None:
    part = ConstantCurvaturePart(0.2, 0.06, 4.0, 0.0)
    patches = [Dome(0.05, 0.0, radius=0.03, height=0.2e-3)]
    rest = Recorded([0.0, 1.0, 2.0], [0.05] * 3, [0.0] * 3)
    r = simulate(part, rest, ConstantForce(30.0), sander=curved_pad, preston=KP, grid=1e-3)
    before = scan_as_sanded(part, patches, r, noise=0.0, rng=np.random.default_rng(1))
    none = simulate(part, rest, ConstantForce(0.0), sander=curved_pad, preston=KP, grid=1e-3)
    filled = scan_as_sanded(part, patches, none, noise=0.0, rng=np.random.default_rng(1))
    shift = np.linalg.norm(filled - before, axis=1)
    # the shift is the removal, along the normal: the cylinder's slope at x = 0.05 m is
    # tan(0.2 rad), so the point also moves by sin(0.2) of it along x
    at = np.argmin(np.hypot(before[:, 0] - 0.05, before[:, 1]))
    depth = float(r.depth[np.argmin(np.abs(r.y)), np.argmin(np.abs(r.x - 0.05))])
    assert shift[at] == pytest.approx(depth, rel=0.02)
    dx = filled[at, 0] - before[at, 0]
    assert dx / shift[at] == pytest.approx(math.sin(0.2), rel=0.05)


def _setting(curved_pad: Sander, factor: float, **kw: object) -> DriftSetting:
    part = FlatPart(0.16, 0.08)
    raster = Raster.over(part, curved_pad, row_step=0.01, speed=0.04, margin=1e-3)
    coat = (Strip(0.0, 0.0, length=0.5, width=0.25, height=0.2e-3),)
    args: dict[str, object] = {"sweeps": 3, "max_depth": 30e-6, "tolerance": 60e-6,
                               "rate": 50.0, "grid": 2e-3}  # fmt: skip
    args.update(kw)
    return DriftSetting(part, coat, curved_pad, Preston(KP), factor, raster, **args)  # type: ignore[arg-type]


def _simulated(
    session: DriftSession, setting: DriftSetting, until: float | None = None
) -> np.ndarray:
    """The removal of the session's true path and force by the simulator, true coefficient."""
    s = session.run.series
    keep = s["t"] <= (np.inf if until is None else until - 1e-9)
    r = simulate(
        setting.part,
        Recorded(s["t"][keep], s["x_true"][keep], s["y_true"][keep]),
        GivenForces(s["force_on_part"][keep]),
        sander=setting.sander,
        preston=setting.factor * KP,
        grid=setting.grid,
    )
    return np.asarray(r.depth)


@pytest.fixture(scope="module")
def tiny() -> tuple[DriftSetting, DriftStudy]:
    pad = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)
    setting = _setting(pad, 0.7)
    return setting, drift_study(setting, rescan_left=0.3, reference=False)


def test_the_drift_is_the_coefficients_and_the_rescan_corrects_it(
    tiny: tuple[DriftSetting, DriftStudy],
) -> None:
    setting, study = tiny
    a, b = study.without, study.with_rescan
    for session in (a, b):
        assert np.allclose(session.removed, _simulated(session, setting), rtol=0, atol=1e-12)
    # without a re-scan the controller's tracked removal is the true one over the factor
    tracked = a.excess.thickness - a.believed
    assert np.allclose(tracked, a.removed / 0.7, rtol=0.0, atol=1e-9 * a.removed.max())
    # the re-scan saw the part as the simulator had sanded it by then
    assert b.rescan_at is not None
    assert 0.0 < b.rescan_at < setting.duration
    assert b.remaining_at_rescan is not None
    before = _simulated(b, setting, until=b.rescan_at)
    assert np.allclose(b.remaining_at_rescan, a.excess.thickness - before, atol=1e-12)
    # ... and the controller counted from its map on: the map less the removal since
    assert b.rescan is not None
    since = (b.removed - before) / 0.7
    assert np.allclose(b.believed, b.rescan.thickness - since, atol=1e-9 * b.removed.max(),
                       equal_nan=True)  # fmt: skip
    # the true filler left, from the simulator's own removal on the judged cells
    left = {s.label: np.clip((s.excess.thickness - _simulated(s, setting))[s.filled], 0.0, None)
            for s in (a, b)}  # fmt: skip
    assert left["no re-scan"].mean() > 20e-6  # the drift left filler the controller thinks gone
    assert left["re-scan"].mean() < 0.7 * left["no re-scan"].mean()
    assert b.residual_mean == pytest.approx(float(left["re-scan"].mean()), rel=1e-9)


def test_the_rescan_map_is_as_good_as_its_sigma(tiny: tuple[DriftSetting, DriftStudy]) -> None:
    _, study = tiny
    b = study.with_rescan
    assert b.rescan is not None
    assert b.rescan.sigma is not None
    assert b.remaining_at_rescan is not None
    err = (b.rescan.thickness - b.remaining_at_rescan)[b.rescan.known]
    # 0.5 mm of range noise over a 20 mm window of 0.5 mm pixels: ~23 um a cell
    assert 15e-6 < study.sigma < 35e-6
    assert 0.7 < float(err.std()) / study.sigma < 1.4
    assert abs(float(err.mean())) < 0.5 * study.sigma


def test_plot_drift_writes_a_png(tiny: tuple[DriftSetting, DriftStudy], tmp_path: Path) -> None:
    out = plot_drift([tiny[1]], tmp_path / "drift.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_setting_refuses_bad_values(curved_pad: Sander) -> None:
    with pytest.raises(InvalidParameterError, match="factor"):
        _setting(curved_pad, 0.0)
    with pytest.raises(InvalidParameterError, match="sweeps"):
        _setting(curved_pad, 1.0, sweeps=0)
    with pytest.raises(InvalidParameterError, match="tolerance"):
        _setting(curved_pad, 1.0, tolerance=-1e-6)
    with pytest.raises(InvalidParameterError, match="rescan_left"):
        drift_session(_setting(curved_pad, 1.0), rescan_left=1.0)


@pytest.mark.slow
@pytest.mark.parametrize("factor", [0.7, 1.3])
def test_the_full_demonstration(curved_pad: Sander, factor: float) -> None:
    # scripts/rescan_drift.py: the 200 x 120 mm skim coat, five sweeps, a 40 mm window
    part = FlatPart(0.2, 0.12)
    raster = Raster.over(part, curved_pad, row_step=0.01, speed=0.04, margin=1.5e-3)
    coat = (Strip(0.0, 0.0, length=0.6, width=0.36, height=0.25e-3),)
    setting = DriftSetting(part, coat, curved_pad, Preston(KP), factor, raster, 5, 30e-6,
                           30e-6, window=40e-3, rate=50.0)  # fmt: skip
    study = drift_study(setting, rescan_left=0.5, refit=True)
    ref, a, b, c = study.reference, study.without, study.with_rescan, study.refitted
    assert ref is not None
    assert c is not None
    assert c.fit is not None
    # the removal the maps measured over the tracked one is the factor, to the maps' error
    assert c.fit.factor == pytest.approx(factor, rel=0.1)
    assert ref.residual_mean < 2e-6  # without drift the mode sands the judged cells down
    assert ref.crossed == 0
    assert 8e-6 < study.sigma < 16e-6
    for s in (a, b):
        assert np.allclose(s.removed, _simulated(s, setting), rtol=0, atol=1e-12)
    if factor < 1.0:  # filler left that the controller believes gone; the re-scan finds it
        assert a.residual_mean > 40e-6
        assert b.residual_mean < 0.8 * a.residual_mean
        assert b.crossed == 0
        assert c.residual_mean < 0.25 * a.residual_mean  # the refitted coefficient: most
    else:  # sanded past the tolerance; the re-scan stops much of it
        assert a.crossed_area > 3e-3
        assert b.crossed_area < 0.5 * a.crossed_area
        assert c.crossed_area < 0.1 * a.crossed_area


def test_imports_without_the_plotting_extra() -> None:
    code = "import sys, teleosand.study.rescan; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
