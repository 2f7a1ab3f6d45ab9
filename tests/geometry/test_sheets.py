"""Thin and closed parts: the fit uses the sheet that faces the tool, never both.

The reference is the analytic curvature of the slab's top, ``Quadric(4, 0.5)`` (its
fundamental forms, :mod:`teleosand.geometry.synthetic`), not the estimator.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from teleosand.cli import main
from teleosand.geometry import PointCloudCurvature, ScannedPart
from teleosand.geometry.synthetic import Quadric

from .conftest import closed_slab

TOP = Quadric(4.0, 0.5)  # the paraboloid, k = (4, 0.5) 1/m at the apex
THICKNESS_MM = (5, 10, 20, 50)


def top_k(x: float, y: float) -> tuple[float, float]:
    p = TOP.principal(np.asarray(x), np.asarray(y))
    return float(p.k1), float(p.k2)


def within_5_percent(k1: float, k2: float, x: float, y: float) -> bool:
    want1, want2 = top_k(x, y)
    return abs(k1 - want1) <= 0.05 * want1 and abs(k2 - want2) <= 0.05 * want2


@pytest.fixture(scope="module")
def slabs(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    d = tmp_path_factory.mktemp("slabs")
    out = {}
    for t in (*THICKNESS_MM, 200):
        mesh = closed_slab(TOP, t * 1e-3)
        assert mesh.is_watertight
        assert mesh.volume > 0  # wound outwards
        out[t] = d / f"slab_{t}mm.stl"
        mesh.export(out[t])
        trimesh.PointCloud(mesh.vertices).export(d / f"slab_{t}mm_cloud.ply")
    return out


def curvature_json(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, dict]:
    code = main(["curvature", *argv, "--json"])
    return code, json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("thickness", THICKNESS_MM)
@pytest.mark.parametrize("at", ["0mm,0mm,0mm", "0mm,0mm", "40mm,20mm"])
def test_the_cli_measures_the_top_of_a_closed_slab(
    slabs: dict[int, Path], thickness: int, at: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, rec = curvature_json(capsys, str(slabs[thickness]), "--at", at)
    x, y = rec["query_m"][:2]
    assert code == 0, rec["reason"]  # the top's curvature, not merely a refusal
    assert within_5_percent(rec["k1_per_m"], rec["k2_per_m"], x, y), rec
    assert rec["normal"][2] > 0.9  # the top's side


@pytest.mark.parametrize("thickness", THICKNESS_MM)
def test_from_file_measures_the_top_of_a_closed_slab(
    slabs: dict[int, Path], thickness: int
) -> None:
    part = ScannedPart.from_file(slabs[thickness], 0.12, 0.06, spacing=0.01)
    g = part.grid
    assert g.ok.all(), g.rejections()
    X, Y = np.meshgrid(g.x, g.y)
    want = TOP.principal(X, Y)
    assert g.k1 == pytest.approx(want.k1, rel=0.05)
    assert g.k2 == pytest.approx(want.k2, rel=0.05)
    assert g.z == pytest.approx(TOP.height(X, Y), abs=1e-4)  # on the top sheet


@pytest.mark.parametrize("thickness", THICKNESS_MM)
def test_a_cloud_of_a_closed_slab_gives_the_top_or_a_refusal(
    slabs: dict[int, Path], thickness: int, capsys: pytest.CaptureFixture[str]
) -> None:
    # No normals: the far sheet is told apart by the gap behind the near one.
    cloud = slabs[thickness].with_name(f"slab_{thickness}mm_cloud.ply")
    code, rec = curvature_json(capsys, str(cloud), "--at", "40mm,20mm")
    assert rec["kind"] == "point cloud"
    if code == 0:
        assert within_5_percent(rec["k1_per_m"], rec["k2_per_m"], 0.04, 0.02), rec
        assert rec["quality"]["excluded"] > 0  # the far sheet was there, and left out
    part = ScannedPart.from_file(cloud, 0.12, 0.06, spacing=0.02)
    g = part.grid
    X, Y = np.meshgrid(g.x, g.y)
    want = TOP.principal(X, Y)
    assert g.ok.any()
    assert g.k1[g.ok] == pytest.approx(want.k1[g.ok], rel=0.05)
    assert g.k2[g.ok] == pytest.approx(want.k2[g.ok], rel=0.05)


def test_at_x_y_is_placed_on_the_sheet_that_faces_the_tool(
    slabs: dict[int, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    # 200 mm thick: each sheet alone in its ball, so a height taken between or under them
    # measures the bottom (k = (-0.5, -4), "ok") or nothing.
    for scan in (slabs[200], slabs[200].with_name("slab_200mm_cloud.ply")):
        code, rec = curvature_json(capsys, str(scan), "--at", "0mm,0mm")
        assert code == 0, rec["reason"]
        assert rec["query_m"][2] == pytest.approx(0.0, abs=1e-4)
        assert (rec["k1_per_m"], rec["k2_per_m"]) == pytest.approx((4.0, 0.5), rel=1e-3)


def test_heights_take_the_front_sheet_of_a_noisy_cloud() -> None:
    rng = np.random.default_rng(5)
    xy = rng.uniform(-0.05, 0.05, (20000, 2))
    top = np.column_stack([xy, TOP.height(xy[:, 0], xy[:, 1]) + rng.normal(0, 2e-4, 20000)])
    bottom = top - [0.0, 0.0, 0.01]
    est = PointCloudCurvature(np.vstack([top, bottom]))
    q = rng.uniform(-0.03, 0.03, (50, 2))
    assert est.heights(q) == pytest.approx(TOP.height(q[:, 0], q[:, 1]), abs=3e-4)
    single = PointCloudCurvature(top).heights(q)  # one sheet: the median, as before
    assert single == pytest.approx(TOP.height(q[:, 0], q[:, 1]), abs=3e-4)
