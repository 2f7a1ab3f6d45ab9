"""``teleosand curvature``: principal curvatures of a scanned part at a point.

Units are parsed here, at the edge (``--at 10mm,0mm``, ``--radius 60mm``);
:mod:`teleosand.geometry` sees SI floats.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..files.units import parse_quantity
from ._options import command, quantity

__all__ = ["add_parsers"]


def _point(name: str, sizes: tuple[int, ...]) -> Callable[[str], tuple[float, ...]]:
    def parse(text: str) -> tuple[float, ...]:
        parts = [p for p in text.split(",") if p.strip()]
        if len(parts) not in sizes:
            raise argparse.ArgumentTypeError(
                f"{name} = {text!r}: give {' or '.join(map(str, sizes))} comma-separated "
                "lengths, e.g. 10mm,0mm"
            )
        try:
            values = tuple(
                parse_quantity(p.strip(), "m", name=name, require_unit=True, example_unit="mm")
                for p in parts
            )
        except InvalidParameterError as err:
            raise argparse.ArgumentTypeError(str(err)) from None
        if not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: the lengths must be finite")
        return values

    parse.__name__ = "point"
    return parse


def add_parsers(subparsers: Any) -> None:
    """Add the ``curvature`` command to the ``teleosand`` sub-command parser."""
    p = command(subparsers, "curvature", _cmd_curvature)
    p.add_argument(
        "scan",
        metavar="SCAN",
        help="PLY, PCD, STL or OBJ file in the part frame, or a TOML file whose part is of "
        "kind scan (registered as the simulator and the controller will use it)",
    )
    p.add_argument(
        "--at",
        type=_point("--at", (2, 3)),
        default=None,
        metavar="X,Y[,Z]",
        help="where, e.g. 10mm,0mm (without Z the point is placed on the scan); required "
        "without --map",
    )
    p.add_argument(
        "--map",
        action="store_true",
        help="map k1, k2 and the principal directions over the part into --figure, rejected "
        "regions shown",
    )
    quantity(
        p,
        "--radius",
        "m",
        example_unit="mm",
        default=None,
        help="neighbourhood radius of the fit (default 60mm)",
    )
    p.add_argument(
        "--file-unit",
        default="m",
        choices=("m", "mm", "cm", "in"),
        help="length unit of the file's coordinates (default m)",
    )
    p.add_argument(
        "--viewpoint",
        type=_point("--viewpoint", (3,)),
        default=None,
        metavar="X,Y,Z",
        help="camera position for a point cloud (default 1 km up the z axis)",
    )
    p.add_argument(
        "--drop-invalid", action="store_true", help="drop non-finite points instead of failing"
    )
    p.add_argument(
        "--figure",
        metavar="FILE.png",
        help="also draw k1, k2 and the principal directions over the scan",
    )
    quantity(
        p,
        "--spacing",
        "m",
        example_unit="mm",
        default=None,
        help="grid spacing of --figure (default 5mm)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _vec(v: Any, scale: float = 1.0) -> list[float]:
    return [float(x) * scale for x in v]


def _fmt(v: Any, scale: float = 1.0, digits: int = 4) -> str:
    return "(" + ", ".join(f"{x:.{digits}f}" for x in _vec(v, scale)) + ")"


def _cmd_curvature(args: argparse.Namespace) -> int:
    """Principal curvatures of a scanned part at a point.

    Estimate k1 >= k2 (1/m, positive where the part bulges towards the tool), the principal
    directions and the normal of a scan (PLY/PCD point cloud, or a PLY/STL/OBJ mesh) at --at,
    with the fit's quality. A point cloud is oriented towards --viewpoint (default: up the z
    axis), a mesh by its vertex normals; without Z, --at is placed on the sheet that faces the
    tool, up the z axis. Outliers and the far side of a thin part are left out of the fit and
    counted. Exits 1 if the estimate is rejected, 2 on an unreadable file, a scan whose size
    says its unit is not --file-unit, or bad input. With --map, draw k1, k2 and the principal
    directions over the part into --figure: for a TOML part of kind scan the grid the
    controller will read.
    """
    if args.map and not args.figure:
        raise InvalidParameterError("--map", True, "given with --figure FILE.png")
    if Path(args.scan).suffix.lower() == ".toml":
        return _map_part(args)
    if args.at is None and not args.map:
        raise InvalidParameterError("--at", None, "given (X,Y[,Z], e.g. 10mm,0mm) unless --map")
    from ..geometry import (
        DEFAULT_RADIUS,
        DEFAULT_SPACING,
        Mesh,
        MeshCurvature,
        PointCloudCurvature,
        check_scale,
        curvature_grid,
        read_scan,
    )

    path = Path(args.scan)
    scale = parse_quantity(f"1{args.file_unit}", "m")
    radius = DEFAULT_RADIUS if args.radius is None else args.radius
    scan = read_scan(path, scale=scale, drop_invalid=args.drop_invalid)
    estimator: PointCloudCurvature
    if isinstance(scan, Mesh):
        check_scale(scan.vertices, radius, unit=args.file_unit)
        estimator = MeshCurvature(scan, radius)
        kind = "mesh"
    else:
        check_scale(scan, radius, unit=args.file_unit)
        options = {} if args.viewpoint is None else {"viewpoint": args.viewpoint}
        estimator = PointCloudCurvature(scan, radius, **options)
        kind = "point cloud"
    pts = estimator.points
    if args.at is None:  # --map alone: report the centre of the scan's x-y box
        args.at = tuple(float(v) for v in 0.5 * (pts[:, :2].min(axis=0) + pts[:, :2].max(axis=0)))
    if len(args.at) == 2:
        z = float(estimator.heights([args.at])[0])
        query = (args.at[0], args.at[1], z)
    else:
        query = tuple(args.at)
    e = estimator.at(query)
    record: dict[str, Any] = {
        "scan": str(path),
        "kind": kind,
        "points": int(pts.shape[0]),
        "query_m": _vec(query),
        "radius_m": radius,
        "ok": e.ok,
        "reason": e.reason,
        "k1_per_m": e.k1 if e.ok else None,
        "k2_per_m": e.k2 if e.ok else None,
        "k1_direction": _vec(e.k1_direction) if e.ok else None,
        "k2_direction": _vec(e.k2_direction) if e.ok else None,
        "normal": _vec(e.normal) if np.all(np.isfinite(e.normal)) else None,
        "surface_point_m": _vec(e.point) if np.all(np.isfinite(e.point)) else None,
        "quality": {
            "neighbours": e.neighbours,
            "residual_m": e.residual if math.isfinite(e.residual) else None,
            "k1_std_per_m": e.k1_std if math.isfinite(e.k1_std) else None,
            "k2_std_per_m": e.k2_std if math.isfinite(e.k2_std) else None,
            "offset_of_radius": e.offset if math.isfinite(e.offset) else None,
            "excluded": e.excluded,
        },
    }
    if args.figure:
        from ..geometry.plots import plot_curvature_maps

        spacing = DEFAULT_SPACING if args.spacing is None else args.spacing
        lo, hi = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
        # Nodes a radius inside the scan's box have whole neighbourhoods.
        inner_lo, inner_hi = lo + radius, hi - radius
        if np.any(inner_hi <= inner_lo):
            inner_lo, inner_hi = lo, hi
        axes = [
            np.linspace(a, b, max(2, math.ceil((b - a) / spacing) + 1))
            for a, b in zip(inner_lo, inner_hi, strict=True)
        ]
        grid = curvature_grid(estimator, axes[0], axes[1])
        written = plot_curvature_maps(
            grid,
            args.figure,
            f"{path.name}: {kind}, radius {radius * 1e3:g} mm, grid {spacing * 1e3:g} mm",
            marks=[(query[0], query[1])],
        )
        record["figure"] = str(written)
    if args.json:
        print(json.dumps(record))
        return 0 if e.ok else 1
    print(f"scan         {path} ({pts.shape[0]} points, {kind})")
    print(f"at           {_fmt(query, 1e3, 3)} mm")
    if e.ok:
        print(f"k1           {e.k1:10.4f} 1/m  +- {e.k1_std:.4f}")
        print(f"k2           {e.k2:10.4f} 1/m  +- {e.k2_std:.4f}")
        print(f"k1 direction {_fmt(e.k1_direction)}")
        print(f"k2 direction {_fmt(e.k2_direction)}")
        print(f"normal       {_fmt(e.normal)}")
        print(f"surface at   {_fmt(e.point, 1e3, 3)} mm")
    else:
        print(f"REJECTED     {e.reason}")
    print(
        f"quality      {e.neighbours} neighbours within {radius * 1e3:g} mm, residual "
        f"{e.residual * 1e3:.3g} mm, centroid offset {e.offset:.2f} of the radius"
    )
    if e.excluded:
        print(f"excluded     {e.excluded} points: outliers, or the far side of a thin part")
    if args.figure:
        print(f"figure       {record['figure']}")
    return 0 if e.ok else 1


def _map_part(args: argparse.Namespace) -> int:
    """``--map`` of a TOML part of kind scan: the part's own grid, as the controller reads it."""
    from ..files.scan import ScanPart
    from ..files.scenario import load_part_file
    from ..geometry import curvature_grid
    from ..geometry.plots import plot_curvature_maps

    if not args.map:
        raise InvalidParameterError("SCAN", args.scan, "a scan file, or a TOML file with --map")
    part, _ = load_part_file(args.scan, "SCAN")
    if not isinstance(part, ScanPart):
        raise InvalidParameterError("SCAN", args.scan, "a TOML file whose part is of kind scan")
    g = part.grid
    marks = [] if args.at is None else [(args.at[0], args.at[1])]
    # The part's own grid, and as far again as the scan was kept around it (dashed: the part).
    margin = float(part.table["margin"])
    h = part.spacing
    wide = [
        np.arange(-(0.5 * size + margin), 0.5 * size + margin + 0.5 * h, h)
        for size in (part.length, part.width)
    ]
    written = plot_curvature_maps(
        curvature_grid(part.estimator, wide[0], wide[1]),
        args.figure,
        f"{Path(args.scan).name}: {part.label}, grid {part.spacing * 1e3:g} mm, scan kept "
        f"{margin * 1e3:g} mm around the part; {part.scan.registration.summary()}",
        marks=marks,
        outline=(part.length, part.width),
    )
    ok = g.ok
    record: dict[str, Any] = {
        "scan": args.scan,
        "part": part.label,
        "registration": part.scan.registration.summary(),
        "nodes": int(ok.size),
        "rejected": g.rejections(),
        "k1_per_m": [float(np.nanmin(g.k1)), float(np.nanmax(g.k1))] if ok.any() else None,
        "k2_per_m": [float(np.nanmin(g.k2)), float(np.nanmax(g.k2))] if ok.any() else None,
        "figure": str(written),
    }
    if args.json:
        print(json.dumps(record))
        return 0
    print(f"part         {part.label} ({args.scan})")
    print(part.scan.summary())
    print(f"grid         {g.x.size} x {g.y.size} nodes, {int(ok.sum())} with an estimate")
    if ok.any():
        print(f"k1           {record['k1_per_m'][0]:.4f} .. {record['k1_per_m'][1]:.4f} 1/m")
        print(f"k2           {record['k2_per_m'][0]:.4f} .. {record['k2_per_m'][1]:.4f} 1/m")
    for why, n in g.rejections().items():
        print(f"rejected     {n} nodes: {why}")
    print(f"figure       {written}")
    return 0
