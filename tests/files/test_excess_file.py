"""Excess maps as files: exact round trips, and every malformed archive refused by name."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from teleosand.errors import FieldError, FileFormatError
from teleosand.files.controller import load_controller_config
from teleosand.files.excess import EXCESS_FORMAT, read_excess, write_excess
from teleosand.parts import ExcessMap


def _map(sigma: bool = True) -> ExcessMap:
    rng = np.random.default_rng(7)
    x, y = np.arange(-20, 21) * 0.7e-3, np.arange(-6, 7) * 0.7e-3
    h = rng.uniform(-5e-6, 300e-6, (y.size, x.size))
    h[3:5, 10:14] = np.nan
    s = np.where(np.isnan(h), np.nan, rng.uniform(0.0, 20e-6, h.shape)) if sigma else None
    return ExcessMap(x, y, h, sigma=s, source="scan of panel 12, 2026-12-15")


def _arrays(m: ExcessMap) -> dict[str, Any]:
    out: dict[str, Any] = {
        "format": np.array(EXCESS_FORMAT), "version": np.array(1), "unit": np.array("m"),
        "x": m.x, "y": m.y, "thickness": m.thickness, "source": np.array(m.source),
    }  # fmt: skip
    if m.sigma is not None:
        out["sigma"] = m.sigma
    return out


def _write(path: Path, **arrays: Any) -> Path:
    with path.open("wb") as f:
        np.savez(f, **arrays)
    return path


@pytest.mark.parametrize("sigma", [True, False])
def test_round_trip_is_bit_exact(tmp_path: Path, sigma: bool) -> None:
    m = _map(sigma)
    back = read_excess(write_excess(tmp_path / "sub" / "map.npz", m))
    for name in ("x", "y", "thickness"):
        a, b = getattr(m, name), getattr(back, name)
        assert a.tobytes() == b.tobytes()  # NaN payloads and signed zeros included
    if sigma:
        assert m.sigma is not None
        assert back.sigma is not None
        assert m.sigma.tobytes() == back.sigma.tobytes()
    else:
        assert back.sigma is None
    assert back.source == m.source
    assert back.shape == m.shape
    assert back.spacing == m.spacing


def test_suffix_added_and_the_file_is_a_plain_archive(tmp_path: Path) -> None:
    written = write_excess(tmp_path / "map", _map())
    assert written == tmp_path / "map.npz"
    assert written.is_file()
    with np.load(written, allow_pickle=False) as data:  # readable without teleosand
        assert str(data["format"]) == EXCESS_FORMAT
        assert str(data["unit"]) == "m"
        assert int(data["version"]) == 1


def test_a_hand_written_archive_of_the_format_reads(tmp_path: Path) -> None:
    m = _map()
    back = read_excess(_write(tmp_path / "hand.npz", **_arrays(m)))
    assert np.array_equal(back.thickness, m.thickness, equal_nan=True)


def test_not_an_archive(tmp_path: Path) -> None:
    text = tmp_path / "map.npz"
    text.write_text("x,y,thickness\n0,0,1\n", encoding="utf-8")
    with pytest.raises(FileFormatError, match="not an excess map"):
        read_excess(text)
    one = tmp_path / "one.npy"
    np.save(one, np.zeros(3))
    with pytest.raises(FileFormatError, match=r"single \.npy array"):
        read_excess(one)


def test_missing_file_names_it(tmp_path: Path) -> None:
    with pytest.raises(FieldError, match="a file that exists"):
        read_excess(tmp_path / "nowhere.npz")


def test_another_archive_is_not_an_excess_map(tmp_path: Path) -> None:
    removal = _write(tmp_path / "removal.npz", x=np.zeros(3), depth=np.zeros((2, 3)))
    with pytest.raises(FileFormatError, match="names its format"):
        read_excess(removal)
    arrays = _arrays(_map()) | {"format": np.array("teleosand removal map")}
    with pytest.raises(FileFormatError, match="teleosand removal map"):
        read_excess(_write(tmp_path / "other.npz", **arrays))


@pytest.mark.parametrize(
    ("change", "key", "allowed"),
    [
        ({"version": np.array(2)}, "version", "1 \\(the version"),
        ({"unit": np.array("mm")}, "unit", "'m'"),
        ({"extra": np.zeros(2)}, "extra", "one of format"),
        ({"x": np.arange(41.0).reshape(1, 41) * 1e-3}, "x", "shape \\(n,\\)"),
        ({"thickness": np.zeros((13, 40))}, "thickness", "shape \\(y.size, x.size\\)"),
        ({"sigma": np.zeros((12, 41))}, "sigma", "shape \\(13, 41\\)"),
        ({"sigma": -np.ones((13, 41))}, "sigma", ">= 0 m"),
        ({"x": np.r_[0.0, 1.0, 3.0, np.arange(4.0, 42.0)] * 1e-3}, "x", "evenly spaced"),
        ({"y": np.arange(13.0)[::-1] * 1e-3}, "y", "increasing"),
        ({"thickness": np.full((13, 41), np.inf)}, "thickness", "finite values"),
        ({"source": np.array(3.0)}, "source", "text"),
        ({"thickness": np.zeros((13, 41), dtype=np.int64)}, "thickness", "floats"),
    ],
)
def test_bad_arrays_name_their_key(
    tmp_path: Path, change: dict[str, Any], key: str, allowed: str
) -> None:
    path = _write(tmp_path / "bad.npz", **(_arrays(_map()) | change))
    with pytest.raises(FieldError, match=f"^{tmp_path}.*: {key} = .*{allowed}") as info:
        read_excess(path)
    assert info.value.name == key


def test_missing_key(tmp_path: Path) -> None:
    arrays = _arrays(_map())
    del arrays["thickness"]
    with pytest.raises(FieldError, match="thickness = 'missing'"):
        read_excess(_write(tmp_path / "bad.npz", **arrays))


def test_an_object_array_is_never_unpickled(tmp_path: Path) -> None:
    arrays = _arrays(_map()) | {"source": np.array([{"a": 1}], dtype=object)}
    with pytest.raises(FileFormatError, match="unreadable array"):
        read_excess(_write(tmp_path / "pickled.npz", **arrays))


def test_only_maps_are_written(tmp_path: Path) -> None:
    from teleosand.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="ExcessMap"):
        write_excess(tmp_path / "m.npz", np.zeros((2, 2)))  # type: ignore[arg-type]


# ---------------------------------------------------------------- the [surface] table


def _config(tmp_path: Path, surface: str, head: str = "") -> Path:
    g = np.arange(-0.1, 0.1001, 1e-3)
    write_excess(
        tmp_path / "maps" / "m.npz", ExcessMap(g, g[:61] + 0.07, np.full((61, g.size), 3e-5))
    )
    path = tmp_path / "controller.toml"
    path.write_text(f"{head}[surface]\n{surface}", encoding="utf-8")
    return path


def test_a_configuration_reads_its_map_beside_it(tmp_path: Path) -> None:
    cfg = load_controller_config(_config(tmp_path, 'excess = "maps/m.npz"\ntolerance = "4um"\n'))
    assert cfg.surface is not None
    assert cfg.surface.tolerance == pytest.approx(4e-6)
    assert cfg.surface.excess.shape == (61, 201)
    assert cfg.surface.max_age is None
    assert cfg.surface.scanned_at is None
    aged = load_controller_config(
        _config(tmp_path, 'excess = "maps/m.npz"\ntolerance = "0um"\nmax_age = "30min"\n')
    )
    assert aged.surface is not None
    assert (aged.surface.max_age, aged.surface.scanned_at) == (1800.0, 0.0)
    plain = tmp_path / "plain.toml"
    plain.write_text('[limits]\nmax_force = "40N"\n', encoding="utf-8")
    assert load_controller_config(plain).surface is None


@pytest.mark.parametrize(
    ("surface", "head", "says"),
    [
        ('excess = "m.npz"\ntolerance = "4um"\n', "", "surface.excess = 'm.npz'.*does not"),
        ('excess = "maps/m.npz"\n', "", "surface.tolerance = None.*missing"),
        ('excess = "maps/m.npz"\ntolerance = "4"\n', "", "surface.tolerance = '4'.*unit"),
        ('excess = "maps/m.npz"\ntolerance = "4um"\nscanned_at = "1s"\n', "",
         "surface.scanned_at.*with max_age only"),
        ('excess = "maps/m.npz"\ntolerance = "4um"\nmax_age = "0s"\n', "", "surface.max_age"),
        ('excess = "maps/m.npz"\ntolerance = "4um"\nage = "1s"\n', "", "surface.age.*unknown"),
        ('excess = "controller.toml"\ntolerance = "4um"\n', "", "not a NumPy .npz archive"),
        ('excess = "maps/m.npz"\ntolerance = "4um"\n', 'preset = "palm-quarter-sheet"\n',
         "surface.excess = .*a round orbital pad"),
    ],
)  # fmt: skip
def test_a_bad_surface_table_names_its_key(
    tmp_path: Path, surface: str, head: str, says: str
) -> None:
    with pytest.raises(FieldError, match=says):
        load_controller_config(_config(tmp_path, surface, head))
