"""The dwell-time plan checked against the simulator run as one path, and NNLS against a
bounded quasi-Newton search of the same objective."""

from __future__ import annotations

import itertools
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import lsq_linear, minimize

from teleosand.errors import FieldError, InvalidParameterError, ModelValidityError
from teleosand.parts import ExcessMap, FlatPart, Part, VariableCurvaturePart
from teleosand.removal import Preston, Sander
from teleosand.study.dwell import (
    DwellPlan,
    footprints,
    plan_dwell,
    plot_dwell,
    raster,
    simulate_plan,
)

KP = Preston(1.362e-9)


def _domes(
    x: np.ndarray, y: np.ndarray, domes: list[tuple[float, float, float, float]]
) -> np.ndarray:
    X, Y = np.meshgrid(x, y)
    return sum(h * np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / (2 * s**2)) for cx, cy, s, h in domes)


def _excess(hole: bool = False) -> ExcessMap:
    x, y = np.arange(-60, 61) * 1e-3, np.arange(-20, 21) * 1e-3
    h = _domes(x, y, [(-0.02, 0.0, 0.02, 20e-6), (0.03, 0.005, 0.015, 12e-6)])
    if hole:
        h[18:22, 58:62] = np.nan
    return ExcessMap(x, y, h, source="two domes")


def _plan(part: Part, pad: Sander, **kw: float | None) -> DwellPlan:
    return plan_dwell(part, _excess(), sander=pad, preston=KP, force=10.0, spacing=0.01,
                      row_step=0.01, **kw)  # fmt: skip


def _effective_times(plan: DwellPlan) -> np.ndarray:
    """Each visited dwell plus half of the travel on either side (trapezoidal weights)."""
    p = plan.visited
    legs = [np.hypot(*(b - a)) / plan.max_speed for a, b in itertools.pairwise(p)]
    t = plan.times[plan.times > 0].copy()
    for k, leg in enumerate(legs):
        t[k] += 0.5 * leg
        t[k + 1] += 0.5 * leg
    return t


@pytest.mark.parametrize(
    "part", [FlatPart(0.25, 0.1), VariableCurvaturePart(0.25, 0.1)], ids=["flat", "variable"]
)
def test_simulated_path_removes_the_planned_depth(part: Part, curved_pad: Sander) -> None:
    plan = _plan(part, curved_pad)
    lifted = simulate_plan(part, plan, sander=curved_pad, preston=KP)
    # the pad is down 1 us on either side of each dwell: a relative 1e-6 / dwell
    assert np.abs(lifted - plan.removal).max() <= 1e-4 * plan.removal.max()
    pressing = simulate_plan(part, plan, sander=curved_pad, preston=KP, lifted=False)
    a = footprints(part, plan.excess, plan.visited, sander=curved_pad, preston=KP, force=10.0)
    expected = (a @ _effective_times(plan)).reshape(plan.excess.shape)
    assert np.abs(pressing - expected).max() <= 1e-9 * expected.max()
    assert (pressing - lifted).min() > -1e-12


def test_footprint_volume_is_prestons_volume_rate(curved_pad: Sander) -> None:
    # sum of depth x cell area per second = k_p F v (the pressure integrates to the force)
    part = VariableCurvaturePart(0.25, 0.1)
    e = _excess()
    a = footprints(part, e, np.array([[-0.02, 0.0], [0.02, 0.0]]), sander=curved_pad,
                   preston=KP, force=10.0)  # fmt: skip
    dx, dy = e.spacing
    rate = KP.coefficient * 10.0 * curved_pad.orbit_speed
    # to the quadrature of the contact's edge on the 1 mm grid
    assert a.sum(axis=0) * dx * dy == pytest.approx([rate, rate], rel=5e-3)
    # the curvature changes along x: the two footprints differ in shape
    assert a[:, 0].max() != pytest.approx(a[:, 1].max(), rel=1e-3)


def test_nnls_matches_a_bounded_search_on_a_tiny_problem(curved_pad: Sander) -> None:
    # curved and off-centre, so that no two footprints coincide on the map
    part = VariableCurvaturePart(0.2, 0.1)
    x, y = np.arange(-40, 41, 4) * 1e-3, np.arange(-20, 21, 4) * 1e-3
    e = ExcessMap(x, y, _domes(x, y, [(0.005, 0.004, 0.015, 10e-6)]))
    plan = plan_dwell(part, e, sander=curved_pad, preston=KP, force=8.0, spacing=0.02,
                      row_step=0.02)  # fmt: skip
    a = footprints(part, e, plan.positions, sander=curved_pad, preston=KP, force=8.0)
    b = e.thickness.ravel()
    scale = 1e6  # um, for a well-conditioned search

    def objective(t: np.ndarray) -> tuple[float, np.ndarray]:
        r = a @ t * scale - b * scale
        return float(r @ r), 2.0 * scale * (a.T @ r)

    found = minimize(
        objective,
        np.full(plan.times.size, 0.1),
        jac=True,
        method="L-BFGS-B",
        bounds=[(0.0, None)] * plan.times.size,
        options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 20000},
    )
    assert plan.times.size >= 6
    # no position is given a dwell deeper than the filler (a round-off column would get 1e12 s)
    assert (plan.times * a.max(axis=0)).max() < 2.0 * b.max()
    ours, grad = objective(plan.times)
    assert ours <= found.fun * (1 + 1e-6)
    # the quasi-Newton search stops a little short on this ill-conditioned problem
    assert ours == pytest.approx(found.fun, rel=2e-3)
    bvls = lsq_linear(a * scale, b * scale, bounds=(0.0, np.inf), method="bvls", tol=1e-14)
    assert ours == pytest.approx(2.0 * bvls.cost, rel=1e-9)
    # optimality (KKT) of the nnls times: no descent along any bound-respecting direction
    g = grad / np.abs(grad).max()
    assert (g[plan.times == 0] > -1e-6).all()
    assert np.abs(g[plan.times > 0]).max() < 1e-6


def test_penalty_trades_residual_for_less_over_sanding(curved_pad: Sander) -> None:
    part = FlatPart(0.25, 0.1)
    plain, penalised = _plan(part, curved_pad), _plan(part, curved_pad, penalty=100.0)
    assert plain.over_sanded.any()
    assert penalised.over_sanded_area < 0.5 * plain.over_sanded_area
    assert penalised.max_over_sanding < plain.max_over_sanding
    assert penalised.residual_rms >= plain.residual_rms  # nnls minimises the plain residual


def test_report_from_its_parts(curved_pad: Sander) -> None:
    plan = _plan(FlatPart(0.25, 0.1), curved_pad)
    p = plan.visited
    path = sum(float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(p))
    assert plan.total_time == pytest.approx(plan.times.sum() + path / 0.3)
    cells = [
        (h, r)
        for h, r in zip(plan.excess.thickness.ravel(), plan.removal.ravel(), strict=True)
        if h > 0
    ]
    assert plan.residual_rms == pytest.approx(np.sqrt(np.mean([(h - r) ** 2 for h, r in cells])))
    over = [r - h for h, r in zip(plan.excess.thickness.ravel(), plan.removal.ravel(), strict=True)]
    assert plan.max_over_sanding == pytest.approx(max(over))
    assert plan.over_sanded_area == pytest.approx(1e-6 * sum(o > 2e-6 for o in over))
    assert plan.residual_rms < 0.2 * 20e-6


def test_raster_keeps_the_pad_on_the_part(curved_pad: Sander) -> None:
    part = FlatPart(0.15, 0.07)
    pos = raster(part, _excess(), curved_pad.pad_radius, 0.01, 0.01)
    assert part.contains(pos[:, 0], pos[:, 1], margin=curved_pad.pad_radius).all()
    assert np.abs(np.diff(pos[:, 1])).max() == pytest.approx(0.01)


def test_unknown_cells_are_left_out(curved_pad: Sander) -> None:
    e = _excess(hole=True)
    plan = plan_dwell(FlatPart(0.25, 0.1), e, sander=curved_pad, preston=KP, force=10.0,
                      spacing=0.01, row_step=0.01)  # fmt: skip
    assert np.isnan(plan.residual[~e.known]).all()
    assert np.isfinite(plan.residual_rms)
    assert np.isfinite(plan.max_over_sanding)


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"force": 70.0}, "force"),
        ({"penalty": 1.0}, "penalty"),
        ({"max_speed": 0.0}, "max_speed"),
        ({"tolerance": -1e-6}, "tolerance"),
    ],
)
def test_refuses_bad_settings(kw: dict[str, float], name: str, curved_pad: Sander) -> None:
    args: dict[str, float] = {"force": 10.0, "spacing": 0.01, "row_step": 0.01} | kw
    with pytest.raises(InvalidParameterError, match=name):
        plan_dwell(FlatPart(0.25, 0.1), _excess(), sander=curved_pad, preston=KP, **args)


def test_refuses_a_map_without_filler(curved_pad: Sander) -> None:
    e = ExcessMap([0.0, 0.001], [0.0, 0.001], np.zeros((2, 2)))
    with pytest.raises(InvalidParameterError, match="excess > 0"):
        raster(FlatPart(0.25, 0.1), e, curved_pad.pad_radius, 0.01, 0.01)


def test_figure(tmp_path: object, curved_pad: Sander) -> None:
    from pathlib import Path

    png = plot_dwell(_plan(FlatPart(0.25, 0.1), curved_pad), Path(str(tmp_path)) / "d.png")
    assert png.stat().st_size > 10_000


def test_twice_the_excess_takes_twice_the_time(curved_pad: Sander) -> None:
    # the residual is homogeneous in (e, t): the least-squares dwell scales with the excess
    part, e = FlatPart(0.25, 0.1), _excess()
    double = ExcessMap(e.x, e.y, 2.0 * e.thickness)
    one = plan_dwell(part, e, sander=curved_pad, preston=KP, force=10.0, spacing=0.01,
                     row_step=0.01)  # fmt: skip
    two = plan_dwell(part, double, sander=curved_pad, preston=KP, force=10.0, spacing=0.01,
                     row_step=0.01)  # fmt: skip
    assert two.times == pytest.approx(2.0 * one.times, rel=1e-6, abs=1e-9)
    assert two.residual_rms == pytest.approx(2.0 * one.residual_rms, rel=1e-6)


def test_a_force_beyond_the_pad_model_is_refused(curved_pad: Sander) -> None:
    with pytest.raises(ModelValidityError):
        plan_dwell(FlatPart(0.25, 0.1), _excess(), sander=curved_pad, preston=KP, force=5000.0,
                   spacing=0.01, row_step=0.01, max_force=1e4)  # fmt: skip


def test_imports_without_the_plotting_extra() -> None:
    code = "import sys, teleosand.study.dwell; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_refuses_filler_the_pad_cannot_reach(curved_pad: Sander) -> None:
    # a map beside the 100 mm wide part: no position within a pad's radius keeps it on
    x, y = np.arange(-20, 21) * 1e-3, np.arange(80, 90) * 1e-3
    e = ExcessMap(x, y, np.full((y.size, x.size), 5e-6))
    with pytest.raises(InvalidParameterError, match="cannot reach"):
        raster(FlatPart(0.25, 0.1), e, curved_pad.pad_radius, 0.01, 0.01)


def test_plan_refuses_negative_times() -> None:
    e = _excess()
    with pytest.raises(FieldError, match="times"):
        DwellPlan(np.zeros((1, 2)), np.array([-1.0]), np.zeros(e.shape), e, 10.0, 0.3, 0.0, "nnls")
