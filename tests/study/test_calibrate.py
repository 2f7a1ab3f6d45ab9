"""Preston calibration against independent fits of the raw simulation."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy import optimize, stats

from teleosand.errors import InvalidParameterError
from teleosand.files.presets import Preset, load_preset
from teleosand.files.scenario import Scenario, load_builtin
from teleosand.removal import Preston
from teleosand.sim import GivenForces, simulate
from teleosand.sim.measured import MeasuredProfile
from teleosand.study.calibrate import (
    Coupon,
    calibrate,
    plot_modulus_profile,
    plot_residuals,
    synthetic_coupons,
)

KP = 1.5e-9  # m s^2/kg, the "true" coefficient of the synthetic coupons
FLAT = "table41-flat-force"
CURVED = ("table41-unconstrained-force", "table41-full-force")


def _raw_centreline(s: Scenario, kp: float, modulus: float | None = None) -> tuple:
    """The scenario's centreline, simulated directly (no replay) with ``kp`` and ``modulus``;
    constant-force scenarios only, whose forces do not depend on either."""
    tool = (
        s.preset.tool
        if modulus is None
        else dataclasses.replace(s.preset.tool, pad_modulus=modulus)
    )
    r = simulate(
        s.part, s.trajectory, s.strategy, sander=tool.as_sander(), preston=kp,
        speed_model=s.speed_model, grid=s.grid, centreline_only=True,
    )  # fmt: skip
    return r.x, r.centreline


def _residuals(coupons: list[Coupon], kp: float, modulus: float | None = None) -> np.ndarray:
    out = []
    for c in coupons:
        x, d = _raw_centreline(c.scenario, kp, modulus)
        out.append(c.profile.depth - np.interp(c.profile.x, x, d))
    return np.concatenate(out)


def test_the_fitted_coefficient_is_that_of_an_independent_least_squares() -> None:
    """k_p against scipy's least_squares on the raw simulation, and the interval's ends
    where the raw sum of squares is up by s^2 F(0.95; 1, n - 1) (profile likelihood)."""
    coupons = synthetic_coupons(
        [load_builtin(FLAT)] * 2, preston=KP, position_error=0.0, rng=np.random.default_rng(7)
    )
    cal = calibrate(coupons)
    fit = optimize.least_squares(lambda k: _residuals(coupons, k[0] * 1e-9), [1.0], xtol=1e-14)
    assert cal.preston == pytest.approx(fit.x[0] * 1e-9, rel=1e-7)
    n = sum(c.profile.size for c in coupons)
    sse = float(np.sum(_residuals(coupons, cal.preston) ** 2))
    s2 = sse / (n - 1)
    assert cal.sigma == pytest.approx(np.sqrt(s2), rel=1e-6)
    for end in cal.preston_interval:
        rise = float(np.sum(_residuals(coupons, end) ** 2)) - sse
        assert rise == pytest.approx(s2 * stats.f.ppf(0.95, 1, n - 1), rel=1e-5)
    lo, hi = cal.preston_interval
    assert lo < KP < hi
    assert cal.residuals[0] == pytest.approx(_residuals(coupons[:1], cal.preston), abs=1e-15)


def test_the_interval_shrinks_as_one_over_the_root_of_the_coupons() -> None:
    one = calibrate(
        synthetic_coupons([load_builtin(FLAT)], preston=KP, rng=np.random.default_rng(11)),
        position_error=0.5e-3,
    )
    four = calibrate(
        synthetic_coupons([load_builtin(FLAT)] * 4, preston=KP, rng=np.random.default_rng(12)),
        position_error=0.5e-3,
    )
    for cal in (one, four):
        assert cal.preston_interval[0] < KP < cal.preston_interval[1]
    assert four.preston_width / one.preston_width == pytest.approx(0.5, rel=0.2)


def test_a_depth_controlled_coupon_is_fitted_by_replaying_its_forces() -> None:
    """Depth control chose its forces with the scenario's k_p (1.362e-9); the coupon's true
    k_p is 1.25 times that. Readings simulated directly from those forces at the true k_p,
    without noise, give the true k_p back, and the interval closes on it."""
    s = load_builtin("table41-partial-depth")
    k0 = s.preset.preston.coefficient
    commands = s.run(centreline_only=True).force_command
    sander = s.preset.tool.as_sander()
    r = simulate(
        s.part, s.trajectory, GivenForces(commands), sander=sander, preston=1.25 * k0,
        grid=s.grid, centreline_only=True,
    )  # fmt: skip
    x = np.arange(-0.12, 0.1201, 0.004)
    profile = MeasuredProfile(x, np.interp(x, r.x, r.centreline), resolution=1e-12)
    cal = calibrate([Coupon(s, profile)])
    assert cal.preston == pytest.approx(1.25 * k0, rel=1e-9)
    assert cal.preston_width < 1e-6 * cal.preston


def test_the_modulus_is_that_of_an_independent_two_parameter_fit() -> None:
    """k_p and E from least_squares over both on the raw simulation of curved coupons."""
    scenarios = [load_builtin(n) for n in CURVED]
    coupons = synthetic_coupons(
        scenarios, preston=KP, modulus=500e3, position_error=0.0, rng=np.random.default_rng(5)
    )
    cal = calibrate(coupons, fit_modulus=True)
    fit = optimize.least_squares(
        lambda p: _residuals(coupons, p[0] * 1e-9, p[1] * 1e5) * 1e6, [1.4, 5.5],
        diff_step=1e-4, xtol=1e-10, ftol=1e-12,
    )  # fmt: skip
    assert cal.preston == pytest.approx(fit.x[0] * 1e-9, rel=2e-4)
    assert cal.modulus == pytest.approx(fit.x[1] * 1e5, rel=2e-3)
    lo, hi = cal.modulus_interval or (0.0, 0.0)
    assert lo < cal.modulus < hi
    assert cal.tool.pad_modulus == cal.modulus
    # the profile's threshold is where the raw sum of squares, minimised over k_p, rises
    for end in (lo, hi):
        best = optimize.minimize_scalar(
            lambda k, e=end: float(np.sum(_residuals(coupons, k * 1e-9, e) ** 2)),
            bounds=(0.5, 3.0), method="bounded", options={"xatol": 1e-9},
        )  # fmt: skip
        assert best.fun == pytest.approx(cal.threshold, rel=1e-3)


def test_noise_free_curved_coupons_give_the_true_modulus() -> None:
    coupons = synthetic_coupons(
        [load_builtin(n) for n in CURVED], preston=KP, modulus=450e3, position_error=0.0,
        noise=0.0, resolution=1e-12, rng=np.random.default_rng(0),
    )  # fmt: skip
    cal = calibrate(coupons, fit_modulus=True)
    assert cal.modulus == pytest.approx(450e3, rel=1e-3)
    assert cal.preston == pytest.approx(KP, rel=1e-4)


def test_the_preset_written_runs_with_the_fitted_coefficient(tmp_path: Path) -> None:
    coupons = synthetic_coupons(
        [load_builtin(n) for n in CURVED], preston=KP, modulus=500e3,
        rng=np.random.default_rng(2),
    )  # fmt: skip
    cal = calibrate(coupons, fit_modulus=True, position_error=0.5e-3)
    path = cal.write_preset(tmp_path / "fitted.toml")
    p = load_preset(path)
    assert p.name == "fitted"
    assert p.preston.coefficient == cal.preston
    assert p.tool == cal.tool
    assert p.sander.pad_modulus == cal.modulus
    assert "interval" in p.description
    text = path.read_text(encoding="utf-8")
    assert "95% interval" in text
    assert repr(cal.preston_interval[0]) in text


def test_figures(tmp_path: Path) -> None:
    coupons = synthetic_coupons(
        [load_builtin(n) for n in CURVED], preston=KP, modulus=500e3,
        rng=np.random.default_rng(4),
    )  # fmt: skip
    cal = calibrate(coupons, fit_modulus=True, position_error=0.5e-3)
    for path in (
        plot_residuals(cal, tmp_path / "residuals.png"),
        plot_modulus_profile(cal, tmp_path / "profile.png"),
    ):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    flat = calibrate(
        synthetic_coupons([load_builtin(FLAT)], preston=KP, rng=np.random.default_rng(4))
    )
    with pytest.raises(InvalidParameterError, match="fit_modulus=True"):
        plot_modulus_profile(flat, tmp_path / "none.png")


def test_refusals_say_what_is_allowed() -> None:
    flat = synthetic_coupons([load_builtin(FLAT)], preston=KP, rng=np.random.default_rng(0))
    with pytest.raises(InvalidParameterError, match="flat part"):
        calibrate(flat, fit_modulus=True)
    curved = synthetic_coupons([load_builtin(CURVED[0])], preston=KP, rng=np.random.default_rng(0))
    with pytest.raises(InvalidParameterError, match="one tool"):
        calibrate(flat + curved)
    with pytest.raises(InvalidParameterError, match="at least one"):
        calibrate([])
    with pytest.raises(InvalidParameterError, match="level"):
        calibrate(flat, level=95)
    with pytest.raises(InvalidParameterError, match="position_error"):
        calibrate(flat, position_error=float("nan"))
    with pytest.raises(InvalidParameterError, match="None unless fit_modulus"):
        calibrate(flat, modulus_bounds=(1e5, 1e6))
    with pytest.raises(InvalidParameterError, match=r"bound of the search.*--modulus-min"):
        calibrate(curved, fit_modulus=True, modulus_bounds=(1e6, 3e6))
    # One measurement given twice would count its readings twice and narrow the interval.
    twice = [flat[0], dataclasses.replace(flat[0], name="again")]
    with pytest.raises(InvalidParameterError, match=r"coupon again.*given once"):
        calibrate(twice)
    with pytest.raises(InvalidParameterError, match=r"\|x\| <= 150 mm"):
        Coupon(load_builtin(FLAT), MeasuredProfile([0.0, 0.16], [1e-6, 1e-6]))
    with pytest.raises(InvalidParameterError, match="positive depths"):
        calibrate([Coupon(load_builtin(FLAT), MeasuredProfile([0.0, 0.05], [-5e-6, -6e-6]))])
    with pytest.raises(InvalidParameterError, match="Generator"):
        synthetic_coupons([load_builtin(FLAT)], preston=KP, rng=1)  # type: ignore[arg-type]


def test_the_quantisation_bounds_sigma_below() -> None:
    """Readings that fit exactly still carry the indicator's rounding: sigma is never
    below resolution / sqrt(12)."""
    s = load_builtin(FLAT)
    x, d = _raw_centreline(s, KP)
    marks = np.arange(-0.1, 0.1001, 0.01)
    exact = MeasuredProfile(marks, np.interp(marks, x, d), resolution=2e-6)
    cal = calibrate([Coupon(s, exact)])
    assert cal.sigma == pytest.approx(2e-6 / np.sqrt(12.0), rel=1e-12)
    assert cal.preston == pytest.approx(KP, rel=1e-12)


def test_another_tool_is_calibrated_too() -> None:
    """A belt sander's coupon: Preston's law is linear in k_p for every tool."""
    s = load_builtin("tools-belt-flat-force")
    [c] = synthetic_coupons([s], preston=2e-9, rng=np.random.default_rng(3))
    cal = calibrate([c], position_error=0.5e-3)
    assert cal.preston_interval[0] < 2e-9 < cal.preston_interval[1]
    assert cal.to_preset("belt").tool == s.preset.tool
    kp_half = dataclasses.replace(s, preset=Preset("x", "", s.preset.tool, Preston(1e-9)))
    assert calibrate([Coupon(kp_half, c.profile)]).preston == pytest.approx(cal.preston, rel=1e-12)
