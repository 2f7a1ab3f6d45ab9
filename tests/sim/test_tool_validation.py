"""The scenarios like thesis Table 4.1 for the other tools: what physics requires of them.

No published numbers exist for these tools, so the checks are what must hold whatever the
numbers: depth control evens the removal out where constant force does not, it removes the
depth it promises on average across the part, and a belt removes by its own speed, faster
with the travel than against it.
"""

from __future__ import annotations

import numpy as np
import pytest

from teleosand.files.scenario import load_builtin
from teleosand.removal import RectangularPad
from teleosand.sim import ConstantForce, Recorded, simulate
from teleosand.validation import ToolCell, run_tools, tools_table_text


@pytest.fixture(scope="module")
def cells() -> list[ToolCell]:
    return run_tools(grid=1e-3)


def test_every_tool_and_part_is_run_with_both_strategies(cells: list[ToolCell]) -> None:
    assert {(c.tool, c.part) for c in cells} == {
        (t, p) for t in ("palm", "rotary", "belt") for p in ("flat", "convex", "gentle", "cylinder")
    }
    text = tools_table_text(cells)
    assert "belt-75: belt 5 m/s, 150 x 75 mm pad at 0 deg" in text


def test_the_table_says_what_its_rows_and_columns_are(cells: list[ToolCell]) -> None:
    """A reader of the table alone learns each part, each tool's amplitude A, the force
    constant force ran at and what the cases column's short names stand for."""
    text = tools_table_text(cells)
    assert "\nconvex    k = (2, 1.33) 1/m\n" in text
    assert "\ncylinder  k = (3, 0) 1/m\n" in text
    for c in cells:
        part = c.depth.scenario.part
        assert f"on {part.length * 1e3:g} x {part.width * 1e3:g} mm parts" in text
    for amplitude in ("A = 135 mm", "A = 130 mm", "A = 120 mm"):
        assert amplitude in text
    assert "mean force" in text
    assert "partially = partially constrained" in text


def test_on_curved_parts_depth_control_is_far_more_even(cells: list[ToolCell]) -> None:
    """Under constant force the removal is deepest where the pad slows and turns; the law's
    force falls with the speed there. Over the span, depth control's RMS variation is below
    0.4 of constant force's on every curved part (the thesis's cells: 0.18-0.20)."""
    for c in cells:
        if c.part != "flat":
            assert c.ratio < 0.4, (c.tool, c.part, c.ratio)


def test_where_the_whole_pad_passes_depth_control_is_even_on_every_part(
    cells: list[ToolCell],
) -> None:
    """Inside the span less a half-pad each point is passed by the whole pad both ways:
    depth control removes the same there to within a few percent; constant force does not
    (its dwell grows as the pad slows)."""
    for c in cells:
        assert c.depth_inner.rms < 0.03, (c.tool, c.part, c.depth_inner.rms)
        assert c.force_inner.rms > 3.0 * c.depth_inner.rms, (c.tool, c.part)


def test_depth_control_removes_what_it_promises_on_average(cells: list[ToolCell]) -> None:
    """The mean depth across the part is twice the target (one pass each way), to within
    the grid's resolution of the removal width (1 mm of widths down to about 20 mm)."""
    for c in cells:
        assert c.mean_depth_error < 0.03, (c.tool, c.part, c.mean_depth_error)


def test_a_belt_removes_more_with_the_travel_than_against_it() -> None:
    """The belt scenario's sinusoid, cut into its sweep towards +x and its sweep towards
    -x, under the same constant force on the flat part: at x = 0 each sweep removes
    k_p p |v_b +- v_l| dt over the time the 150 mm platen covers the point, so the two differ
    by k_p p 2 * integral(v_l dt) = 2 k_p p L, whatever the speed profile."""
    s = load_builtin("tools-belt-flat-force", ["grid=1mm", "trajectory.sample_rate=20kHz"])
    tool = s.preset.tool
    assert isinstance(tool.shape, RectangularPad)
    samples = s.trajectory.samples()
    kp = s.preset.preston.coefficient
    force = 20.0
    depth_at_0 = {}
    for name, sel in (("with", samples.vx > 0.0), ("against", samples.vx < 0.0)):
        t = samples.t[sel]
        # one sweep, in time order (the sinusoid's sweep towards +x wraps around t = 0)
        order = np.argsort(np.where(t > 2.0, t - 4.0, t) if name == "with" else t)
        t0 = np.arange(t.size) / 20e3
        traj = Recorded(t0, samples.x[sel][order], samples.y[sel][order], name=name)
        r = simulate(s.part, traj, ConstantForce(force), tool=tool, preston=kp, grid=1e-3)
        depth_at_0[name] = float(r.centreline[int(np.argmin(np.abs(r.x)))])
    p = force / tool.shape.area
    expected = 2.0 * kp * p * tool.shape.length
    assert depth_at_0["with"] - depth_at_0["against"] == pytest.approx(expected, rel=2e-3)
