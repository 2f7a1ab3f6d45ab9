"""The thesis's partially constrained width against the exact width, in simulation.

The thesis's width min(2R, sqrt(d) w_s) is exact when travelling along a principal
direction, so on the variable-curvature part (travel along k1) the two must agree; at 45
degrees to the principal axes it is too wide, and depth control then removes more than it
promises, the more so the more elongated the contact ellipse.
"""

from __future__ import annotations

import numpy as np

from teleosand.files.scenario import load_builtin
from teleosand.sim import SimulationResult
from teleosand.sim import metrics as m
from teleosand.validation import promised_depth


def _run(name: str, width: str) -> tuple[SimulationResult, float]:
    s = load_builtin(name, [f"strategy.width={width}"])
    target = promised_depth(s)
    assert target is not None
    return s.run(), target


def _mean_depth_bias(r: SimulationResult, target: float) -> float:
    where = m.region(r, "span-less-radius")
    inside = (r.x >= where.x_min) & (r.x <= where.x_max)
    w = m.trapezoid_weights(r.x[inside])
    return float(np.dot(w, r.mean_depth_profile()[inside]) / w.sum()) / target - 1.0


def test_widths_agree_when_travelling_along_a_principal_direction() -> None:
    exact, _ = _run("variable-curvature-depth", "exact")
    thesis, _ = _run("variable-curvature-depth", "thesis")
    np.testing.assert_allclose(thesis.force, exact.force, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(thesis.depth, exact.depth, rtol=1e-8, atol=1e-18)


def test_thesis_width_over_removes_at_45_degrees_on_an_elongated_part() -> None:
    exact, target = _run("elongated-45deg-depth", "exact")
    thesis, _ = _run("elongated-45deg-depth", "thesis")
    assert abs(_mean_depth_bias(exact, target)) < 0.01
    assert _mean_depth_bias(thesis, target) > 0.03  # DESIGN.md: too wide by up to 16 %
    assert thesis.force.max() > exact.force.max()


def test_on_the_table_parts_turned_45_degrees_the_difference_is_small() -> None:
    # k1 / k2 = 1.55: the thesis's width is at most ~0.5 % too wide (DESIGN.md).
    exact, target = _run("partial-45deg-depth", "exact")
    thesis, _ = _run("partial-45deg-depth", "thesis")
    diff = _mean_depth_bias(thesis, target) - _mean_depth_bias(exact, target)
    assert 0.0 < diff < 0.005
