"""Sanding to the surface from files: a scan's excess map, and the dwell-time bound on it.

What a process engineer runs before the operator sands, from the files the lab has:

- :func:`excess_from_files`: the nominal part (a part table, a scenario, a built-in
  scenario's name or the part's CAD mesh) and a ``[part] kind = "scan"`` table of the
  filled part (its file and registration, :mod:`teleosand.files.scan`) give the
  :class:`~teleosand.parts.ExcessMap` (:func:`teleosand.geometry.excess_map`) and the
  registered scan it came from; :func:`summarize_excess` says what the map holds.
- :func:`dwell_on_map`: the offline dwell-time bound over the whole map
  (:func:`teleosand.study.surface.dwell_bound` with a full raster), its plan and its
  simulated removal each judged by :func:`teleosand.sim.residual.residual_metrics`;
  :func:`removal_on_map` puts a run's removal on the map's grid for the same numbers.
- :func:`write_demo`: a synthetic filled part's scan in a scanner's frame, with its
  transform, the nominal part and a controller configuration that sands to its map: files a
  newcomer can run every command on.

Examples
--------
>>> import numpy as np
>>> from teleosand.parts import ExcessMap
>>> x, y = np.arange(5) * 1e-3, np.arange(3) * 1e-3
>>> h = np.full((3, 5), 20e-6)
>>> h[0, 0] = np.nan
>>> s = summarize_excess(ExcessMap(x, y, h, sigma=np.where(np.isnan(h), np.nan, 2e-6)))
>>> s.holes, round(s.filler_volume * 1e9, 6), round(s.max_thickness * 1e6, 3)  # mm^3, um
(1, 0.28, 20.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import RegularGridInterpolator

from ..errors import InvalidParameterError
from ..files.excess import write_excess
from ..files.presets import Preset, load_preset
from ..files.reader import Fields, read_toml
from ..files.scan import read_registered_scan
from ..files.scenario import builtin_names, load_builtin, load_part_file
from ..files.units import parse_quantity
from ..geometry.excess import DEFAULT_MAX_RESIDUAL, excess_map, filled_scan
from ..geometry.io import MESH_FORMATS, Mesh, read_mesh
from ..geometry.registration import RegisteredScan, RigidTransform
from ..parts import ConstantCurvaturePart, ExcessMap, Part
from ..parts.filler import Dome, Strip, filled_excess
from ..sim.residual import ResidualMetrics, residual_metrics
from .dwell import DwellPlan
from .surface import DwellBound, dwell_bound

__all__ = [
    "DEMO_PATCHES",
    "DemoFiles",
    "ExcessSummary",
    "MapDwell",
    "Nominal",
    "demo_pose",
    "dwell_on_map",
    "excess_from_files",
    "load_nominal",
    "load_scan_table",
    "removal_on_map",
    "summarize_excess",
    "write_demo",
]

Array = NDArray[np.float64]

#: The filler of :func:`write_demo`'s part: two thin patches on the centreline, within the
#: band the teleoperation demo's sinusoidal passes sand (m).
DEMO_PATCHES = (
    Dome(-0.05, 0.0, radius=0.025, height=40e-6),
    Strip(0.045, 0.0, length=0.08, width=0.024, height=30e-6, angle=0.3),
)


@dataclass(frozen=True)
class Nominal:
    """The nominal surface a command names, and the tool to sand it with.

    Attributes
    ----------
    surface : Part or Mesh
        A simulator part, or the part's CAD mesh (part frame, m).
    label : str
        What it is, for reports.
    preset : Preset
        A scenario's preset, or the thesis's curved-part preset (57 mm pad).
    """

    surface: Part | Mesh
    label: str
    preset: Preset


def load_nominal(name: str | Path, *, unit: str = "m") -> Nominal:
    """The nominal part that ``name`` names, for the option ``--nominal`` or ``--part``.

    Parameters
    ----------
    name : str or Path
        A TOML file (a scenario, or a ``[part]`` table of any kind), a built-in scenario's
        name (:func:`~teleosand.files.scenario.builtin_names`), or a CAD mesh (STL, OBJ, PLY)
        of the part in the part frame, centred on its origin.
    unit : str
        The mesh's length unit (m, mm, cm, in); only with a mesh.

    Returns
    -------
    Nominal
    """
    path = Path(name)
    if path.suffix.lower() in MESH_FORMATS:
        scale = parse_quantity(f"1{unit}", "m", name="unit")
        mesh = read_mesh(path, scale=scale)
        return Nominal(mesh, f"mesh {path.name}", load_preset("thesis-curved"))
    if unit != "m":
        raise InvalidParameterError("unit", unit, "'m' unless the nominal part is a mesh")
    if path.is_file():
        part, scenario = load_part_file(path, "nominal")
        preset = scenario.preset if scenario is not None else load_preset("thesis-curved")
        return Nominal(part, part.label, preset)
    if str(name) in builtin_names():
        scenario = load_builtin(str(name))
        return Nominal(scenario.part, scenario.part.label, scenario.preset)
    raise InvalidParameterError(
        "nominal", str(name),
        "a part or scenario TOML file, a mesh file (.stl, .obj, .ply) or a built-in scenario "
        f"({', '.join(builtin_names())})",
    )  # fmt: skip


def load_scan_table(path: str | Path) -> RegisteredScan:
    """The registered scan of a TOML file holding a ``[part]`` table of kind ``scan``.

    The table is read as every part table of kind ``scan`` is (its file, unit, crop,
    fixture and registration: :mod:`teleosand.files.scan`), without the part's curvature
    fit; its ``length`` and ``width`` crop the scan.
    """
    p = Path(path)
    top = Fields(read_toml(p, "scan"), source=str(p))
    t = top.sub("part")
    kind = t.text("kind")
    if kind != "scan":
        raise t.error("kind", kind, "'scan': the filled part's scan and its registration")
    length = t.quantity("length", "m", low=0.0, strict=True)
    width = t.quantity("width", "m", low=0.0, strict=True)
    scan, _ = read_registered_scan(t, length, width, p.parent)
    t.finish()
    top.finish()
    return scan


def excess_from_files(
    nominal: Nominal,
    scan: str | Path,
    *,
    spacing: float,
    window: float | None = None,
    min_points: int = 12,
    max_residual: float = DEFAULT_MAX_RESIDUAL,
) -> tuple[ExcessMap, RegisteredScan]:
    """The excess map of the scan table ``scan`` over the ``nominal`` part.

    Parameters
    ----------
    nominal : Nominal
        The nominal surface (:func:`load_nominal`).
    scan : str or Path
        A TOML file with a ``[part]`` table of kind ``scan`` (:func:`load_scan_table`).
    spacing, window, min_points, max_residual
        As for :func:`teleosand.geometry.excess_map`, m.

    Returns
    -------
    (ExcessMap, RegisteredScan)
        The map (its ``source`` names both files) and the registered scan.

    Raises
    ------
    ScanError
        A registration whose residual is above ``max_residual``, a scan that is not in the
        part frame, or one too sparse for the window.
    """
    registered = load_scan_table(scan)
    source = f"{Path(scan).name} over {nominal.label}"
    excess = excess_map(
        nominal.surface, registered, spacing=spacing, window=window, min_points=min_points,
        max_residual=max_residual, source=source,
    )  # fmt: skip
    return excess, registered


@dataclass(frozen=True)
class ExcessSummary:
    """What an excess map holds, in SI units.

    Attributes
    ----------
    shape : (int, int)
        Grid points ``(ny, nx)``.
    spacing : float
        Grid step along x, m.
    extent : (float, float, float, float)
        ``x[0], x[-1], y[0], y[-1]``, m.
    filler_volume : float
        The thickness summed over the known cells times the cell's area, m^3: the net
        volume above the nominal surface (a cell below it counts negative, so a scan's
        noise averages out instead of adding up).
    max_thickness : float
        Thickest known cell, m (NaN if none is known).
    median_sigma : float or None
        Median sigma over the known cells, m; None without a sigma.
    holes : int
        Unknown cells.
    """

    shape: tuple[int, int]
    spacing: float
    extent: tuple[float, float, float, float]
    filler_volume: float
    max_thickness: float
    median_sigma: float | None
    holes: int

    @property
    def hole_share(self) -> float:
        """Unknown cells as a share of all."""
        return self.holes / (self.shape[0] * self.shape[1])

    def lines(self) -> list[str]:
        """The summary as aligned lines, in mm and um."""
        ny, nx = self.shape
        x0, x1, y0, y1 = (v * 1e3 for v in self.extent)
        sigma = "none" if self.median_sigma is None else f"{self.median_sigma * 1e6:.3g} um"
        return [
            f"grid          {nx} x {ny} at {self.spacing * 1e3:g} mm, x {x0:g} to {x1:g} mm, "
            f"y {y0:g} to {y1:g} mm",
            f"filler        {self.filler_volume * 1e9:.4g} mm^3 net above the surface, thickest "
            f"{self.max_thickness * 1e6:.4g} um",
            f"sigma         {sigma} (median)",
            f"holes         {self.holes} of {nx * ny} grid points ({100 * self.hole_share:.3g} %)",
        ]


def summarize_excess(excess: ExcessMap) -> ExcessSummary:
    """The :class:`ExcessSummary` of ``excess``."""
    known = excess.known
    h = excess.thickness[known]
    dx, dy = excess.spacing
    sigma = None
    if excess.sigma is not None and known.any():
        sigma = float(np.median(excess.sigma[known]))
    return ExcessSummary(
        shape=excess.shape,
        spacing=dx,
        extent=(float(excess.x[0]), float(excess.x[-1]), float(excess.y[0]), float(excess.y[-1])),
        filler_volume=float(h.sum()) * dx * dy,
        max_thickness=float(h.max()) if h.size else math.nan,
        median_sigma=sigma,
        holes=int((~known).sum()),
    )


@dataclass(frozen=True, eq=False)
class MapDwell:
    """The dwell-time bound over a whole excess map, planned and simulated.

    Attributes
    ----------
    bound : teleosand.study.surface.DwellBound
        The plan and its simulated removal (:func:`teleosand.study.surface.dwell_bound`).
    planned, simulated : ResidualMetrics
        Of the plan's removal ``A @ t`` and of the simulator's, over every known cell of the
        map (:func:`teleosand.sim.residual.residual_metrics`).
    """

    bound: DwellBound
    planned: ResidualMetrics
    simulated: ResidualMetrics

    @property
    def plan(self) -> DwellPlan:
        """The plan."""
        return self.bound.plan

    def lines(self) -> list[str]:
        """The bound as aligned lines, planned and simulated."""
        p = self.plan
        out = [
            f"raster        {p.positions.shape[0]} positions, {int((p.times > 0).sum())} "
            f"visited, at {p.force:g} N ({p.method})",
            f"time          {p.total_time:.4g} s: {p.times.sum():.4g} s dwelling, "
            f"{p.travel_time:.4g} s travelling at {p.max_speed * 1e3:g} mm/s",
        ]
        for name, m in (("planned", self.planned), ("simulated", self.simulated)):
            out.append(
                f"{name:<13} residual {m.residual_rms * 1e6:.3g} um RMS over the filler; "
                f"{m.over_sanded_area * 1e6:.4g} mm^2 over-sanded beyond "
                f"{p.tolerance * 1e6:g} um, deepest {m.max_over_sanding * 1e6:.3g} um below"
            )
        return out


def dwell_on_map(
    part: Part,
    excess: ExcessMap,
    preset: Preset,
    *,
    force: float,
    spacing: float,
    row_step: float | None = None,
    max_speed: float = 0.3,
    tolerance: float = 2e-6,
    penalty: float | None = None,
) -> MapDwell:
    """The offline dwell-time bound on a whole ``excess`` map, planned and simulated.

    A raster of rows ``row_step`` apart over the filled region
    (:func:`~teleosand.study.dwell.plan_dwell`), run through the simulator, both judged over
    every known cell of the map.

    Parameters
    ----------
    part : Part
        The nominal part (the footprints' curvature).
    excess : ExcessMap
        The excess; the map's grid is the footprints' and the check's.
    preset : Preset
        The round orbital sander and the Preston coefficient.
    force : float
        The raster's constant force, N.
    spacing : float
        Between dwell positions along a row, m.
    row_step : float, optional
        Between rows, m; ``spacing`` by default.
    max_speed, tolerance, penalty
        As for :func:`~teleosand.study.dwell.plan_dwell` (m/s, m, a weight).

    Returns
    -------
    MapDwell
    """
    bound = dwell_bound(
        excess.source or "map", part, excess, sander=preset.sander, preston=preset.preston,
        force=force, tolerance=tolerance, travel=(float(excess.x[0]), float(excess.x[-1])),
        spacing=spacing, row_step=spacing if row_step is None else row_step,
        max_speed=max_speed, penalty=penalty,
    )  # fmt: skip
    everywhere = excess.known
    return MapDwell(
        bound,
        residual_metrics(excess, bound.plan.removal, tolerance=tolerance, band=everywhere),
        residual_metrics(excess, bound.removal, tolerance=tolerance, band=everywhere),
    )


@dataclass(frozen=True)
class DemoFiles:
    """The files :func:`write_demo` wrote.

    Attributes
    ----------
    part, scan_table, scan, controller : Path
        The nominal part's table, the scan's table, the scan (PLY, mm) and a controller
        configuration whose ``[surface]`` reads ``map.npz`` beside it.
    excess : Path
        The exact map of the demo's filler (``truth.npz``), to compare a measured map with.
    """

    part: Path
    scan_table: Path
    scan: Path
    controller: Path
    excess: Path


#: Scanner frame to part frame of the demo scan: a scanner 550 mm above, turned.
_DEMO_POSE = ("xyz", ("180deg", "0deg", "30deg"), ("120mm", "-50mm", "550mm"))


def demo_pose() -> RigidTransform:
    """Scanner to part frame of :func:`write_demo`'s scan (the table's ``[part.transform]``)."""
    axes, angles, shift = _DEMO_POSE
    return RigidTransform.from_euler(
        axes, [parse_quantity(a, "rad") for a in angles], [parse_quantity(s, "m") for s in shift]
    )


def _write_ply(path: Path, points_mm: np.ndarray) -> None:
    """A binary PLY point cloud, coordinates as doubles."""
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment teleosand excess --demo, mm\n"
        f"element vertex {points_mm.shape[0]}\n"
        "property double x\nproperty double y\nproperty double z\nend_header\n"
    )
    with path.open("wb") as f:
        f.write(header.encode("ascii"))
        f.write(np.ascontiguousarray(points_mm, dtype="<f8").tobytes())


def write_demo(folder: str | Path, *, seed: int = 0) -> DemoFiles:
    """Write a filled part's scan and the tables to try ``teleosand excess`` on.

    The part has the curvature of thesis Table 4.1's doubly convex one (k = (2, 1.33) 1/m)
    and is 250 x 100 mm (wide enough for a raster of the 57 mm pad: the thesis's 60 mm leaves
    one row). :data:`DEMO_PATCHES` of filler (40 and 30 um) lie on it, scanned at 0.5 mm
    pixels with 5 um of range noise (:func:`~teleosand.geometry.filled_scan`, ``seed``
    seeding it) from a scanner whose pose the scan table's ``[part.transform]`` gives; the
    PLY is in mm. The noise is a metrology-grade scanner's: the map's sigma, about 1.2 um at
    2 mm, stays well inside the configuration's tolerance (10 um), which the controller
    keeps cell by cell on the map.

    Returns
    -------
    DemoFiles

    Examples
    --------
    >>> import tempfile
    >>> files = write_demo(tempfile.mkdtemp())
    >>> files.scan.name, load_scan_table(files.scan_table).registration.method
    ('scan.ply', 'given')
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    part = ConstantCurvaturePart(0.25, 0.1, kx=2.0, ky=1.33)
    points = filled_scan(
        part, DEMO_PATCHES, noise=5e-6, rng=np.random.default_rng(seed), pose=demo_pose()
    )
    files = DemoFiles(
        out / "part.toml", out / "scan.toml", out / "scan.ply", out / "controller.toml",
        out / "truth.npz",
    )  # fmt: skip
    _write_ply(files.scan, points * 1e3)
    files.part.write_text(
        "# The nominal part: Table 4.1's doubly convex curvature (teleosand excess --demo)\n"
        '[part]\nkind = "constant"\nlength = "250mm"\nwidth = "100mm"\nkx = "2/m"\n'
        'ky = "1.33/m"\n',
        encoding="utf-8",
    )
    axes, angles, shift = _DEMO_POSE
    quoted = ", ".join(f'"{a}"' for a in angles), ", ".join(f'"{s}"' for s in shift)
    files.scan_table.write_text(
        "# The filled part's scan, in the scanner's frame (teleosand excess --demo)\n"
        '[part]\nkind = "scan"\nfile = "scan.ply"\nunit = "mm"\nlength = "250mm"\n'
        'width = "100mm"\nfixture = false       # the scan holds the part alone\n\n'
        "[part.transform]       # scanner frame -> part frame\n"
        f'rotation = [{quoted[0]}]\naxes = "{axes}"\ntranslation = [{quoted[1]}]\n',
        encoding="utf-8",
    )
    files.controller.write_text(
        "# Sand to the surface of the demo's map (teleosand excess --demo)\n"
        'preset = "thesis-curved"\ntargets = "ch6-constant"\n\n[limits]\nmax_force = "80N"\n\n'
        '[surface]\nexcess = "map.npz"      # teleosand excess ... --out map.npz\n'
        'tolerance = "10um"\n',
        encoding="utf-8",
    )

    write_excess(files.excess, filled_excess(0.25, 0.1, DEMO_PATCHES, 2e-3, source="truth"))
    return files


def removal_on_map(excess: ExcessMap, x: ArrayLike, y: ArrayLike, depth: ArrayLike) -> Array:
    """A removal map (a simulation's grid) on the excess map's grid, for
    :func:`teleosand.sim.residual.residual_metrics`.

    Parameters
    ----------
    excess : ExcessMap
        The map whose grid to sample.
    x, y : array_like
        The removal map's axes, part frame, m.
    depth : array_like
        The removal, m, shape ``(y.size, x.size)``: bilinear between its grid points, 0
        beyond them (nothing was removed where nothing was mapped).

    Returns
    -------
    ndarray
        Shape ``excess.shape``, m.

    Examples
    --------
    >>> g = np.arange(-5, 6) * 1e-3
    >>> e = ExcessMap(g, g, np.full((11, 11), 10e-6))
    >>> fine = np.arange(-4, 5) * 0.5e-3
    >>> cut = np.where(np.abs(fine)[None, :] <= 1e-3, 16e-6, 4e-6) * np.ones((9, 1))
    >>> (removal_on_map(e, fine, fine, cut)[5, 2:9] * 1e6).round(3).tolist()  # x -3 to 3 mm
    [0.0, 4.0, 16.0, 16.0, 16.0, 4.0, 0.0]
    """
    xs, ys = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    d = np.asarray(depth, dtype=np.float64)
    if d.shape != (ys.size, xs.size):
        raise InvalidParameterError("depth", f"shape {d.shape}", f"{(ys.size, xs.size)}")
    f = RegularGridInterpolator((ys, xs), d, bounds_error=False, fill_value=0.0)
    Y, X = np.meshgrid(excess.y, excess.x, indexing="ij")
    return np.asarray(f(np.column_stack([Y.ravel(), X.ravel()])).reshape(excess.shape))
