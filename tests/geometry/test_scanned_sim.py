"""The simulator and the controller on a ScannedPart: thesis Table 4.1 from a noisy scan.

The full study (three noise levels, five realisations, the constant-force cells, the
controller; ``--registered`` for scans in an arbitrary pose on a fixture) is
``scripts/scanned_table41.py``; here one realisation at 0.5 mm noise, and the 1 mm case as a
slow test.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from teleosand.files.scenario import Scenario, load_builtin
from teleosand.geometry import ScannedPart
from teleosand.geometry.registration import register_scan
from teleosand.geometry.scene import fixture_scan, random_pose, workpiece_mesh
from teleosand.geometry.synthetic import DepthCamera, surface_of
from teleosand.parts import Part
from teleosand.removal import Preston, Sander, SpeedModel
from teleosand.sim import DepthControl, Strategy, ToolState
from teleosand.sim import metrics as m

CURVED = ("table41-unconstrained-depth", "table41-partial-depth", "table41-full-depth")


def rms_of(scenario: Scenario) -> float:
    result = scenario.run()
    return m.centreline_variation(result, m.region(result, "span")).rms


def scan_of(part: Part, sigma: float, seed: int) -> ScannedPart:
    # The camera sees the part and 100 mm of the fixture around it.
    cloud = DepthCamera(sigma=sigma).scan(
        surface_of(part), 0.5 * part.length + 0.1, 0.5 * part.width + 0.1,
        rng=np.random.default_rng(seed),
    )  # fmt: skip
    return ScannedPart(cloud, part.length, part.width)


@dataclasses.dataclass(frozen=True)
class LawOnScan(Strategy):
    """Depth control computing its force from the scan's curvature at each sample."""

    inner: DepthControl
    k1: np.ndarray
    k2: np.ndarray
    heading: np.ndarray

    @property
    def label(self) -> str:
        return "law on the scan"

    def forces(
        self, state: ToolState, *, sander: Sander, preston: Preston, speed_model: SpeedModel
    ) -> np.ndarray:
        believed = ToolState(state.speed, self.k1, self.k2, self.heading)
        return self.inner.forces(believed, sander=sander, preston=preston, speed_model=speed_model)


def law_on_scan(scenario: Scenario, model: ScannedPart) -> Scenario:
    assert isinstance(scenario.strategy, DepthControl)
    s = scenario.trajectory.samples()
    c = model.curvature(s.x, s.y)
    e = c.k2_direction
    heading = np.arctan2(np.abs(-s.vx * e[:, 1] + s.vy * e[:, 0]),
                         np.abs(s.vx * e[:, 0] + s.vy * e[:, 1]))  # fmt: skip
    strategy = LawOnScan(scenario.strategy, c.k1, c.k2, heading)
    return dataclasses.replace(scenario, strategy=strategy)


@pytest.mark.parametrize("name", CURVED)
def test_table41_on_a_scanned_part_is_within_10_percent(name: str) -> None:
    scenario = load_builtin(name)
    analytic = rms_of(scenario)
    model = scan_of(scenario.part, 0.5e-3, seed=0)
    everywhere = rms_of(dataclasses.replace(scenario, part=model))
    believed = rms_of(law_on_scan(scenario, model))
    assert everywhere == pytest.approx(analytic, rel=0.10)
    assert believed == pytest.approx(analytic, rel=0.10)


@pytest.mark.slow
@pytest.mark.parametrize("name", CURVED)
def test_table41_at_1mm_noise_is_within_10_percent_on_average(name: str) -> None:
    scenario = load_builtin(name)
    analytic = rms_of(scenario)
    everywhere, believed = [], []
    for seed in range(5):
        model = scan_of(scenario.part, 1e-3, seed)
        everywhere.append(rms_of(dataclasses.replace(scenario, part=model)))
        believed.append(rms_of(law_on_scan(scenario, model)))
    assert np.mean(everywhere) == pytest.approx(analytic, rel=0.10)
    # The robot's case, removal on the true part: every realisation within 10 %.
    assert max(abs(b / analytic - 1) for b in believed) < 0.10


def test_controller_steps_on_curvature_from_the_scan() -> None:
    control = pytest.importorskip("teleosand.control")
    from teleosand.control.config import TriggerScale

    scenario = load_builtin("table41-unconstrained-depth")
    model = scan_of(scenario.part, 0.5e-3, seed=1)
    cfg = control.ControllerConfig(
        scenario.preset.sander, scenario.preset.preston,
        targets=TriggerScale(10e-6, 18.5), detector=None, slew_rate=1e6,
    )  # fmt: skip
    s = scenario.trajectory.samples()
    forces = {}
    for label, part in (("analytic", scenario.part), ("scanned", model)):
        ctl = control.TeleopController(cfg)
        out = []
        for k in range(0, s.t.size, 10):
            c = part.curvature(float(s.x[k]), float(s.y[k]))
            u = control.ControlInputs(
                (float(s.vx[k]), float(s.vy[k])), float(c.k1), float(c.k2),
                (float(c.k2_direction[0]), float(c.k2_direction[1])), 1.0,
                control.Mode.DEPTH, stamp=float(s.t[k]),
            )  # fmt: skip
            out.append(ctl.step(float(s.t[k]), u).force)
        forces[label] = np.array(out)
    moving = forces["analytic"] > 1.0
    rel = forces["scanned"][moving] / forces["analytic"][moving] - 1.0
    assert moving.sum() > 300
    assert np.max(np.abs(rel)) < 0.03
    assert math.isfinite(float(np.sum(forces["scanned"])))


def registered_scan_of(part: Part, sigma: float, seed: int) -> ScannedPart:
    """The part on a block 40 mm larger each side, on a fixture, seen in an arbitrary pose,
    brought back by four fiducials and ICP against the block's CAD model."""
    rng = np.random.default_rng(seed)
    surface = surface_of(part)
    block = (part.length + 0.08, part.width + 0.08)
    pose = random_pose(rng)
    s = fixture_scan(surface, *block, pose, camera=DepthCamera(sigma=sigma), rng=rng)
    r = register_scan(
        s.points, part.length, part.width, fiducials=(s.fiducials_scan, s.fiducials_part),
        reference=workpiece_mesh(surface, *block, step=5e-3),
    )  # fmt: skip
    d, angle = r.registration.transform.error_to(pose.inverse())
    assert d < 1e-3
    assert math.degrees(angle) < 0.2
    assert r.fixture is not None
    return ScannedPart(r.points, part.length, part.width)


@pytest.mark.parametrize("name", CURVED)
def test_table41_on_a_registered_scan_in_an_arbitrary_pose_is_within_10_percent(
    name: str,
) -> None:
    scenario = load_builtin(name)
    analytic = rms_of(scenario)
    model = registered_scan_of(scenario.part, 0.5e-3, seed=CURVED.index(name))
    assert rms_of(dataclasses.replace(scenario, part=model)) == pytest.approx(analytic, rel=0.10)
    assert rms_of(law_on_scan(scenario, model)) == pytest.approx(analytic, rel=0.10)
