"""Write an example scan as a scanner would deliver it, and a scenario that sands it.

The workpiece is thesis Table 4.1's unconstrained part (k = (2, 1.33) 1/m, sanded over
250 x 60 mm) on a block of 330 x 140 mm standing on a flat fixture. A depth camera 0.5 m above
sees it at 1 mm spacing with range noise (``--noise``, at 0.5 m, growing with range squared);
the points are written in the scanner's own frame (rotated about all three axes and moved:
``POSE`` below), in millimetres, as a binary PLY. Four fiducials on the fixture's corners are
written, as found in the scan (with the same noise) and as they sit in the part frame, into
the scenario's ``[[part.fiducials]]``; the block's CAD model goes beside them as an STL for
the ICP refinement.

Files written into ``--out`` (default ``out/example-scan``)::

    scan.ply           the scan, scanner frame, mm (about 90 000 points, 1 MB)
    part.stl           the workpiece's CAD model, part frame, mm
    scenario.toml      table41-unconstrained-depth on the scan: fiducials + ICP
    pose.txt           the true transform, scanner to part frame (4 x 4, m), for checking

Run::

    .venv/bin/python scripts/make_example_scan.py [--out DIR] [--noise 0.5mm]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from teleosand.files.scenario import load_builtin
from teleosand.files.units import parse_quantity
from teleosand.geometry.registration import RigidTransform
from teleosand.geometry.scene import fixture_scan, workpiece_mesh
from teleosand.geometry.synthetic import DepthCamera, surface_of

#: Part frame to scanner frame: an arbitrary pose (a camera looking down, turned and offset).
POSE = RigidTransform.from_euler("xyz", [172.0, -9.0, 33.0], [0.12, -0.05, 0.55], degrees=True)
BLOCK_MARGIN = 0.04  # m of workpiece beyond the sanded region, each side

SCENARIO = """\
# Thesis Table 4.1's unconstrained part, sanded with depth control, on a scan of it.
# Written by scripts/make_example_scan.py: the scan is in the scanner's frame, in mm.
name = "example-scan-depth"
description = "Depth control on a registered scan of the unconstrained part (k = (2, 1.33) 1/m)"
preset = "thesis-curved"
grid = "0.5mm"

[part]
kind = "scan"
file = "scan.ply"
unit = "mm"
length = "250mm"
width = "60mm"
radius = "60mm"
grid = "5mm"
reference = "part.stl"   # refine the fiducials' fit by ICP against the CAD model

{fiducials}
[trajectory]
kind = "sinusoid"
amplitude = "85mm"
period = "4s"
periods = 1
sample_rate = "1kHz"

[strategy]
kind = "depth"
depth = "10um"
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--out", default="out/example-scan", help="folder to write into")
    parser.add_argument("--noise", default="0.5mm", help="range noise at 0.5 m (default 0.5mm)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    import trimesh

    sigma = parse_quantity(args.noise, "m", name="--noise", require_unit=True)
    part = load_builtin("table41-unconstrained-depth").part
    surface = surface_of(part)
    length, width = part.length + 2 * BLOCK_MARGIN, part.width + 2 * BLOCK_MARGIN
    scan = fixture_scan(
        surface, length, width, POSE, camera=DepthCamera(sigma=sigma),
        rng=np.random.default_rng(args.seed),
    )  # fmt: skip
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    trimesh.PointCloud(scan.points * 1e3).export(out / "scan.ply")
    mesh = workpiece_mesh(surface, length, width, step=5e-3)  # 6 um chords: smooth enough
    trimesh.Trimesh(mesh.vertices * 1e3, mesh.faces, process=False).export(out / "part.stl")
    fiducials = "".join(
        "[[part.fiducials]]\n"
        f"scan = [{', '.join(repr(f'{v * 1e3:.2f}mm') for v in s)}]\n"
        f"part = [{', '.join(repr(f'{v * 1e3:.2f}mm') for v in p)}]\n\n"
        for s, p in zip(scan.fiducials_scan, scan.fiducials_part, strict=True)
    ).replace("'", '"')
    (out / "scenario.toml").write_text(SCENARIO.format(fiducials=fiducials), encoding="utf-8")
    np.savetxt(out / "pose.txt", POSE.inverse().matrix(), header="scanner to part frame, m")
    print(f"wrote {out}/scan.ply ({scan.points.shape[0]} points, scanner frame, mm),")
    print(f"      {out}/part.stl, {out}/scenario.toml, {out}/pose.txt")


if __name__ == "__main__":
    main()
