"""Table 4.1 on scanned parts: does a part model from a noisy scan remove like the analytic one?

For each curved part of thesis Table 4.1 (and the variable-curvature part of Fig. 6.1), the
built-in depth-control scenario runs twice: on the analytic part model, and on a
``ScannedPart`` built (with its defaults: 60 mm radius, 5 mm grid) from a synthetic scan of the
same surface (``teleosand.geometry.synthetic.surface_of``) that covers the part and 100 mm of
fixture around it, 1 mm spacing, range noise ``sigma`` at 0.5 m growing with range squared.
The Table 4.1 metric (RMS of h/h_max - 1 along the centreline over the span |x| <= A) is
compared, over several noise realisations. The constant-force cells are run too.

Two ways of using the scan are reported. "scan everywhere": the ScannedPart replaces the part,
so both the law and the simulated pressure see the scanned curvature (the part model of the
simulator is the scan). "law on scan": the simulated removal happens on the true part, but the
depth controller computes its force from the scanned curvature, as the robot would: the
physically meaningful case, where a curvature error becomes a depth error.

With ``--registered`` the scan is taken as a scanner delivers it instead: the part on a block
40 mm larger each side standing on a fixture, in an arbitrary pose of the scanner's frame
(``teleosand.geometry.scene``), brought into the part frame by four fiducials on the fixture
and ICP against the block's CAD model, cropped and the fixture plane removed
(``teleosand.geometry.registration.register_scan``); each row then also gives the
registration's error against the known pose.

If ``teleosand.control`` is importable, its ``TeleopController.step`` is also driven along
each trajectory at 1 kHz with curvature from the ScannedPart (scalar queries, one per tick)
and from the analytic part, and the force commands are compared.

Run::

    .venv/bin/python scripts/scanned_table41.py [--seeds 5] [--json FILE] [--registered]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from teleosand.files.scenario import Scenario, load_builtin
from teleosand.geometry import ScannedPart
from teleosand.geometry.registration import register_scan
from teleosand.geometry.scene import fixture_scan, random_pose, workpiece_mesh
from teleosand.geometry.synthetic import DepthCamera, surface_of
from teleosand.parts import Part
from teleosand.removal import Preston, Sander, SpeedModel
from teleosand.sim import DepthControl, Strategy, ToolState
from teleosand.sim import metrics as m

SCENARIOS = (
    ("unconstrained", "depth", "table41-unconstrained-depth"),
    ("partial", "depth", "table41-partial-depth"),
    ("full", "depth", "table41-full-depth"),
    ("variable", "depth", "variable-curvature-depth"),
    ("unconstrained", "force", "table41-unconstrained-force"),
    ("partial", "force", "table41-partial-force"),
    ("full", "force", "table41-full-force"),
)
MARGIN = 0.1  # m of fixture scanned around the part


def rms_of(scenario: Scenario) -> float:
    result = scenario.run()
    return m.centreline_variation(result, m.region(result, "span")).rms


RADIUS: float | None = None  # None: the ScannedPart default
REGISTERED = False  # True: a scan in an arbitrary pose, on a fixture, registered
BLOCK_MARGIN = 0.04  # m of block around the sanded part in a registered scan
ERRORS: list[tuple[float, float]] = []  # registration errors (m, rad) of the registered scans


def registered_cloud(part: Part, sigma: float, seed: int) -> np.ndarray:
    """A scan of ``part`` in an arbitrary pose on a fixture, registered by fiducials + ICP."""
    rng = np.random.default_rng(seed + 7919)
    surface = surface_of(part)
    block = (part.length + 2 * BLOCK_MARGIN, part.width + 2 * BLOCK_MARGIN)
    pose = random_pose(rng)
    s = fixture_scan(surface, *block, pose, camera=DepthCamera(sigma=sigma), rng=rng)
    cad = workpiece_mesh(surface, *block, step=5e-3)
    r = register_scan(s.points, part.length, part.width,
                      fiducials=(s.fiducials_scan, s.fiducials_part), reference=cad)  # fmt: skip
    ERRORS.append(r.registration.transform.error_to(pose.inverse()))
    return r.points


def scanned(part: Part, sigma: float, seed: int) -> ScannedPart:
    options = {} if RADIUS is None else {"radius": RADIUS}
    if REGISTERED:
        return ScannedPart(registered_cloud(part, sigma, seed), part.length, part.width,
                           **options)  # fmt: skip
    cloud = DepthCamera(sigma=sigma).scan(
        surface_of(part),
        0.5 * part.length + MARGIN,
        0.5 * part.width + MARGIN,
        rng=np.random.default_rng(seed),
    )
    return ScannedPart(cloud, part.length, part.width, **options)


@dataclasses.dataclass(frozen=True)
class LawOnScan(Strategy):
    """Depth control whose curvatures and headings come from a scan, sample by sample."""

    inner: DepthControl
    k1: np.ndarray
    k2: np.ndarray
    heading: np.ndarray

    @property
    def label(self) -> str:
        return f"{self.inner.label}, law on the scan"

    def forces(
        self, state: ToolState, *, sander: Sander, preston: Preston, speed_model: SpeedModel
    ) -> np.ndarray:
        believed = ToolState(state.speed, self.k1, self.k2, self.heading)
        return self.inner.forces(believed, sander=sander, preston=preston, speed_model=speed_model)


def law_on_scan(scenario: Scenario, model: ScannedPart) -> Scenario:
    """The scenario on its true part, its depth controller fed the scan's curvature."""
    assert isinstance(scenario.strategy, DepthControl)
    s = scenario.trajectory.samples()
    c = model.curvature(s.x, s.y)
    e = c.k2_direction
    along = np.abs(s.vx * e[:, 0] + s.vy * e[:, 1])
    across = np.abs(-s.vx * e[:, 1] + s.vy * e[:, 0])
    heading = np.where((along > 0) | (across > 0), np.arctan2(across, along), 0.5 * math.pi)
    return dataclasses.replace(scenario, strategy=LawOnScan(scenario.strategy, c.k1, c.k2, heading))


def controller_check(scenario: Scenario, model: ScannedPart) -> dict[str, Any] | None:
    """Force commands of the runtime controller on the scanned and on the analytic part."""
    try:
        from teleosand.control import ControlInputs, ControllerConfig, Mode, TeleopController
        from teleosand.control.config import TriggerScale
    except ImportError:
        return None
    depth = getattr(scenario.strategy, "depth", None)
    if depth is None:
        return None
    cfg = ControllerConfig(
        scenario.preset.sander,
        scenario.preset.preston,
        targets=TriggerScale(depth, 18.5),
        detector=None,  # the sinusoid stops at its ends: compare the law, not the detector
        slew_rate=1e6,
    )
    s = scenario.trajectory.samples()
    forces: dict[str, list[float]] = {}
    query_time = 0.0
    for name, part in (("analytic", scenario.part), ("scanned", model)):
        ctl = TeleopController(cfg)
        out = []
        for k in range(s.t.size):
            t0 = time.perf_counter()
            c = part.curvature(float(s.x[k]), float(s.y[k]))
            if name == "scanned":
                query_time += time.perf_counter() - t0
            e = c.k2_direction
            u = ControlInputs(
                (float(s.vx[k]), float(s.vy[k])),
                float(c.k1),
                float(c.k2),
                (float(e[0]), float(e[1])),
                1.0,
                Mode.DEPTH,
                stamp=float(s.t[k]),
            )
            out.append(ctl.step(float(s.t[k]), u).force)
        forces[name] = out
    a, b = np.array(forces["analytic"]), np.array(forces["scanned"])
    moving = a > 1.0
    rel = (b[moving] - a[moving]) / a[moving]
    return {
        "ticks": int(s.t.size),
        "force_rms_rel_diff": float(np.sqrt(np.mean(rel**2))),
        "force_max_rel_diff": float(np.max(np.abs(rel))),
        "query_us": 1e6 * query_time / s.t.size,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--seeds", type=int, default=5, help="noise realisations per cell")
    parser.add_argument("--json", help="write the rows as JSON to this file")
    parser.add_argument("--radius", type=float, help="fit radius, m (default: ScannedPart's)")
    parser.add_argument("--only", help="run only scenarios whose name contains this")
    parser.add_argument(
        "--registered",
        action="store_true",
        help="scans in an arbitrary pose on a fixture, registered by fiducials + ICP",
    )
    parser.add_argument(
        "--noises", default="0.5,1,2", help="noise levels, mm, comma-separated (default 0.5,1,2)"
    )
    parser.add_argument("--no-controller", action="store_true", help="skip the controller check")
    args = parser.parse_args()
    global RADIUS, REGISTERED
    RADIUS = args.radius
    REGISTERED = args.registered
    noises = tuple(float(v) * 1e-3 for v in args.noises.split(","))
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    print("Table 4.1 metric (RMS of h/h_max - 1 over the span), analytic part vs ScannedPart")
    print("from a noisy synthetic scan (1 mm spacing, noise 1 sigma at 0.5 m, ~range^2);")
    print(f"ScannedPart defaults (60 mm radius, 5 mm grid); {args.seeds} noise realisations.")
    if RADIUS is not None:
        print(f"Fit radius {RADIUS * 1e3:g} mm instead of the default.")
    if REGISTERED:
        print("Scans in an arbitrary pose on a fixture, registered by 4 fiducials + ICP, cropped")
        print("and the fixture plane removed; 'reg' = registration error, mean (mm, deg).")
    print()
    print(f"{'':<30}{'':>10}{'scan everywhere':^24}{'law on scan':^24}")
    print(
        f"{'part':<14}{'strategy':<9}{'noise':>7}{'analytic':>10}"
        + f"{'rms mean':>10}{'diff':>7}{'max':>7}" * 2
    )
    chosen = [c for c in SCENARIOS if args.only is None or args.only in c[2]]
    for part_name, strategy, name in chosen:
        scenario = load_builtin(name)
        analytic = rms_of(scenario)
        for sigma in noises:
            values, believed = [], []
            ERRORS.clear()
            for seed in range(args.seeds):
                model = scanned(scenario.part, sigma, seed)
                values.append(rms_of(dataclasses.replace(scenario, part=model)))
                if strategy == "depth":
                    believed.append(rms_of(law_on_scan(scenario, model)))
            row = {
                "part": part_name,
                "strategy": strategy,
                "scenario": name,
                "sigma_m": sigma,
                "analytic_rms": analytic,
                "scanned_rms": values,
                "diff_percent": [100.0 * (v / analytic - 1.0) for v in values],
                "law_on_scan_rms": believed,
                "law_on_scan_diff_percent": [100.0 * (v / analytic - 1.0) for v in believed],
            }
            rows.append(row)
            line = f"{part_name:<14}{strategy:<9}{sigma * 1e3:>5.1f}mm{analytic:>10.4f}"
            for key in ("diff_percent", "law_on_scan_diff_percent"):
                d = row[key]
                rms_key = "scanned_rms" if key == "diff_percent" else "law_on_scan_rms"
                if d:
                    line += (
                        f"{np.mean(row[rms_key]):>10.4f}{np.mean(d):>+6.1f}%"
                        f"{max(d, key=abs):>+6.1f}%"
                    )
            if ERRORS:
                e = np.array(ERRORS)
                row["registration_error_m_rad"] = e.tolist()
                line += (
                    f"   reg {e[:, 0].mean() * 1e3:.2f} mm {math.degrees(e[:, 1].mean()):.3f} deg"
                )
            print(line)
    if not args.no_controller:
        print("\nRuntime controller (teleosand.control.TeleopController.step at 1 kHz, depth")
        print("mode, no stationary detector, no slew limit), curvature from the ScannedPart vs")
        print("analytic:")
    found = False
    for part_name, strategy, name in [] if args.no_controller else chosen:
        if strategy != "depth":
            continue
        scenario = load_builtin(name)
        for sigma in (0.5e-3, 1.0e-3):
            res = controller_check(scenario, scanned(scenario.part, sigma, 0))
            if res is None:
                break
            found = True
            print(
                f"{part_name:<14}noise {sigma * 1e3:.1f} mm: force RMS diff "
                f"{100 * res['force_rms_rel_diff']:.2f} %, "
                f"max {100 * res['force_max_rel_diff']:.2f} %"
                f" over {res['ticks']} ticks; ScannedPart query {res['query_us']:.1f} us"
            )
            rows.append({"part": part_name, "sigma_m": sigma, "controller": res})
    if not found and not args.no_controller:
        print("teleosand.control is not importable here: only the simulator was checked.")
    print(f"\n({time.perf_counter() - t0:.1f} s)")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n", encoding="utf-8")
    assert all(math.isfinite(v) for r in rows for v in r.get("scanned_rms", []))


if __name__ == "__main__":
    main()
