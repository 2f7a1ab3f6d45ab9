"""Sandpaper wear: the closed-form step against an ODE solver, and the models' checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from teleosand.errors import InvalidParameterError, ParameterOutOfRangeError
from teleosand.removal import TimeWear, VolumeWear, efficiency, paper_history


def _ode_volume(model: VolumeWear, rates: np.ndarray, dts: np.ndarray, v0: float) -> np.ndarray:
    """dV/dt = eta(V) r_k over each step, by solve_ivp (tight tolerances), step after step."""
    v = v0
    out = []
    for r, dt in zip(rates, dts, strict=True):

        def rhs(_t: float, y: np.ndarray, r: float = float(r)) -> np.ndarray:
            a = model.floor
            return np.array([(a + (1.0 - a) * np.exp(-y[0] / model.volume_scale)) * r])

        sol = solve_ivp(rhs, (0.0, dt), [v], method="DOP853", rtol=1e-12, atol=1e-22)
        v = float(sol.y[0, -1])
        out.append(v)
    return np.array(out)


@pytest.mark.parametrize("floor", [0.0, 0.05, 0.4, 0.999, 1.0])
def test_volume_step_matches_solve_ivp(floor: float) -> None:
    rng = np.random.default_rng(3)
    model = VolumeWear(floor, 20e-9)
    dts = rng.uniform(0.1, 5.0, 12)
    rates = rng.uniform(0.0, 20e-9, 12)  # up to 20 mm^3/s: steps of many volume scales
    rates[4] = 0.0
    h = paper_history(model, rates * dts, dts, used=3e-9)
    expected = _ode_volume(model, rates, dts, 3e-9)
    np.testing.assert_allclose(h.used, expected, rtol=1e-9)
    # the mean efficiency is what turns each step's fresh volume into the volume removed
    gained = np.diff(np.concatenate([[3e-9], expected]))
    moving = rates > 0.0
    np.testing.assert_allclose(h.efficiency[moving], gained[moving] / (rates * dts)[moving],
                               rtol=1e-8)  # fmt: skip
    assert h.efficiency[4] == pytest.approx(efficiency(model, float(h.used[3])), rel=1e-15)
    assert h.removed == pytest.approx(expected[-1] - 3e-9, rel=1e-9)


def test_time_model_mean_efficiency_matches_quadrature() -> None:
    model = TimeWear(0.3, 40.0)
    dts = np.array([5.0, 10.0, 3.0, 60.0])
    fresh = np.array([1e-9, 0.0, 2e-9, 1e-9])
    h = paper_history(model, fresh, dts, used=7.0)
    np.testing.assert_allclose(h.used, [12.0, 12.0, 15.0, 75.0])
    t0 = 7.0
    for k in range(4):
        if fresh[k] == 0.0:  # out of contact: no ageing, the efficiency of the moment
            assert h.efficiency[k] == pytest.approx(efficiency(model, t0))
            continue
        ts = np.linspace(t0, t0 + dts[k], 20001)
        eta = 0.3 + 0.7 * np.exp(-ts / 40.0)
        mean = float(np.sum(0.5 * (eta[1:] + eta[:-1]) * np.diff(ts))) / dts[k]
        assert h.efficiency[k] == pytest.approx(mean, rel=1e-8)
        t0 += dts[k]


def test_one_long_step_equals_many_short_ones() -> None:
    model = VolumeWear(0.25, 5e-9)
    one = paper_history(model, [40e-9], [10.0])
    many = paper_history(model, np.full(1000, 40e-12), np.full(1000, 0.01))
    assert many.end == pytest.approx(one.end, rel=1e-12)


def test_no_overflow_on_a_long_worn_history() -> None:
    model = VolumeWear(0.0, 1e-12)
    h = paper_history(model, np.full(5, 1e-6), np.ones(5), used=1e-6)  # 10^6 volume scales
    assert np.isfinite(h.used).all()
    assert np.isfinite(h.efficiency).all()
    assert (h.efficiency >= 0.0).all()
    # a floor of 1 is no wear: the sheet removes what a fresh one would
    assert paper_history(VolumeWear(1.0, 1e-9), [2e-9], [1.0]).end == pytest.approx(2e-9)


def test_efficiency_decays_to_its_floor() -> None:
    model = VolumeWear(0.4, 20e-9)
    used = np.linspace(0.0, 400e-9, 50)
    eta = np.array([efficiency(model, u) for u in used])
    assert eta[0] == 1.0
    assert (np.diff(eta) < 0.0).all()
    assert eta[-1] == pytest.approx(0.4, abs=1e-8)


@pytest.mark.parametrize(
    "make",
    [
        lambda: VolumeWear(-0.1, 1e-9),
        lambda: VolumeWear(1.1, 1e-9),
        lambda: VolumeWear(0.5, 0.0),
        lambda: VolumeWear(math.nan, 1e-9),
        lambda: TimeWear(0.5, -1.0),
    ],
)
def test_models_refuse_bad_parameters(make: object) -> None:
    with pytest.raises(InvalidParameterError, match="wear"):
        make()  # type: ignore[operator]


@pytest.mark.parametrize("floor", [-0.1, 1.1, math.nan, math.inf, "0.4"])
def test_a_bad_floor_is_told_the_whole_range(floor: object) -> None:
    for model in (VolumeWear, TimeWear):
        with pytest.raises(InvalidParameterError) as info:
            model(floor, 1.0)  # type: ignore[arg-type]
        assert str(info.value).endswith(
            "wear.floor must be a number >= 0 and <= 1 (the worn sheet's share of a fresh "
            "one's removal)"
        )


def test_history_refuses_bad_steps() -> None:
    model = VolumeWear(0.5, 1e-9)
    with pytest.raises(ParameterOutOfRangeError, match="fresh_volume"):
        paper_history(model, [-1e-9], [1.0])
    with pytest.raises(InvalidParameterError, match="duration"):
        paper_history(model, [1e-9, 1e-9], [1.0])
    with pytest.raises(ParameterOutOfRangeError, match="paper_used"):
        paper_history(model, [1e-9], [1.0], used=-1.0)
    with pytest.raises(InvalidParameterError, match="wear"):
        efficiency("worn", 0.0)  # type: ignore[arg-type]
