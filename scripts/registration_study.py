"""Registration error against the known pose: given transform, fiducials, fiducials + ICP.

Synthetic scans (``teleosand.geometry.scene.fixture_scan``) of the curved parts of thesis
Table 4.1 on a 330 x 140 mm block on a fixture, 1 mm spacing, range noise ``sigma`` at 0.5 m
growing with range squared, written in the scanner's frame by an arbitrary pose (a different
random pose per realisation: any rotation, 0.3-0.7 m away). Each registration's error is the
transform from the true part frame to the registered one: its translation (where the part's
origin lands, mm; and its part of it along z, the normal) and its rotation angle (deg); and
the angle of the rotation about z alone, the one that turns the principal directions.

- ``given``: the true transform, written to and read back from a 4 x 4 matrix (the plumbing);
- ``fiducials``: four markers on the fixture's corners, found in the scan with the scan's
  noise on each coordinate (Kabsch fit);
- ``ICP``: the fiducials' fit refined against the block's CAD model (point-to-plane ICP).

Run::

    .venv/bin/python scripts/registration_study.py [--seeds 5]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from teleosand.files.scenario import load_builtin
from teleosand.geometry.registration import RigidTransform, register_scan
from teleosand.geometry.scene import fixture_scan, random_pose, workpiece_mesh
from teleosand.geometry.synthetic import DepthCamera, surface_of

PARTS = ("unconstrained", "partial", "full")
NOISES = (0.5e-3, 1.0e-3)
MARGIN = 0.04  # m of block around the sanded region


def errors(found: RigidTransform, truth: RigidTransform) -> tuple[float, float, float, float]:
    """Translation (mm), its normal part (mm), rotation (deg), rotation about z (deg)."""
    e = truth.inverse().then(found)
    d, a = found.error_to(truth)
    yaw = math.degrees(abs(math.atan2(e.rotation[1, 0], e.rotation[0, 0])))
    return d * 1e3, abs(e.translation[2]) * 1e3, math.degrees(a), yaw


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--seeds", type=int, default=5, help="realisations per cell")
    args = parser.parse_args()
    t0 = time.perf_counter()
    print("Registration error against the known pose (mean and worst of "
          f"{args.seeds} random poses and noise realisations per cell)")  # fmt: skip
    print("translation: where the part's origin lands, mm (normal: its z part); rotation: deg")
    print()
    head = f"{'part':<14}{'noise':>6}  {'method':<10}"
    head += f"{'transl. mm':>16}{'normal mm':>16}{'rotation deg':>16}{'about z deg':>16}"
    print(head)
    print(f"{'':<32}" + f"{'mean':>9}{'max':>7}" * 4)
    for name in PARTS:
        part = load_builtin(f"table41-{name}-depth").part
        surface = surface_of(part)
        block = (part.length + 2 * MARGIN, part.width + 2 * MARGIN)
        cad = workpiece_mesh(surface, *block, step=5e-3)
        for sigma in NOISES:
            rows: dict[str, list[tuple[float, float, float, float]]] = {
                "given": [], "fiducials": [], "ICP": []
            }  # fmt: skip
            for seed in range(args.seeds):
                rng = np.random.default_rng(1000 * seed + round(sigma * 1e4))
                pose = random_pose(rng)
                s = fixture_scan(surface, *block, pose, camera=DepthCamera(sigma=sigma), rng=rng)
                truth = pose.inverse()
                given = RigidTransform.from_matrix(np.array(truth.matrix().tolist()))
                r = register_scan(s.points, part.length, part.width, transform=given)
                rows["given"].append(errors(r.registration.transform, truth))
                fid = (s.fiducials_scan, s.fiducials_part)
                r = register_scan(s.points, part.length, part.width, fiducials=fid)
                rows["fiducials"].append(errors(r.registration.transform, truth))
                r = register_scan(s.points, part.length, part.width, fiducials=fid, reference=cad)
                rows["ICP"].append(errors(r.registration.transform, truth))
            for method, values in rows.items():
                v = np.array(values)
                line = f"{name:<14}{sigma * 1e3:>4.1f}mm  {method:<10}"
                for k in range(4):
                    line += f"{v[:, k].mean():>9.3f}{v[:, k].max():>7.3f}"
                print(line)
    print(f"\n({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
