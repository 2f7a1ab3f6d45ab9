"""Cycle time: the optimiser against an exhaustive grid, the limits, the solved depth, the
infeasible tolerance, the coarse resolution against a fine one, and the command."""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from teleosand.cli import main
from teleosand.errors import FieldError, InvalidParameterError
from teleosand.files.scenario import load_builtin
from teleosand.sim import Clipped, ConstantForce, DepthControl, TrapezoidalMotion, simulate
from teleosand.study import cycletime as ct

DEPTH = 30e-6


@pytest.fixture(scope="module")
def curved() -> ct.CycleProblem:
    """The variable-curvature part of thesis sec. 6.1 at a small study's resolution."""
    return ct.CycleProblem.from_scenario(
        load_builtin("variable-curvature-depth"),
        depth=DEPTH,
        tolerance=1.5e-6,
        grid=2e-3,
        sample_rate=50.0,
    )


@pytest.fixture(scope="module")
def small(curved: ct.CycleProblem) -> ct.CycleTimeResult:
    return ct.cycle_time(curved, max_passes=4, times=6)


def _independent_quality(problem: ct.CycleProblem, e: ct.Evaluation) -> tuple[float, float]:
    """Mean depth and RMS about it (m) of a setting, from a run made here and numpy's own
    trapezoidal integrals over the region |x - c| <= A - (shrink) R."""
    traj = e.motion.trajectory(problem)
    if e.strategy == "constant-force":
        strategy = ConstantForce(e.parameter)
    else:
        strategy = Clipped(DepthControl(e.parameter), problem.limits.max_force)
    r = simulate(
        problem.part, traj, strategy, sander=problem.sander, preston=problem.preston,
        speed_model=problem.speed_model, grid=problem.grid, centreline_only=True,
    )  # fmt: skip
    shrink = {"span": 0.0, "span-less-radius": 1.0, "span-less-diameter": 2.0}[problem.region]
    half = problem.amplitude - shrink * problem.sander.pad_radius
    inside = np.abs(r.x - problem.centre_x) <= half + 1e-9
    x, h = r.x[inside], r.depth[0, inside]
    length = float(x[-1] - x[0])
    mean = float(np.trapezoid(h, x)) / length
    rms = math.sqrt(float(np.trapezoid((h - mean) ** 2, x)) / length)
    return mean, rms


def test_the_fastest_settings_reach_the_depth_within_the_tolerance(
    curved: ct.CycleProblem, small: ct.CycleTimeResult
) -> None:
    for name in ct.STRATEGIES:
        best = small.fastest(name)
        mean, rms = _independent_quality(curved, best)
        assert mean == pytest.approx(DEPTH, rel=2e-4)
        assert rms == pytest.approx(best.rms, rel=1e-6)
        assert rms <= curved.tolerance
        # nothing evaluated within the tolerance is faster
        ok = [e for e in small.evaluations if e.strategy == name and e.within(curved.tolerance)]
        assert best.time == min(e.time for e in ok)


def test_every_feasible_setting_keeps_the_limits(curved: ct.CycleProblem) -> None:
    lim = ct.Limits(max_force=35.0, min_force=2.0, max_speed=0.2, max_acceleration=0.5)
    pb = replace(curved, limits=lim, tolerance=4e-6)
    result = ct.cycle_time(pb, max_passes=4, times=5)
    feasible = [e for e in result.evaluations if e.feasible]
    assert feasible
    assert any(not e.feasible for e in result.evaluations)
    for e in feasible:
        s = e.motion.trajectory(pb).samples()
        # speed and acceleration of the samples themselves, by differences
        assert s.speed.max() <= lim.max_speed * (1 + 1e-9)
        accel = np.abs(np.diff(s.vx) / np.diff(s.t))
        assert accel.max() <= lim.max_acceleration * (1 + 1e-6)
        assert e.force_max <= lim.max_force * (1 + 1e-9)
        assert e.force_min >= lim.min_force * (1 - 1e-12)
        assert e.time == pytest.approx(s.duration, abs=1.5 / pb.sample_rate)
    assert max(e.force_max for e in feasible if e.strategy == "depth-control") == pytest.approx(
        lim.max_force
    )  # depth control clipped at the unit's maximum on its fastest settings


def test_the_optimiser_agrees_with_an_exhaustive_search(curved: ct.CycleProblem) -> None:
    pb = replace(curved, tolerance=2.0e-6)
    found = ct.cycle_time(pb, profiles=("sinusoid",), max_passes=2, times=6, refine=8)
    lim, A = pb.limits, pb.amplitude
    w = min(lim.max_speed / A, math.sqrt(lim.max_acceleration / A))
    periods = np.geomspace(2 * math.pi / w, 4 * 2 * math.pi / w, 97)
    step = periods[1] / periods[0] - 1.0
    for name in ct.STRATEGIES:
        every = [ct.evaluate(pb, name, ct.Motion.sinusoid(A, float(T), 1)) for T in periods]
        ok = [e.time for e in every if e.within(pb.tolerance)]
        opt = found.best[name]
        if not ok:
            assert opt is None
            continue
        assert opt is not None
        # the exhaustive grid's best lies within one of its steps of the optimiser's
        assert opt.time <= min(ok) * (1 + 1e-9)
        assert opt.time >= min(ok) / (1 + step) * (1 - 1e-9)


def test_depth_is_solved_not_scaled_on_a_curved_part(curved: ct.CycleProblem) -> None:
    motion = ct.Motion.sinusoid(curved.amplitude, 4.0, 1)
    f1 = ct.evaluate(curved, "constant-force", motion)
    f2 = ct.evaluate(replace(curved, depth=0.5 * DEPTH), "constant-force", motion)
    assert f1.mean_depth == pytest.approx(DEPTH, rel=2e-4)
    assert f2.mean_depth == pytest.approx(0.5 * DEPTH, rel=2e-4)
    # An elliptic (unconstrained) contact of offset d carries F ~ d^2 and leaves a centreline
    # depth ~ integral of (d - k1 x^2 / 2) dx ~ d^(3/2): depth ~ F^(3/4), so half the depth
    # takes 2^(-4/3) of the force, not half of it.
    assert f2.parameter / f1.parameter == pytest.approx(0.5 ** (4 / 3), rel=0.02)
    assert f2.parameter / f1.parameter < 0.45


def test_the_front_is_the_non_dominated_set(small: ct.CycleTimeResult) -> None:
    for name, front in small.fronts.items():
        mine = [e for e in small.evaluations if e.strategy == name and e.feasible]
        for e in mine:
            dominated = any(
                o.time <= e.time and o.rms <= e.rms and (o.time < e.time or o.rms < e.rms)
                for o in mine
            )
            assert (e in front) != dominated or any(
                f.time == e.time and f.rms == e.rms for f in front
            )
        times = [e.time for e in front]
        assert times == sorted(times)


def test_a_tolerance_out_of_reach_says_the_best_reachable(curved: ct.CycleProblem) -> None:
    pb = replace(curved, tolerance=1e-9)
    with pytest.raises(InvalidParameterError, match="lowest RMS variation") as info:
        ct.cycle_time(pb, max_passes=2, times=4)
    reach = float(re.search(r">= ([0-9.e+-]+) um", str(info.value)).group(1)) * 1e-6
    assert reach > pb.tolerance
    again = ct.cycle_time(replace(pb, tolerance=reach * 1.001), max_passes=2, times=4)
    assert any(b is not None for b in again.best.values())


def test_a_strategy_that_cannot_reach_says_so(small: ct.CycleTimeResult) -> None:
    tight = min(e.rms for e in small.fronts["depth-control"])
    cf_low = min(e.rms for e in small.fronts["constant-force"])
    assert tight < cf_low  # depth control reaches a variation constant force does not
    pb = replace(small.problem, tolerance=0.5 * (tight + cf_low))
    r = ct.cycle_time(pb, max_passes=4, times=6)
    assert r.best["constant-force"] is None
    with pytest.raises(InvalidParameterError, match="constant-force reached"):
        r.fastest("constant-force")
    rows = ct.ratio_rows(r, [pb.tolerance])
    assert math.isnan(rows[0].constant_force)
    assert math.isfinite(rows[0].depth_control)


def test_the_default_resolution_stays_within_1_percent_of_the_thesis_grid(
    curved: ct.CycleProblem, small: ct.CycleTimeResult
) -> None:
    """0.5 mm and 100 Hz (the study's default) against 0.25 mm and 1 kHz (Table 4.1's)."""
    pb = replace(curved, grid=0.5e-3, sample_rate=100.0)
    for name in ct.STRATEGIES:
        e = ct.evaluate(pb, name, small.fastest(name).motion)
        c = ct.resolution_check(pb, e, grid=0.25e-3, sample_rate=1000.0)
        assert abs(c.rms_change) < 0.01
        assert abs(c.depth_change) < 1e-3


def test_motions_and_problems_refuse_what_they_cannot_be() -> None:
    with pytest.raises(FieldError, match="even"):
        ct.Motion("sinusoid", 3, 0.1, 0.1)
    with pytest.raises(FieldError, match="whole number"):
        ct.Motion("trapezoidal", 0, 0.1, 0.1)
    with pytest.raises(InvalidParameterError, match="max_force"):
        ct.Limits(max_force=10.0, min_force=10.0)
    with pytest.raises(FieldError, match="round random-orbital"):
        ct.CycleProblem.from_scenario(
            load_builtin("tools-belt-flat-force"), depth=DEPTH, tolerance=1e-6
        )


def test_a_trapezoidal_duration_is_its_samples(curved: ct.CycleProblem) -> None:
    for mo in (ct.Motion("trapezoidal", 3, 0.1, 0.5), ct.Motion("trapezoidal", 2, 0.3, 0.2)):
        s = mo.trajectory(replace(curved, sample_rate=2000.0)).samples()
        assert mo.duration(curved.amplitude) == pytest.approx(s.duration, abs=1e-3)
        assert float(s.x.max() - s.x.min()) == pytest.approx(2 * curved.amplitude)


def test_the_command_prints_the_table_and_writes_json_and_figure(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fig, out = tmp_path / "front.png", tmp_path / "front.json"
    code = main([
        "cycle-time", "table41-flat-force", "--depth", "20um", "--tolerance", "3um",
        "--region", "span-less-radius", "--grid", "2mm", "--sample-rate", "50Hz",
        "--max-passes", "2", "--max-force", "50N", "--no-check", "--no-progress",
        "--figure", str(fig), "--json", str(out),
    ])  # fmt: skip
    text = capsys.readouterr().out
    assert code == 0
    assert "time at equal RMS variation" in text
    assert "depth-control" in text
    data = json.loads(out.read_text())
    assert data["problem"]["max_force_N"] == 50.0
    assert data["best"]["constant-force"]["force_N"] <= 50.0
    assert fig.stat().st_size > 10_000


def test_the_command_refuses_a_bare_number(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["cycle-time", "table41-flat-force", "--depth", "20", "--tolerance", "3um"])
    assert info.value.code == 2
    assert "--depth" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["cycle-time", "table41-flat-force", "--depth", "20um", "--tolerance", "3um",
              "--max-passes", "0"])  # fmt: skip
    assert info.value.code == 2
    assert "--max-passes" in capsys.readouterr().err


def test_the_command_says_the_best_reachable_and_exits_2(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code = main([
        "cycle-time", "table41-flat-force", "--depth", "20um", "--tolerance", "0.001um",
        "--grid", "2mm", "--sample-rate", "50Hz", "--max-passes", "2", "--no-progress",
    ])  # fmt: skip
    assert code == 2
    assert "the lowest RMS variation" in capsys.readouterr().err


def test_the_command_draws_its_bar_on_a_terminal_only(tmp_path: Path) -> None:
    import fcntl
    import os
    import pty
    import struct
    import subprocess
    import sys
    import termios

    cmd = [
        sys.executable, "-m", "teleosand", "cycle-time", "table41-flat-force", "--depth", "20um",
        "--tolerance", "3um", "--grid", "2mm", "--sample-rate", "50Hz", "--max-passes", "2",
        "--no-check",
    ]  # fmt: skip
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    chunks = []
    try:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=follower)
        os.close(follower)
        while True:  # read while it runs: a closed terminal may drop what was not read
            try:
                data = os.read(leader, 65536)
            except OSError:
                break
            if not data:
                break
            chunks.append(data)
        assert proc.wait(timeout=120) == 0
    finally:
        os.close(leader)
    drawn = b"".join(chunks).decode("utf-8", "replace")
    assert "cycle time" in drawn
    assert "setting" in drawn
    piped = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True)
    assert piped.stderr == ""
    assert "time at equal RMS variation" in piped.stdout


def test_the_pad_models_compression_bound_limits_the_force() -> None:
    """A flat part presses the whole pad evenly: the force at the bound is s d_max pi R^2."""
    scenario = load_builtin("table41-flat-force")
    soft = replace(scenario.preset.sander, max_compression_fraction=0.01)
    pb = replace(
        ct.CycleProblem.from_scenario(
            scenario, depth=20e-6, tolerance=3e-6, grid=2e-3, sample_rate=50.0
        ),
        sander=soft,
        region="span-less-radius",
    )
    bound = soft.stiffness * soft.max_compression * math.pi * soft.pad_radius**2  # N
    assert bound < pb.limits.max_force
    result = ct.cycle_time(pb, max_passes=2, times=6)
    refused = [e for e in result.evaluations if "beyond the pad model" in e.reason]
    assert refused
    for e in result.evaluations:
        if e.feasible:
            assert e.force_max <= bound * (1 + 1e-9)
    fastest = min(e.time for e in result.evaluations if e.feasible)
    assert any(e.force_max > 0.9 * bound for e in result.evaluations if e.time == fastest)


def test_a_trapezoidal_scenario_gives_its_stroke(curved: ct.CycleProblem) -> None:
    scenario = load_builtin("variable-curvature-depth")
    stroke = TrapezoidalMotion((-0.06, -0.01), (0.02, 0.05), 0.1, 0.5, None, 2)
    pb = ct.CycleProblem.from_scenario(
        replace(scenario, trajectory=stroke), depth=DEPTH, tolerance=1e-6
    )
    assert pb.amplitude == pytest.approx(0.05)
    assert (pb.centre_x, pb.centre_y) == pytest.approx((-0.02, 0.02))
    s = ct.Motion("trapezoidal", 1, 0.1, 0.5).trajectory(pb).samples()
    assert (s.x[0], s.y[0], s.x[-1], s.y[-1]) == pytest.approx((-0.06, -0.01, 0.02, 0.05))


def test_depth_control_halves_the_time_to_the_thesis_strokes_quality() -> None:
    """Thesis sec. 8.2.6: depth control "could cut cycle times in half while maintaining the
    original quality" on a part of non-constant curvature. The original: constant force on
    the thesis's stroke, one 4 s period of the sinusoid."""
    pb = ct.CycleProblem.from_scenario(
        load_builtin("variable-curvature-depth"), depth=DEPTH, tolerance=1.5e-6
    )
    original = ct.evaluate(pb, "constant-force", ct.Motion.sinusoid(pb.amplitude, 4.0, 1))
    assert original.feasible
    result = ct.cycle_time(replace(pb, tolerance=original.rms), profiles=("sinusoid",))
    assert result.fastest("depth-control").time / original.time < 0.6
    assert result.fastest("depth-control").rms <= original.rms


def test_depth_control_gains_nothing_on_a_flat_part_held_by_the_force() -> None:
    pb = ct.CycleProblem.from_scenario(
        load_builtin("table41-flat-force"), depth=DEPTH, tolerance=1.5e-6
    )
    result = ct.cycle_time(replace(pb, region="span-less-radius"), max_passes=4, times=8)
    (row,) = ct.ratio_rows(result, [1.5e-6])
    assert row.ratio == pytest.approx(1.0, abs=0.05)
    for name in ct.STRATEGIES:  # both at the force unit's maximum
        assert result.fastest(name).force_max == pytest.approx(60.0, rel=0.01)


def test_a_sample_rate_too_low_for_the_pad_is_refused() -> None:
    # at 0.3 m/s and 1 Hz the pad jumps 300 mm between samples: the removal is a few dots
    # and the search used to report an RMS variation of 0 um
    flat = load_builtin("table41-flat-force")
    radius = flat.preset.sander.pad_radius
    lowest = 4.0 * 0.3 / radius  # Hz: a quarter of the pad radius per sample at top speed
    with pytest.raises(InvalidParameterError, match=r"sample_rate.*quarter of the pad") as info:
        ct.CycleProblem.from_scenario(flat, depth=DEPTH, tolerance=5e-6, sample_rate=1.0)
    assert f"{lowest:.3g} Hz" in str(info.value)
    ok = ct.CycleProblem.from_scenario(
        flat, depth=DEPTH, tolerance=5e-6, sample_rate=lowest * 1.001
    )
    assert ok.sample_rate == pytest.approx(lowest * 1.001)
    with pytest.raises(InvalidParameterError, match="sample_rate"):
        ct.CycleProblem.from_scenario(flat, depth=DEPTH, tolerance=5e-6, sample_rate=lowest * 0.999)


def test_a_depth_that_needs_hours_of_sanding_is_refused_at_once() -> None:
    # 1 m at 60 N took hours of simulated sanding per setting and ran out of memory
    flat = load_builtin("table41-flat-force")
    problem = ct.CycleProblem.from_scenario(flat, depth=1.0, tolerance=5e-6)
    with pytest.raises(InvalidParameterError, match=r"depth.*samples") as info:
        ct.cycle_time(problem, max_passes=2)
    # the time the message gives is that of 60 N on one sinusoid, scaled: depth ~ time
    fast = ct.Motion.sinusoid(problem.amplitude, 2.0 * math.pi * problem.amplitude / 0.3, 1)
    r = simulate(
        problem.part, fast.trajectory(problem), ConstantForce(60.0), sander=problem.sander,
        preston=problem.preston, speed_model=problem.speed_model, grid=problem.grid,
        centreline_only=True,
    )  # fmt: skip
    inside = np.abs(r.x) <= problem.amplitude + 1e-9
    x, h = r.x[inside], r.depth[0, inside]
    mean = float(np.trapezoid(h, x)) / float(x[-1] - x[0])
    hours = fast.duration(problem.amplitude) * 1.0 / mean / 3600.0
    assert f"{hours:.3g} h" in str(info.value)


def test_a_grid_coarser_than_a_quarter_of_the_pad_radius_is_refused() -> None:
    # at 100 mm the 250 mm part had three grid points and the region one or two
    curved = load_builtin("variable-curvature-depth")
    radius = curved.preset.sander.pad_radius
    with pytest.raises(InvalidParameterError, match=r"grid.*quarter of the pad radius") as info:
        ct.CycleProblem.from_scenario(curved, depth=DEPTH, tolerance=1e-6, grid=0.1)
    assert f"<= {radius / 4 * 1e3:.3g} mm" in str(info.value)
    ok = ct.CycleProblem.from_scenario(curved, depth=DEPTH, tolerance=1e-6, grid=radius / 4)
    assert ok.grid == radius / 4
