"""The inverse where the depth is not monotonic in the force: split contact on saddles and
concave parts. The root the law returns is checked against an independent scan of
``depth_for_force`` over a fine grid of forces (the forward law, which has one answer)."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from teleosand.files.presets import load_preset
from teleosand.removal import depth_for_force, force_for_depth
from teleosand.removal.speed import PadRotationSpeed

PRESET = load_preset("thesis-flat")  # the 88 mm pad, R = 44 mm; 672 kPa, 9 mm
# The sweeps reach forces whose compression is at or just beyond the pad model's bound: the
# root choice is about the model's mathematics, so beyond-bound points are flagged, not refused
# (tests/removal/test_validity.py checks the bound).
LAW = {"sander": PRESET.sander, "preston": PRESET.preston, "beyond_model": "flag"}

# A saddle where depth(force) rises to 2.274 um at 18.0 N, falls to 2.067 um at 20.3 N and
# rises again (issue 11).
SADDLE = (5.392, -0.654, 1.340)  # k1, k2 (1/m), heading (rad)
SPEED = 0.2499  # m/s
GRID = np.linspace(1e-3, 30.0, 300_001)  # N, 0.1 mN steps
REL = 1e-9  # how far below the target the grid's depths must stay, relative


def grid_depths(k1: float, k2: float, heading: float, speed: float, forces: np.ndarray):
    return np.asarray(depth_for_force(forces, speed, k1, k2, heading, **LAW).depth)


def grid_crossings(depth: np.ndarray, target: float) -> list[int]:
    """Indices i where the grid's depth crosses ``target`` between i - 1 and i."""
    below = depth < target
    return [int(i) + 1 for i in np.flatnonzero(below[:-1] != below[1:])]


def assert_first_crossing(
    force: float, target: float, forces: np.ndarray, depth: np.ndarray
) -> None:
    """``force`` removes ``target`` and every grid force below it removes less."""
    k1, k2, heading = SADDLE
    back = depth_for_force(force, SPEED, k1, k2, heading, **LAW).depth
    assert back == pytest.approx(target, rel=1e-10)
    assert np.all(depth[forces < force] < target * (1 + REL))
    first = grid_crossings(depth, target)[0]
    assert forces[first - 1] <= force <= forces[first]


EXPECTED = {2.0e-6: 1, 2.088e-6: 3, 2.2e-6: 3, 2.3e-6: 1}  # target depth m: forces that give it


def test_example_saddle_smallest_force_is_the_first_crossing() -> None:
    k1, k2, heading = SADDLE
    depth = grid_depths(k1, k2, heading, SPEED, GRID)
    dips = np.flatnonzero(np.diff(depth) < 0.0)
    assert dips.size  # the example is non-monotonic
    print()
    print(f"depth max {depth[dips[0]] * 1e6:.4f} um at {GRID[dips[0]]:.3f} N, ", end="")
    print(f"min after it {depth[dips[-1] + 1] * 1e6:.4f} um at {GRID[dips[-1] + 1]:.3f} N")
    for target, n in EXPECTED.items():
        r = force_for_depth(target, SPEED, k1, k2, heading, **LAW)
        cross = grid_crossings(depth, target)
        below = depth[r.force > GRID]
        print(
            f"target {target * 1e6:.3f} um: force {r.force:.6f} N, solutions {r.solutions}; "
            f"grid crossings at {', '.join(f'{GRID[i]:.4f}' for i in cross)} N; "
            f"grid depths below it stay {(target - below.max()) * 1e12:.2f} pm or more under"
        )
        assert r.solutions == n == len(cross)
        assert_first_crossing(float(r.force), target, GRID, depth)


def test_example_saddle_as_arrays() -> None:
    """The batch path returns the same first roots and counts as the scalar one."""
    k1, k2, heading = SADDLE
    targets = np.array(list(EXPECTED))
    batch = force_for_depth(targets, SPEED, k1, k2, heading, **LAW)
    for i, target in enumerate(targets):
        one = force_for_depth(float(target), SPEED, k1, k2, heading, **LAW)
        assert batch.force[i] == one.force
        assert batch.solutions[i] == one.solutions
    assert list(batch.solutions) == list(EXPECTED.values())


def test_forward_law_counts_the_forces_of_its_depth() -> None:
    k1, k2, heading = SADDLE
    assert depth_for_force(19.0, SPEED, k1, k2, heading, **LAW).solutions == 3
    assert depth_for_force(5.0, SPEED, k1, k2, heading, **LAW).solutions == 1
    assert depth_for_force(12.0, SPEED, 2.0, 1.33, **LAW).solutions == 1


def _random_part(kind: str, rng: np.random.Generator) -> tuple[float, float, float]:
    a, b = sorted(rng.uniform(0.0, 20.0, 2))
    k1, k2 = (-a, -b) if kind == "concave" else (rng.uniform(0.0, 20.0), -rng.uniform(0.0, 20.0))
    return float(k1), float(k2), float(rng.uniform(0.0, 2.0 * math.pi))


@pytest.mark.parametrize("kind", ["saddle", "concave"])
def test_root_choice_on_random_non_monotonic_parts(kind: str) -> None:
    """Random parts until several non-monotonic ones are found; on each, targets inside the
    multivalued range get the grid's first crossing, and the law counts every crossing."""
    rng = np.random.default_rng(20261215)
    forces = np.linspace(0.1, 80.0, 8001)
    speed = 0.1
    found = 0
    for _ in range(1500):
        k1, k2, heading = _random_part(kind, rng)
        depth = grid_depths(k1, k2, heading, speed, forces)
        falls = np.flatnonzero(np.diff(depth) < -1e-6 * depth[1:])
        if falls.size == 0:
            continue
        found += 1
        top = falls[0]
        bottom = top + int(np.argmin(depth[top:]))
        for frac in (0.2, 0.5, 0.9):
            target = float(depth[bottom] + frac * (depth[top] - depth[bottom]))
            r = force_for_depth(target, speed, k1, k2, heading, **LAW)
            cross = grid_crossings(depth, target)
            assert len(cross) >= 2, (k1, k2, heading, target)
            assert r.solutions >= len(cross), (k1, k2, heading, target)
            back = depth_for_force(r.force, speed, k1, k2, heading, **LAW).depth
            assert back == pytest.approx(target, rel=1e-9)
            assert np.all(depth[forces < r.force] < target * (1 + REL)), (k1, k2, heading)
            assert forces[cross[0] - 1] <= r.force <= forces[cross[0]], (k1, k2, heading)
        if found == 6:
            break
    assert found == 6, f"only {found} non-monotonic {kind} parts in 1500"


@pytest.mark.slow
def test_sweep_script_finds_no_wrong_root(monkeypatch: pytest.MonkeyPatch) -> None:
    """scripts/law_monotonicity.py on 200 parts per kind: no wrong root, no missed root, and
    non-monotonic cases only on saddles and concave parts."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parents[2] / "scripts" / "law_monotonicity.py"
    spec = importlib.util.spec_from_file_location("law_monotonicity", path)
    assert spec is not None
    assert spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "law_monotonicity", mod)  # its dataclass looks itself up
    spec.loader.exec_module(mod)
    rows = {r.kind: r for r in mod.sweep(200, 3)}
    assert rows["convex"].non_monotonic == rows["cylinder"].non_monotonic == 0
    assert rows["saddle"].non_monotonic > 0
    assert rows["concave"].non_monotonic > 0
    for r in rows.values():
        assert r.root_checks_failed == 0
        assert r.roots_missed == 0


def test_pad_rotation_speed_model_also_returns_the_first_crossing() -> None:
    """The speed model that varies over the pad is solved in Python by the same scan."""
    k1, k2, heading = SADDLE
    law = {**LAW, "speed_model": PadRotationSpeed(5.0)}
    peak = np.asarray(depth_for_force(18.0, SPEED, k1, k2, heading, **law).depth).item()
    target = 0.995 * peak
    r = force_for_depth(target, SPEED, k1, k2, heading, **law)
    force = np.asarray(r.force).item()
    assert np.asarray(r.solutions).item() == 3
    assert 15.0 < force < 18.0
    back = np.asarray(depth_for_force(force, SPEED, k1, k2, heading, **law).depth)
    assert back.item() == pytest.approx(target, rel=1e-9)
    below = np.linspace(0.5, force, 40)[:-1]
    assert np.all(np.asarray(depth_for_force(below, SPEED, k1, k2, heading, **law).depth) < target)
