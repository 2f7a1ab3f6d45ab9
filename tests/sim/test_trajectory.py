"""Trajectories: sinusoids, trapezoidal operator strokes and recorded paths."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from teleosand.errors import FieldError, InvalidParameterError
from teleosand.sim import Recorded, Sinusoid, TrapezoidalMotion


def test_sinusoid_is_whole_periods_at_the_sample_rate() -> None:
    s = Sinusoid(0.104, 4.0, 2, 1000.0).samples()
    assert s.t.size == 8001
    assert s.t[1] == pytest.approx(1e-3)
    assert s.x[-1] == pytest.approx(s.x[0], abs=1e-15)
    assert float(np.abs(s.x).max()) == pytest.approx(0.104)
    assert np.all(s.y == 0.0)
    # Velocity is the derivative of position.
    np.testing.assert_allclose(np.gradient(s.x, s.t)[1:-1], s.vx[1:-1], atol=1e-6)


def test_trapezoidal_weights_sum_to_the_duration() -> None:
    s = Sinusoid(0.085, 4.0, 1, 250.0).samples()
    w = s.weights()
    assert w.sum() == pytest.approx(4.0)
    assert w[0] == pytest.approx(0.5 * w[1])


def test_sinusoid_along_a_direction() -> None:
    s = Sinusoid(0.05, 2.0, 1, 100.0, centre_x=0.01, direction=math.radians(90)).samples()
    assert np.all(s.x == 0.01)
    assert float(s.y.max()) == pytest.approx(0.05)


def test_trapezoid_reaches_the_operator_limits() -> None:
    # Thesis sec. 6.1: 0.126 m/s, 0.252 m/s^2, unlimited deceleration at the end.
    m = TrapezoidalMotion((-0.085, 0.0), (0.085, 0.0), 0.126, 0.252, math.inf, 2, 0.5, 1000.0)
    s = m.samples()
    assert float(s.speed.max()) == pytest.approx(0.126)
    accel = np.diff(s.vx) / np.diff(s.t)
    ramping = np.abs(accel) < 1.0  # the instant stop is a jump, not a ramp
    assert float(np.abs(accel[ramping]).max()) == pytest.approx(0.252, rel=1e-6)
    assert s.x[0] == pytest.approx(-0.085)
    assert float(s.x.max()) == pytest.approx(0.085)
    assert s.x[-1] == pytest.approx(-0.085)  # the second stroke comes back
    assert s.duration == pytest.approx(2 * m.stroke_time + 0.5)
    assert m.passes == 2


def test_short_trapezoid_is_a_triangle() -> None:
    m = TrapezoidalMotion((0.0, 0.0), (0.01, 0.0), 0.126, 0.252, None, 1, 0.0, 10000.0)
    s = m.samples()
    peak = math.sqrt(0.252 * 0.01)  # half the distance up, half down, at 0.252 m/s^2
    assert float(s.speed.max()) == pytest.approx(peak, rel=1e-3)
    assert s.x[-1] == pytest.approx(0.01)
    assert s.speed[-1] == pytest.approx(0.0, abs=1e-12)


def test_recorded_from_csv_with_units(tmp_path: Path) -> None:
    f = tmp_path / "path.csv"
    f.write_text("t,x,y,extra\n0,0,0,a\n500,10,0,b\n1000,20,5,c\n")
    r = Recorded.from_csv_text(f.read_text(), str(f), time_scale=1e-3, length_scale=1e-3)
    s = r.samples()
    np.testing.assert_allclose(s.t, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(s.x, [0.0, 0.01, 0.02])
    np.testing.assert_allclose(s.vx, [0.02, 0.02, 0.02])


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("t,x\n0,0\n", "header"),
        ("t,x,y\n0,0,0\n1,nan,0\n", ":3 x = 'nan'"),
        ("t,x,y\n0,0,0\n1,abc,0\n", ":3 x = 'abc'"),
        ("t,x,y\n0,0,0\n1,0,inf\n", ":3 y = 'inf'"),
    ],
)
def test_bad_csv_names_file_line_and_column(tmp_path: Path, text: str, fragment: str) -> None:
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(FieldError) as info:
        Recorded.from_csv_text(f.read_text(), str(f))
    assert info.value.name == "trajectory.file"
    assert fragment in str(info.value)


def test_nan_samples_and_time_going_back_are_rejected() -> None:
    with pytest.raises(InvalidParameterError) as info:
        Recorded([0.0, 1.0, 2.0], [0.0, math.nan, 0.0], [0.0, 0.0, 0.0])
    assert info.value.name == "trajectory.x[1]"
    with pytest.raises(FieldError) as info2:
        Recorded([0.0, 1.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]).samples()
    assert info2.value.name == "trajectory.t[2]"


def test_bad_sinusoid_parameters_name_the_field() -> None:
    with pytest.raises(FieldError, match=r"trajectory\.periods"):
        Sinusoid(0.1, 4.0, 0, 1000.0)
    with pytest.raises(InvalidParameterError, match=r"trajectory\.sample_rate"):
        Sinusoid(0.1, 4.0, 1, -1.0)
