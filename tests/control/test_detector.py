"""Stationary-sander detection (thesis sec. 5.2) on a synthetic operator recording."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleosand.control import (
    PROFILES,
    StationaryDetector,
    StationaryFilter,
    fit_stationary_detector,
    load_default_detector,
)
from teleosand.control.recording import OperatorRecording, synthetic_operator_recording
from teleosand.errors import InvalidParameterError


def filtered(detector: StationaryDetector, rec: OperatorRecording) -> np.ndarray:
    f = StationaryFilter(0.05)
    p = detector.probabilities(rec.speed)
    return np.array([f.update(float(t), float(q)) for t, q in zip(rec.t, p, strict=True)])


@pytest.fixture(scope="module")
def recording() -> OperatorRecording:
    # A different seed from the default detector's fit (seed 0): held-out data.
    return synthetic_operator_recording(120.0, seed=7)


def test_closed_form_posterior_equals_sklearn() -> None:
    from sklearn.mixture import GaussianMixture

    rec = synthetic_operator_recording(30.0, seed=3)
    speeds = rec.speed[::10]
    d = fit_stationary_detector(speeds, seed=0)
    gm = GaussianMixture(2)
    gm.weights_ = np.array(d.weights)
    gm.means_ = np.array(d.means)[:, None]
    gm.covariances_ = (np.array(d.stds) ** 2)[:, None, None]
    gm.precisions_cholesky_ = 1.0 / np.array(d.stds)[:, None, None]
    v = np.linspace(0.0, 0.05, 201)
    want = gm.predict_proba(v[:, None])[:, d.stationary_component]
    got = np.array([d.probability(float(x)) for x in v])
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(d.probabilities(v), got, rtol=1e-12, atol=1e-15)


def test_fit_is_symmetric_about_zero_like_the_thesis() -> None:
    d = load_default_detector()
    assert max(abs(m) for m in d.means) < 1e-9  # both components centred on zero (Fig. 5.2)
    s = d.stationary_component
    assert d.stds[s] < 0.05 * d.stds[1 - s]


def test_precision_and_recall_on_held_out_recording(recording: OperatorRecording) -> None:
    detected = filtered(load_default_detector(), recording) > 0.5
    truth = recording.stationary
    tp = int(np.sum(detected & truth))
    precision = tp / int(np.sum(detected))
    recall = tp / int(np.sum(truth))
    assert precision > 0.95
    assert recall > 0.95


def test_every_pause_is_detected(recording: OperatorRecording) -> None:
    detected = filtered(load_default_detector(), recording) > 0.5
    truth = recording.stationary.astype(np.int8)
    starts = np.flatnonzero(np.diff(truth) == 1) + 1
    stops = np.flatnonzero(np.diff(truth) == -1) + 1
    assert starts.size >= 5
    for a, b in zip(starts, stops, strict=False):
        assert detected[a:b].mean() > 0.8


@pytest.mark.parametrize("profile", ["ch5", "ch6"])
def test_reversals_do_not_trigger(profile: str) -> None:
    """Sec. 5.2: the 0.05 s filter keeps the speed's pass through zero from counting."""
    rec = synthetic_operator_recording(120.0, seed=11, profile=PROFILES[profile])
    y = filtered(load_default_detector(), rec)
    assert rec.reversal.sum() > 1000
    assert float(y[rec.reversal].max()) < 0.5


def test_reversal_immunity_needs_enough_deceleration() -> None:
    """A reversal keeps |v| below the crossover speed for 2 v_c / a; the filter ignores it
    while that is shorter than tau ln 2, so below about 0.19 m/s^2 it can trigger (ch. 7's
    0.12 m/s^2 does: a documented limit of the thesis's method)."""
    d = load_default_detector()
    vc = d.crossover_speed()
    assert 1e-3 < vc < 5e-3
    for a, triggers in ((0.5, False), (0.25, False), (0.08, True)):
        t = np.arange(-0.5, 0.5, 1e-3)
        v = np.abs(a * t)
        f = StationaryFilter(0.05)
        peak = max(
            f.update(float(tt), d.probability(float(vv))) for tt, vv in zip(t, v, strict=True)
        )
        assert (peak > 0.5) is triggers, (a, peak)


def test_filter_time_constant() -> None:
    f = StationaryFilter(0.05)
    f.update(0.0, 1.0)
    for k in range(1, 51):
        y = f.update(k * 1e-3, 1.0)
    assert y == pytest.approx(1.0 - math.exp(-1.0), rel=1e-12)
    # the rate does not matter: one step of 50 ms gives the same
    g = StationaryFilter(0.05)
    g.update(0.0, 1.0)
    assert g.update(0.05, 1.0) == pytest.approx(y, rel=1e-12)


def test_json_round_trip_and_errors() -> None:
    d = load_default_detector()
    again = StationaryDetector.from_json(d.to_json())
    assert again == d
    for bad in ("not json", '{"format": "x"}', '{"format": "teleosand-stationary-detector"}'):
        with pytest.raises(InvalidParameterError):
            StationaryDetector.from_json(bad)
    with pytest.raises(InvalidParameterError):
        StationaryDetector((0.5, 0.5), (0.0, 0.0), (0.0, 1.0))


def test_posterior_is_finite_far_out() -> None:
    d = load_default_detector()
    for v in (0.0, 1e-9, 1.0, 1e3, 1e300):
        p = d.probability(v)
        assert 0.0 <= p <= 1.0
