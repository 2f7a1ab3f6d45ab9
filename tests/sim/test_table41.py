"""Thesis Table 4.1 (simulation), reproduced by the built-in scenarios.

Thesis Table 4.1, simulation columns (force control / depth control RMS variation):
flat 0.268 / 0.187, unconstrained 0.434 / 0.0783, partial 0.397 / 0.0807, full 0.363 /
0.0788. The reading that reproduces them is the RMS of h / h_max - 1 of the centreline over
|x| <= A; eq. 4.1 as printed (about the mean) does not.
"""

from __future__ import annotations

import dataclasses

import pytest

from teleosand.files.scenario import TABLE_4_1, load_builtin
from teleosand.removal import ContactCase
from teleosand.sim import metrics as m
from teleosand.validation import EXPECTED_CASES, run_table_4_1

THESIS = {
    ("flat", "force"): 0.268,
    ("flat", "depth"): 0.187,
    ("unconstrained", "force"): 0.434,
    ("unconstrained", "depth"): 0.0783,
    ("partial", "force"): 0.397,
    ("partial", "depth"): 0.0807,
    ("full", "force"): 0.363,
    ("full", "depth"): 0.0788,
}


@pytest.fixture(scope="module")
def cells() -> dict[tuple[str, str], m.Variation]:
    """The eight cells on the full 2-D grid of the scenarios (0.25 mm, 1 ms)."""
    return {(c.part, c.strategy): c.centreline for c in run_table_4_1()}


def _centreline_rms(name: str, *overrides: str) -> float:
    s = load_builtin(name, list(overrides))
    r = s.run(centreline_only=True)
    return m.centreline_variation(r, m.region(r, "span")).rms


@pytest.mark.parametrize(("part", "strategy"), list(THESIS))
def test_table_4_1_within_3_percent(
    cells: dict[tuple[str, str], m.Variation], part: str, strategy: str
) -> None:
    assert cells[(part, strategy)].rms == pytest.approx(THESIS[(part, strategy)], rel=0.03)


def test_eq_4_1_as_printed_does_not_reproduce_the_table(
    cells: dict[tuple[str, str], m.Variation],
) -> None:
    misses = [abs(v.rms_eq41 / THESIS[k] - 1.0) for k, v in cells.items()]
    assert min(misses) > 0.05
    assert max(misses) > 0.5


def test_reference_numbers_in_the_scenarios_are_the_thesis() -> None:
    for part, strategy, name in TABLE_4_1:
        ref = load_builtin(name).reference
        assert ref is not None
        assert ref.rms == THESIS[(part, strategy)]


@pytest.mark.parametrize("part", ["flat", "unconstrained", "partial", "full"])
def test_depth_control_visits_the_cases_the_thesis_describes(part: str) -> None:
    # Sec. 4.2.1: unconstrained throughout; 4.3.1 and Fig. 4.17: unconstrained at low speed,
    # partially constrained faster; 4.4.1 and Fig. 4.24: all three cases.
    r = load_builtin(f"table41-{part}-depth").run(centreline_only=True)
    assert r.cases_visited == EXPECTED_CASES[part]
    if part == "full":
        assert ContactCase.FULLY_CONSTRAINED in r.cases_visited


@pytest.mark.parametrize(("part", "strategy", "name"), TABLE_4_1)
def test_refining_grid_and_time_step_changes_little(part: str, strategy: str, name: str) -> None:
    """Halving the grid spacing and the time step moves each number by <= 1 %."""
    base = _centreline_rms(name)
    fine = _centreline_rms(name, "grid=0.125mm", "trajectory.sample_rate=2kHz")
    assert fine == pytest.approx(base, rel=0.01)


@pytest.mark.slow
@pytest.mark.parametrize(("part", "strategy", "name"), TABLE_4_1)
def test_refining_the_full_grid_changes_little(part: str, strategy: str, name: str) -> None:
    """The same on the whole 2-D grid, with a quarter of the spacing and time step."""
    s = load_builtin(name)
    base = s.run()
    fine = dataclasses.replace(
        load_builtin(name, ["trajectory.sample_rate=4kHz"]), grid=0.0625e-3
    ).run()
    for r in (base, fine):
        assert r.depth.shape[0] > 1
    a = m.centreline_variation(base, m.region(base, "span")).rms
    b = m.centreline_variation(fine, m.region(fine, "span")).rms
    assert b == pytest.approx(a, rel=0.01)
    assert b == pytest.approx(THESIS[(part, strategy)], rel=0.03)
