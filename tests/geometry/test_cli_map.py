"""``teleosand curvature SCAN --map --figure F``: the curvature the controller will read."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from teleosand.cli import main
from teleosand.geometry.synthetic import DepthCamera, Quadric

trimesh = pytest.importorskip("trimesh")
pytest.importorskip("matplotlib")

PART_TOML = """\
[part]
kind = "scan"
file = "scan.ply"
unit = "mm"
length = "200mm"
width = "60mm"
radius = "50mm"
grid = "10mm"
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A scan in the part frame (mm) and a part file naming it."""
    d = tmp_path_factory.mktemp("map")
    pts = DepthCamera(sigma=0.5e-3, spacing=2e-3).scan(
        Quadric(2.0, 1.33), 0.16, 0.09, rng=np.random.default_rng(0)
    )
    trimesh.PointCloud(pts * 1e3).export(d / "scan.ply")
    (d / "part.toml").write_text(PART_TOML, encoding="utf-8")
    (d / "flat.toml").write_text(
        '[part]\nkind = "flat"\nlength = "300mm"\nwidth = "90mm"\n', encoding="utf-8"
    )
    return d


def test_the_map_of_a_scan_part_file(
    folder: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "map.png"
    assert main(["curvature", str(folder / "part.toml"), "--map", "--figure", str(out)]) == 0
    text = capsys.readouterr().out
    assert out.stat().st_size > 10_000
    assert "21 x 7 nodes, 147 with an estimate" in text
    assert "figure" in text
    assert main(["curvature", str(folder / "part.toml"), "--map", "--figure", str(out),
                 "--json"]) == 0  # fmt: skip
    record = json.loads(capsys.readouterr().out)
    assert record["nodes"] == 147
    assert 1.6 < record["k1_per_m"][0] < 2.0 < record["k1_per_m"][1] < 2.4
    assert 1.0 < record["k2_per_m"][0] < 1.33 < record["k2_per_m"][1] < 1.6


def test_the_map_of_a_scan_file_needs_no_point(
    folder: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "map.png"
    code = main(["curvature", str(folder / "scan.ply"), "--file-unit", "mm", "--map",
                 "--figure", str(out)])  # fmt: skip
    assert code == 0
    assert out.is_file()
    assert "REJECTED" not in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["{d}/part.toml", "--map"], "--figure"),
        (["{d}/flat.toml", "--map", "--figure", "{t}/f.png"], "kind scan"),
        (["{d}/part.toml", "--figure", "{t}/f.png"], "with --map"),
        (["{d}/scan.ply"], "--at"),
    ],
)
def test_map_misuse_is_an_input_error(
    folder: Path, tmp_path: Path, argv: list[str], words: str,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    code = main(["curvature", *(a.format(d=folder, t=tmp_path) for a in argv)])
    assert code == 2
    assert words in capsys.readouterr().err


def test_the_map_without_matplotlib_names_the_extra(
    folder: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    for name in list(sys.modules):
        if name.partition(".")[0] == "matplotlib":
            monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.delitem(sys.modules, "teleosand.geometry.plots", raising=False)
    import teleosand.geometry

    if hasattr(teleosand.geometry, "plots"):
        monkeypatch.delattr(teleosand.geometry, "plots")
    code = main(["curvature", str(folder / "part.toml"), "--map", "--figure",
                 str(tmp_path / "f.png")])  # fmt: skip
    assert code == 3
    assert "pip install 'teleosand[plots]'" in capsys.readouterr().err
