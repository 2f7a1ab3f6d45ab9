"""The wear fit against coupons made by the simulator and by an ODE solver, and the session."""

from __future__ import annotations

import math
import runpy
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from teleosand.errors import InvalidParameterError
from teleosand.removal import Preston, VolumeWear
from teleosand.study.wear import (
    Coupon,
    fit_wear,
    plot_wear_session,
    synthetic_coupons,
    wear_session,
)

KP = Preston(1.362e-9)
TRUTH = VolumeWear(0.4, 2e-6)


def test_fit_recovers_the_simulated_sheet() -> None:
    coupons = synthetic_coupons(TRUTH, KP, count=10, minutes=0.25, noise=0.0, seed=0)
    fit = fit_wear(coupons)
    # the coupons' volumes are the simulator's grid sums: the fit sees the grid's quadrature
    assert fit.preston.coefficient == pytest.approx(KP.coefficient, rel=5e-3)
    assert fit.wear.floor == pytest.approx(0.4, abs=5e-3)
    assert fit.wear.volume_scale == pytest.approx(2e-6, rel=2e-2)
    assert fit.residual_rms < 1e-3


def test_fit_intervals_hold_the_truth_with_noise() -> None:
    coupons = synthetic_coupons(TRUTH, KP, count=10, minutes=0.25, noise=0.01, seed=4)
    fit = fit_wear(coupons)
    assert fit.floor_interval[0] < 0.4 < fit.floor_interval[1]
    assert fit.volume_scale_interval[0] < 2e-6 < fit.volume_scale_interval[1]
    assert fit.preston_interval[0] < KP.coefficient < fit.preston_interval[1]
    assert fit.volume_scale_interval[1] - fit.volume_scale_interval[0] < 1e-6
    assert fit.predicted.shape == (10,)


def _ode_coupons(rng: np.random.Generator, noise: float) -> list[Coupon]:
    """Twelve coupons at constant force and speed, their volumes from solve_ivp, noisy."""
    force, speed, dt = 30.0, 1.645, 15.0
    rate = KP.coefficient * force * speed

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        return np.array([(0.4 + 0.6 * math.exp(-y[0] / 2e-6)) * rate])

    ends = np.arange(13) * dt
    sol = solve_ivp(rhs, (0.0, ends[-1]), [0.0], t_eval=ends, rtol=1e-10, atol=1e-20)
    volumes = np.diff(sol.y[0])
    return [
        Coupon(v * (1.0 + noise * rng.standard_normal()), [force], [speed], [dt]) for v in volumes
    ]


def test_fit_intervals_cover_at_their_level() -> None:
    rng = np.random.default_rng(11)
    hits = np.zeros(3)
    runs = 80
    for _ in range(runs):
        fit = fit_wear(_ode_coupons(rng, 0.02))
        for i, (lo, hi), true in (
            (0, fit.floor_interval, 0.4),
            (1, fit.volume_scale_interval, 2e-6),
            (2, fit.preston_interval, KP.coefficient),
        ):
            hits[i] += lo <= true <= hi
    # 95 % intervals: 80 runs cover 76 on average; 68 or fewer has probability < 0.1 %
    assert (hits / runs > 0.85).all(), hits


def test_a_sheet_that_does_not_wear_is_not_fitted_a_certain_volume_scale() -> None:
    rng = np.random.default_rng(3)
    force, speed, dt = 30.0, 1.645, 15.0
    fresh = KP.coefficient * force * speed * dt  # every coupon: a fresh sheet's volume
    coupons = [Coupon(fresh * (1 + 0.01 * rng.standard_normal()), [force], [speed], [dt])
               for _ in range(10)]  # fmt: skip
    fit = fit_wear(coupons)
    # no decay in the data: any V0 far beyond what was removed fits, and a floor of 1 does
    lo, hi = fit.volume_scale_interval
    assert 0.0 <= lo < 10 * fresh
    assert hi > 1e6 * fresh
    assert 0.0 <= fit.floor_interval[0] <= fit.floor_interval[1] <= 1.0
    assert fit.floor_interval[1] == 1.0
    assert fit.preston_interval[0] < KP.coefficient < fit.preston_interval[1]


def test_fit_refuses_too_few_coupons_and_bad_coupons() -> None:
    one = Coupon(1e-9, [10.0], [1.0], [1.0])
    with pytest.raises(InvalidParameterError, match="coupons"):
        fit_wear([one, one, one])
    with pytest.raises(InvalidParameterError, match="confidence"):
        fit_wear([one] * 5, confidence=1.0)
    with pytest.raises(InvalidParameterError, match="removed"):
        Coupon(0.0, [10.0], [1.0], [1.0])
    with pytest.raises(InvalidParameterError, match="force"):
        Coupon(1e-9, [-1.0], [1.0], [1.0])
    with pytest.raises(InvalidParameterError, match="duration"):
        Coupon(1e-9, [1.0, 2.0], [1.0, 1.0], [1.0])


def test_session_compensation_holds_the_depth(tmp_path: Path) -> None:
    wear = VolumeWear(0.4, 1e-6)  # fast wear, so that a short session shows it
    fit = fit_wear(synthetic_coupons(wear, KP, count=8, minutes=0.25, noise=0.01, seed=2))
    s = wear_session(wear, minutes=1.0, sample_rate=40.0, grid=2e-3, fit=fit)
    plain, same, fitted = (s.cases[k] for k in ("uncompensated", "compensated",
                                                "compensated, fitted"))  # fmt: skip
    assert s.t.size == 15
    assert plain.error[-1] < -0.2  # the sheet lost a good part of its efficiency
    assert same.mean_abs_error < 0.03
    assert fitted.mean_abs_error < 0.05
    # without compensation every pass after the first asks the same forces: the depth
    # follows the sheet's efficiency over the pass
    ratio = (1.0 + plain.error[1:]) / (1.0 + plain.error[1])
    eta_mid = np.sqrt(plain.efficiency[1:] * plain.efficiency[:-1])  # the pass's middle
    np.testing.assert_allclose(ratio, eta_mid / eta_mid[0], rtol=0.02)
    # the controller's estimate of the sheet it compensates is the sheet's own state
    np.testing.assert_allclose(same.estimated, same.efficiency, rtol=5e-3)
    png = plot_wear_session(s, tmp_path / "wear.png")
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize("floor", ["1.5", "-0.2", "nan"])
def test_the_session_script_refuses_a_bad_floor_as_a_usage_error(
    floor: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    script = Path(__file__).resolve().parents[2] / "scripts" / "wear_session.py"
    monkeypatch.setattr(sys, "argv", [str(script), "--floor", floor, "--duration", "1min"])
    with pytest.raises(SystemExit) as info:
        runpy.run_path(str(script), run_name="__main__")
    assert info.value.code == 2
    assert "wear.floor must be a number >= 0 and <= 1" in capsys.readouterr().err
