"""Parts of kind "scan": a scan file in the scanner's frame, named in scenarios, part files,
protocols, the ROS ``~part`` and ``teleosand teleop --part``, with the same clear errors."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from teleosand.errors import FieldError
from teleosand.experiments.protocol import parse_protocol
from teleosand.files.part import parse_part, part_kind, part_table
from teleosand.files.scan import ScanPart
from teleosand.files.scenario import load_part_file, load_scenario
from teleosand.geometry.registration import RigidTransform
from teleosand.geometry.scene import fixture_scan
from teleosand.geometry.synthetic import DepthCamera, surface_of
from teleosand.parts import ConstantCurvaturePart
from teleosand.ros import load_part

trimesh = pytest.importorskip("trimesh")

PART = ConstantCurvaturePart(0.25, 0.06, 2.0, 1.33)
POSE = RigidTransform.from_euler("xyz", [172.0, -9.0, 33.0], [0.12, -0.05, 0.55], degrees=True)


def _mm(v: np.ndarray) -> list[str]:
    return [f"{x * 1e3:.3f}mm" for x in v]


@pytest.fixture(scope="module")
def scan_dir(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any]:
    folder = tmp_path_factory.mktemp("scan")
    s = fixture_scan(
        surface_of(PART), PART.length + 0.08, PART.width + 0.08, POSE,
        camera=DepthCamera(sigma=0.5e-3, spacing=2e-3), rng=np.random.default_rng(0),
    )  # fmt: skip
    trimesh.PointCloud(s.points * 1e3).export(folder / "scan.ply")
    return folder, s


def _table(s: Any, **extra: Any) -> dict[str, Any]:
    return {
        "kind": "scan",
        "file": "scan.ply",
        "unit": "mm",
        "length": "250mm",
        "width": "60mm",
        **extra,
    }


def _fiducials(s: Any) -> list[dict[str, list[str]]]:
    return [
        {"scan": _mm(a), "part": _mm(b)}
        for a, b in zip(s.fiducials_scan, s.fiducials_part, strict=True)
    ]


def _transform(t: RigidTransform) -> dict[str, Any]:
    from scipy.spatial.transform import Rotation

    angles = Rotation.from_matrix(t.rotation).as_euler("xyz", degrees=True)
    return {"rotation": [f"{a:.12f}deg" for a in angles], "translation": _mm(t.translation)}


def _check_curvature(part: Any) -> None:
    assert isinstance(part, ScanPart)
    c = part.curvature(0.0, 0.0)
    assert float(c.k1) == pytest.approx(2.0, rel=0.05)
    assert float(c.k2) == pytest.approx(1.33, rel=0.05)
    assert abs(float(c.k2_direction[1])) > 0.99  # k2 across the part, as on the analytic one


def test_a_scan_registered_by_fiducials_or_a_transform_reads_as_the_part(
    scan_dir: tuple[Path, Any],
) -> None:
    folder, s = scan_dir
    by_fiducials = parse_part(_table(s, fiducials=_fiducials(s)), base=folder)
    _check_curvature(by_fiducials)
    assert "4 fiducials" in by_fiducials.scan.registration.summary()
    by_transform = parse_part(_table(s, transform=_transform(s.pose.inverse())), base=folder)
    _check_curvature(by_transform)
    assert by_transform.scan.registration.transform.error_to(s.pose.inverse())[0] < 1e-6
    assert by_transform.scan.fixture is not None  # the fixture plane was found and removed
    matrix = {"matrix": s.pose.inverse().rotation.tolist(),
              "translation": _mm(s.pose.inverse().translation)}  # fmt: skip
    _check_curvature(parse_part(_table(s, transform=matrix), base=folder))
    record = part_table(by_transform)
    assert part_kind(by_transform) == "scan"
    assert record["kind"] == "scan"
    assert record["file"] == str((folder / "scan.ply").resolve())
    assert len(record["sha256"]) == 64
    assert record["length"] == 0.25


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def _part_toml(table: dict[str, Any]) -> str:
    lines = ["[part]"]
    subs = []
    for k, v in table.items():
        if isinstance(v, dict):
            subs.append(
                f"[part.{k}]\n" + "".join(f"{a} = {_toml_value(b)}\n" for a, b in v.items())
            )
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            subs += [f"[[part.{k}]]\n" + "".join(f"{a} = {_toml_value(b)}\n" for a, b in e.items())
                     for e in v]  # fmt: skip
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    return "\n".join(lines) + "\n\n" + "\n".join(subs)


SCENARIO_REST = """
name = "scan"
preset = "thesis-curved"
grid = "1mm"

[trajectory]
kind = "sinusoid"
amplitude = "85mm"
period = "4s"
periods = 1
sample_rate = "100Hz"

[strategy]
kind = "depth"
depth = "10um"
"""


def test_scenarios_part_files_and_the_ros_part_find_the_scan_beside_them(
    scan_dir: tuple[Path, Any], tmp_path: Path
) -> None:
    folder, s = scan_dir
    table = _table(s, file=str(folder / "scan.ply"), fiducials=_fiducials(s))
    # Relative to the file that names it, wherever the process runs.
    sub = tmp_path / "cell"
    sub.mkdir()
    (sub / "scan.ply").write_bytes((folder / "scan.ply").read_bytes())
    table["file"] = "scan.ply"
    (sub / "part.toml").write_text(_part_toml(table), encoding="utf-8")
    (sub / "scenario.toml").write_text(SCENARIO_REST + "\n" + _part_toml(table), "utf-8")
    scenario = load_scenario(sub / "scenario.toml")
    _check_curvature(scenario.part)
    result = scenario.run(centreline_only=True)
    assert np.isfinite(result.depth).all()
    _check_curvature(load_part_file(sub / "part.toml", "--part")[0])
    _check_curvature(load_part(str(sub / "part.toml")))


def test_a_protocol_part_may_be_a_scan(scan_dir: tuple[Path, Any]) -> None:
    folder, s = scan_dir
    text = (
        resources.files("teleosand.experiments")
        .joinpath("protocols", "ch7-virtual.toml")
        .read_text("utf-8")
    )
    data = tomllib.loads(text)
    name = next(iter(data["parts"]))
    extras = {k: data["parts"][name][k] for k in
              ("max_force", "max_depth", "goal_depth", "oversanded_depth")}  # fmt: skip
    data["parts"][name] = {**_table(s, fiducials=_fiducials(s)), **extras}
    protocol = parse_protocol(data, "protocol.toml", folder)
    spec = protocol.parts[name]
    assert spec.kind == "scan"
    _check_curvature(spec.part)
    assert spec.to_dict()["sha256"] == part_table(spec.part)["sha256"]
    assert len(protocol.fingerprint) == 64


@pytest.mark.parametrize(
    ("change", "field", "words"),
    [
        ({"file": "missing.ply"}, "part.file", "no such file"),
        ({"file": "notes.txt"}, "part.file", "unsupported format"),
        ({"unit": "furlong"}, "part.unit", "one of 'm', 'mm'"),
        ({"radius": "60"}, "part.radius", "write 60 with one"),
        (
            {"transform": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}},
            "part.transform.matrix",
            "proper rotation",
        ),
        (
            {"transform": {"translation": [1, 2, 3]}},
            "part.transform.translation[0]",
            "the unit is missing",
        ),
        ({"transform": {"rotation": ["1deg"]}}, "part.transform.rotation", "a list of 3"),
        (
            {"transform": {"rotaton": ["1deg", "0deg", "0deg"]}},
            "part.transform.rotaton",
            "did you mean 'rotation'",
        ),
        ("two fiducials", "part.fiducials", "at least three pairs"),
        ("collinear fiducials", "part.fiducials", "one line"),
        ("both", "part.fiducials", "absent when transform is given"),
        ({"reference": "missing.stl"}, "part.reference", "no such file"),
        ({"reference_unit": "mm"}, "part.reference_unit", "absent without reference"),
    ],
)
def test_a_bad_scan_table_names_the_field_and_what_is_allowed(
    scan_dir: tuple[Path, Any], change: Any, field: str, words: str
) -> None:
    folder, s = scan_dir
    (folder / "notes.txt").write_text("not a scan\n", encoding="utf-8")
    if change == "two fiducials":
        change = {"fiducials": _fiducials(s)[:2]}
    elif change == "collinear fiducials":
        line = [{"scan": [f"{i}mm", "0mm", "0mm"], "part": [f"{i}mm", "0mm", "0mm"]}
                for i in range(4)]  # fmt: skip
        change = {"fiducials": line}
    elif change == "both":
        change = {"fiducials": _fiducials(s), "transform": _transform(s.pose.inverse())}
    with pytest.raises(FieldError) as err:
        parse_part(_table(s, **change), base=folder, source="cell.toml")
    assert err.value.name == field
    assert words in str(err.value)
    assert str(err.value).startswith("cell.toml: ")


def test_a_scan_in_the_wrong_unit_is_refused_with_a_hint(scan_dir: tuple[Path, Any]) -> None:
    folder, s = scan_dir
    with pytest.raises(FieldError, match=r"part\.file.*the file's unit"):
        parse_part(_table(s, unit="m", transform=_transform(s.pose.inverse())), base=folder)


def test_teleop_runs_on_a_scan_part_file(
    scan_dir: tuple[Path, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from teleosand.cli import main

    folder, s = scan_dir
    path = folder / "teleop-part.toml"
    path.write_text(_part_toml(_table(s, fiducials=_fiducials(s))), encoding="utf-8")
    code = main(["teleop", "--sim", "--part", str(path), "--duration", "2s", "--out",
                 str(tmp_path / "out"), "--json"])  # fmt: skip
    assert code == 0
    assert "scanned 250 x 60 mm" in capsys.readouterr().out
    assert main(["teleop", "--sim", "--part", str(tmp_path / "none.toml")]) == 2
